#include "journal.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "glint/optics/error.h"

namespace glint::app {

Journal::Journal(const std::string& path, std::string header, bool resume) : m_path(path) {
  for (char& c : header)
    if (c == '\n' || c == '\r') c = ' ';
  m_header = header;
  if (resume && std::filesystem::exists(path)) {
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto nl = text.find('\n');
    if (nl == std::string::npos || text.substr(0, nl) != header)
      throw InputError(path + ": written by another run (scene, overrides or options differ): delete it or run without --resume");
    for (std::size_t pos = nl + 1; pos < text.size();) {
      const auto e = text.find('\n', pos);
      if (e == std::string::npos) break;  // cut by the kill
      m_lines.push_back(text.substr(pos, e - pos));
      pos = e + 1;
    }
    m_resumed = true;
  }
  if (m_resumed) {
    m_file = std::fopen(path.c_str(), "ab");
    if (!m_file) throw InputError(path + ": cannot write the journal (" + std::string(std::strerror(errno)) + ")");
  } else {
    restart();
  }
}

void Journal::restart() {
  if (m_file) std::fclose(m_file);
  m_file = std::fopen(m_path.c_str(), "wb");
  if (!m_file) throw InputError(m_path + ": cannot write the journal (" + std::string(std::strerror(errno)) + ")");
  std::fprintf(m_file, "%s\n", m_header.c_str());
  std::fflush(m_file);
  m_resumed = false;
  m_lines.clear();
}

Journal::~Journal() {
  if (m_file) std::fclose(m_file);
}

void Journal::append(const std::string& line) {
  std::fputs(line.c_str(), m_file);
  std::fputc('\n', m_file);
  std::fflush(m_file);
}

void Journal::finish() {
  if (m_file) std::fclose(m_file), m_file = nullptr;
  std::filesystem::remove(m_path);
}

}  // namespace glint::app
