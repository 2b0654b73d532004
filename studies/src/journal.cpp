#include "glint/studies/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "glint/optics/error.h"
#include "glint/studies/files.h"

namespace glint::studies {

namespace {

constexpr const char* kMagic = "glint-journal 2\n";

// Parses the records after the head; fills payloads and their end offsets.
void readRecords(const std::string& text, std::size_t pos, std::vector<std::string>& payloads, std::vector<long>& ends) {
  while (pos < text.size()) {
    const auto nl = text.find('\n', pos);
    if (nl == std::string::npos) return;
    char tag = 0;
    unsigned long long index = 0, length = 0;
    char digest[65] = {0};
    if (std::sscanf(text.c_str() + pos, "%c %llu %llu %64s", &tag, &index, &length, digest) != 4 || tag != 'B' ||
        index != payloads.size() || std::strlen(digest) != 64)
      return;
    const std::size_t start = nl + 1;
    if (length > text.size() || start + length + 1 > text.size() || text[start + length] != '\n') return;
    std::string payload = text.substr(start, length);
    if (sha256Hex(payload) != digest) return;
    payloads.push_back(std::move(payload));
    pos = start + length + 1;
    ends.push_back(long(pos));
  }
}

}  // namespace

Journal::Journal(const std::string& path, std::string fingerprint, bool resume) : m_path(path) {
  for (char& c : fingerprint)
    if (c == '\n' || c == '\r') c = ' ';
  m_head = std::string(kMagic) + fingerprint + "\n";
  refuseLink(path);
  if (resume && std::filesystem::exists(path)) {
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // A head cut short (a run killed, or out of space, while writing it) holds no record.
    if (text.size() < m_head.size() && m_head.compare(0, text.size(), text) == 0) {
      restart();
      return;
    }
    if (text.compare(0, m_head.size(), m_head) != 0)
      throw InputError(path + ": written by another run (scene, mesh, overrides or options differ): delete it or run without --resume");
    readRecords(text, m_head.size(), m_payloads, m_ends);
    m_resumed = true;
    m_next = m_payloads.size();
    openForAppend(m_ends.empty() ? long(m_head.size()) : m_ends.back());
  } else {
    restart();
  }
}

Journal::~Journal() {
  if (m_fd >= 0) ::close(m_fd);
}

void Journal::openForAppend(long offset) {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = ::open(m_path.c_str(), O_WRONLY | O_NOFOLLOW | O_CLOEXEC);
  if (m_fd < 0 || ::ftruncate(m_fd, offset) != 0 || ::lseek(m_fd, offset, SEEK_SET) != offset)
    throw OsError::fromErrno(m_path, "cannot write the journal");
}

void Journal::keep(std::size_t count) {
  if (count >= m_payloads.size()) return;
  m_payloads.resize(count);
  m_ends.resize(count);
  m_next = count;
  openForAppend(count ? m_ends.back() : long(m_head.size()));
}

void Journal::restart() {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = ::open(m_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (m_fd < 0) throw OsError::fromErrno(m_path, "cannot write the journal");
  m_resumed = false;
  m_payloads.clear();
  m_ends.clear();
  m_next = 0;
  try {
    writeSynced(m_head);
  } catch (...) {
    // Nothing of the run is in it: the file goes (a run that fails leaves no empty journal).
    ::close(m_fd), m_fd = -1;
    std::error_code ec;
    std::filesystem::remove(m_path, ec);
    throw;
  }
}

void Journal::append(const std::string& payload) {
  char line[128];
  std::snprintf(line, sizeof line, "B %zu %zu %s\n", m_next, payload.size(), sha256Hex(payload).c_str());
  writeSynced(line + payload + "\n");
  ++m_next;
}

void Journal::writeSynced(const std::string& bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t w = ::write(m_fd, p, left);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) throw OsError::fromErrno(m_path, "cannot write the journal");
    p += w, left -= std::size_t(w);
  }
  if (::fdatasync(m_fd) != 0) throw OsError::fromErrno(m_path, "cannot sync the journal");
}

void Journal::finish() {
  if (m_fd >= 0) ::close(m_fd), m_fd = -1;
  std::error_code ec;
  std::filesystem::remove(m_path, ec);
}

}  // namespace glint::studies
