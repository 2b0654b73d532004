#include "glint/studies/files.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "glint/optics/error.h"

namespace glint::studies {

namespace fs = std::filesystem;

namespace {

std::string osError(const std::string& path, const char* what) {
  return path + ": " + what + " (" + std::strerror(errno) + ")";
}

// Writes all of `bytes` to fd (retrying short writes); false on failure with errno set.
bool writeAll(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w, left -= std::size_t(w);
  }
  return true;
}

void syncFolder(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;  // best effort: some file systems refuse to open folders
  ::fsync(fd);
  ::close(fd);
}

// The temporary beside `target`, written and synced; throws (and removes it) on failure.
std::string writeTemporary(const std::string& target, std::string_view bytes) {
  const fs::path t(target);
  const fs::path tmp = t.parent_path() / ("." + t.filename().string() + ".tmp." + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(osError(target, "cannot open for writing"));
  const bool ok = writeAll(fd, bytes) && ::fsync(fd) == 0;
  const int err = errno;
  const bool closed = ::close(fd) == 0;
  if (!ok || !closed) {
    std::error_code ec;
    fs::remove(tmp, ec);
    errno = ok ? errno : err;
    throw std::runtime_error(osError(target, "write failed"));
  }
  return tmp.string();
}

void renameInto(const std::string& tmp, const std::string& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string msg = osError(target, "cannot rename the finished file into place");
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(msg);
  }
  syncFolder(fs::path(target).parent_path());
}

}  // namespace

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  renameInto(writeTemporary(path, bytes), path);
}

FileSet::~FileSet() {
  for (const auto& [tmp, target] : m_pending) {
    std::error_code ec;
    fs::remove(tmp, ec);
  }
}

void FileSet::write(const std::string& path, std::string_view bytes) { m_pending.emplace_back(writeTemporary(path, bytes), path); }

void FileSet::commit() {
  auto pending = std::move(m_pending);
  m_pending.clear();
  for (std::size_t i = 0; i < pending.size(); ++i) {
    try {
      renameInto(pending[i].first, pending[i].second);
    } catch (...) {
      for (std::size_t k = i + 1; k < pending.size(); ++k) {
        std::error_code ec;
        fs::remove(pending[k].first, ec);
      }
      throw;
    }
  }
}

namespace {
std::string npyHeader(const std::vector<std::size_t>& shape, const char* descr) {
  std::string dict = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    dict += std::to_string(shape[i]);
    if (shape.size() == 1 || i + 1 < shape.size()) dict += ",";
    if (i + 1 < shape.size()) dict += " ";
  }
  dict += "), }";
  // magic (6) + version (2) + header length (2) + dict + padding + '\n' divisible by 64.
  const std::size_t total = 10 + dict.size() + 1;
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::string h = "\x93NUMPY";
  h += char(1), h += char(0);
  const auto len = static_cast<std::uint16_t>(dict.size());
  h += char(len & 0xff), h += char(len >> 8);
  return h + dict;
}
std::size_t count(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}
}  // namespace

std::string npyBytes(const std::vector<std::size_t>& shape, const double* data) {
  return npyHeader(shape, "<f8") + std::string(reinterpret_cast<const char*>(data), count(shape) * sizeof(double));
}

std::string npyBytes(const std::vector<std::size_t>& shape, const std::int64_t* data) {
  return npyHeader(shape, "<i8") + std::string(reinterpret_cast<const char*>(data), count(shape) * sizeof(std::int64_t));
}

void createFolder(const std::string& dir, const std::string& flag) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(flag + " " + dir + ": cannot create folder (" + ec.message() + ")");
}

void createParentFolder(const std::string& file, const std::string& flag) {
  const auto parent = fs::path(file).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(flag + " " + file + ": cannot create folder (" + ec.message() + ")");
}

namespace {
std::string hex(const unsigned char* md, unsigned len) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < len; ++i) s += digits[md[i] >> 4], s += digits[md[i] & 15];
  return s;
}
struct Digest {
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx{EVP_MD_CTX_new(), EVP_MD_CTX_free};
  Digest() { EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr); }
  void add(const void* p, std::size_t n) { EVP_DigestUpdate(ctx.get(), p, n); }
  std::string hexDigest() {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    EVP_DigestFinal_ex(ctx.get(), md, &len);
    return hex(md, len);
  }
};
}  // namespace

std::string sha256Hex(std::string_view bytes) {
  Digest d;
  d.add(bytes.data(), bytes.size());
  return d.hexDigest();
}

std::string sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  Digest d;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    d.add(buf, static_cast<std::size_t>(in.gcount()));
  }
  return d.hexDigest();
}

std::string utcNowIso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string glintVersion() { return GLINT_VERSION; }

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

}  // namespace glint::studies
