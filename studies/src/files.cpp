#include "glint/studies/files.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <charconv>
#include <cmath>
#include <cstring>
#include <exception>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include "glint/optics/error.h"

namespace glint::studies {

namespace fs = std::filesystem;

namespace {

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
    if (w == 0) {
      errno = EIO;
      return false;
    }
    p += w, left -= std::size_t(w);
  }
  return true;
}

void syncFolder(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: some file systems refuse to open folders
  ::fsync(fd);
  ::close(fd);
}

std::string randomHex() {
  unsigned char b[8] = {0};
  if (::getrandom(b, sizeof b, 0) != ssize_t(sizeof b)) {
    const auto t = std::uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
    std::memcpy(b, &t, sizeof b);
  }
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (unsigned char c : b) s += digits[c >> 4], s += digits[c & 15];
  return s;
}

// Temporaries of `target` (".NAME.tmp.PID.RANDOM") left by runs that no longer exist.
void removeStaleTemporaries(const fs::path& target) {
  const std::string prefix = "." + target.filename().string() + ".tmp.";
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove(it->path(), rm);
    }
  }
}

// An output file's name that is an existing folder is the input's fault; `named` is how the
// message names it (the flag and the path, or the path).
void refuseFolderAsFile(const std::string& path, const std::string& named) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(named + ": is a folder, not a file (name the file to write)");
}

// A fresh temporary beside `target` (O_EXCL, never through a link), open for writing.
std::pair<std::string, int> createTemporary(const std::string& target) {
  const fs::path t(target);
  refuseFolderAsFile(target, target);
  std::error_code isDir;
  if (!t.parent_path().empty() && !fs::is_directory(t.parent_path(), isDir)) createParentFolder(target, "output");
  removeStaleTemporaries(t);
  for (int attempt = 0; attempt < 16; ++attempt) {
    const fs::path tmp = t.parent_path() / ("." + t.filename().string() + ".tmp." + std::to_string(::getpid()) + "." + randomHex());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd >= 0) return {tmp.string(), fd};
    if (errno != EEXIST) throw OsError::fromErrno(target, "cannot write");
  }
  throw OsError::fromErrno(target, "cannot create a temporary file");
}

// Syncs and closes a temporary; on failure removes it and throws naming the target.
void finishTemporary(const std::string& tmp, int fd, const std::string& target, int err) {
  if (!err && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && !err) err = errno;
  if (err) {
    std::error_code ec;
    fs::remove(tmp, ec);
    errno = err;
    throw OsError::fromErrno(target, "write failed");
  }
}

// The temporary of `target` written whole and synced; throws (and removes it) on failure.
std::string writeTemporary(const std::string& target, std::string_view bytes) {
  const auto [tmp, fd] = createTemporary(target);
  finishTemporary(tmp, fd, target, writeAll(fd, bytes) ? 0 : errno);
  return tmp;
}

void renameInto(const std::string& tmp, const std::string& target) {
  if (std::rename(tmp.c_str(), target.c_str()) != 0) {
    const OsError err = OsError::fromErrno(target, "cannot rename the finished file into place");
    std::error_code ec;
    fs::remove(tmp, ec);
    throw err;
  }
  syncFolder(fs::path(target).parent_path());
}

}  // namespace

void writeFileAtomically(const std::string& path, std::string_view bytes) {
  renameInto(writeTemporary(path, bytes), path);
}

FileSet::~FileSet() {
  for (const auto& p : m_pending) {
    if (p.fd >= 0) ::close(p.fd);
    std::error_code ec;
    if (!p.adopted) fs::remove(p.tmp, ec);
  }
}

std::size_t FileSet::begin(const std::string& path) {
  const auto [tmp, fd] = createTemporary(path);
  m_pending.push_back({tmp, path, false, fd});
  return m_pending.size() - 1;
}

void FileSet::append(std::size_t file, std::string_view bytes) {
  Pending& p = m_pending.at(file);
  GLINT_CHECK(p.fd >= 0, "append to a closed file " << p.target);
  if (!writeAll(p.fd, bytes)) {
    const int err = errno;
    ::close(p.fd);
    p.fd = -1;
    errno = err;
    throw OsError::fromErrno(p.target, "write failed");
  }
}

void FileSet::end(std::size_t file) {
  Pending& p = m_pending.at(file);
  const int fd = p.fd;
  p.fd = -1;
  finishTemporary(p.tmp, fd, p.target, 0);
}

void FileSet::write(const std::string& path, std::string_view bytes) { m_pending.push_back({writeTemporary(path, bytes), path, false, -1}); }

void FileSet::adopt(const std::string& ready, const std::string& target) { m_pending.push_back({ready, target, true, -1}); }

void FileSet::commit() {
  for (const auto& p : m_pending) GLINT_CHECK(p.fd < 0, "commit with " << p.target << " still open");
  auto pending = std::move(m_pending);
  m_pending.clear();
  for (std::size_t i = 0; i < pending.size(); ++i) {
    if (std::rename(pending[i].tmp.c_str(), pending[i].target.c_str()) == 0) continue;
    const OsError err = OsError::fromErrno(pending[i].target, "cannot rename the finished file into place");
    for (std::size_t k = i; k < pending.size(); ++k) {
      std::error_code ec;
      if (!pending[k].adopted) fs::remove(pending[k].tmp, ec);
    }
    throw err;
  }
  std::vector<fs::path> folders;
  for (const auto& p : pending) {
    const fs::path f = fs::path(p.target).parent_path();
    if (std::find(folders.begin(), folders.end(), f) == folders.end()) folders.push_back(f);
  }
  for (const auto& f : folders) syncFolder(f);
}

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

namespace {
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

namespace {
// The nearest existing path at or above `from` must be a folder: a file there is the input's
// fault, an InputError "flag named: F is a file, not a folder" (F left out when it is `named`).
void refuseFileOnTheWay(const fs::path& from, const std::string& flag, const std::string& named) {
  std::error_code ec;
  for (fs::path p = from; !p.empty(); p = p.parent_path()) {
    if (fs::exists(p, ec)) {
      if (fs::is_directory(p, ec)) return;
      throw InputError(flag + " " + named + ": " + (p == fs::path(named) ? std::string("is") : p.string() + " is") + " a file, not a folder");
    }
    if (p == p.parent_path()) return;
  }
}
}  // namespace

void createFolder(const std::string& dir, const std::string& flag) {
  refuseFileOnTheWay(dir, flag, dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OsError(flag + " " + dir + ": cannot create folder (" + ec.message() + ")", ec.value());
}

void createParentFolder(const std::string& file, const std::string& flag) {
  const auto parent = fs::path(file).parent_path();
  if (parent.empty()) return;
  refuseFileOnTheWay(parent, flag, file);
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw OsError(flag + " " + file + ": cannot create folder (" + ec.message() + ")", ec.value());
}

void refuseLink(const std::string& path) {
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(path, ec)))
    throw OsError(path + ": is a symbolic link (glint writes its own files, never through a link)", ELOOP);
}

namespace {
// The locks this process holds: a nested lock of the same file is shared, not refused.
struct HeldLock {
  int fd = -1, count = 0;
  bool created = false;  // this process created the lock file
};
std::mutex g_locksMutex;
std::map<std::string, HeldLock>& heldLocks() {
  static std::map<std::string, HeldLock> m;
  return m;
}

// True when fd is still the file at `path` (a lock file removed and made anew in between is
// another file: its flock would not exclude anyone).
bool sameFile(int fd, const std::string& path) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}
}  // namespace

OutputLock::OutputLock(const std::string& lockFile, const std::string& what) {
  std::error_code ec;
  const fs::path parent = fs::path(lockFile).parent_path();
  m_key = (fs::weakly_canonical(parent.empty() ? fs::path(".") : parent, ec) / fs::path(lockFile).filename()).string();
  std::lock_guard<std::mutex> g(g_locksMutex);
  HeldLock& h = heldLocks()[m_key];
  if (h.count++ > 0) return;
  for (int attempt = 0;; ++attempt) {
    h.created = true;
    h.fd = ::open(lockFile.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (h.fd < 0 && errno == EEXIST) {
      h.created = false;
      h.fd = ::open(lockFile.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
    }
    if (h.fd < 0 && errno == ENOENT && attempt < 100) continue;  // removed between the two opens
    if (h.fd < 0) {
      const OsError err = OsError::fromErrno(lockFile, "cannot create the lock file");
      heldLocks().erase(m_key);
      throw err;
    }
    if (::flock(h.fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {0};
      const ssize_t n = ::pread(h.fd, buf, sizeof buf - 1, 0);
      const std::string pid = n > 0 ? std::string(buf, std::size_t(n)) : std::string("?");
      ::close(h.fd);
      heldLocks().erase(m_key);
      throw OsError(what + ": another glint run (pid " + pid.substr(0, pid.find_first_of(" \n")) +
                        ") is writing there; wait for it or choose another output",
                    EWOULDBLOCK);
    }
    if (sameFile(h.fd, lockFile) || attempt >= 100) break;
    ::close(h.fd);  // the file was removed by the run that held it: lock the one there now
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(h.fd, 0) != 0 || ::pwrite(h.fd, pid.data(), pid.size(), 0) != ssize_t(pid.size())) {
    // The lock holds; only the pid note for the other runs' message is missing.
  }
}

OutputLock::~OutputLock() { release(false); }

void OutputLock::release(bool onlyCreated) {
  if (m_key.empty()) return;
  std::lock_guard<std::mutex> g(g_locksMutex);
  auto it = heldLocks().find(m_key);
  if (it == heldLocks().end() || --it->second.count > 0) {
    m_key.clear();
    return;
  }
  // Removed while still held, so no other run can lock the old file and believe it alone (a
  // run that opened it meanwhile finds it gone once locked, and locks the path anew); a file
  // that is no longer the one held (removed by hand, made anew by another run) stays.
  if ((!onlyCreated || it->second.created) && sameFile(it->second.fd, m_key)) ::unlink(m_key.c_str());
  ::close(it->second.fd);  // releases the flock
  heldLocks().erase(it);
  m_key.clear();
}

void OutputLock::discard() { release(true); }

OutputLock OutputLock::folder(const std::string& dir) { return OutputLock((fs::path(dir) / ".glint.lock").string(), dir); }

OutputLock OutputLock::file(const std::string& path) {
  const fs::path p(path);
  return OutputLock((p.parent_path() / ("." + p.filename().string() + ".glint.lock")).string(), path);
}

namespace {
// The entries of folder `dir` (none when it cannot be read); never throws.
std::vector<fs::directory_entry> entriesOf(const fs::path& dir) noexcept {
  std::vector<fs::directory_entry> v;
  try {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) v.push_back(*it);
  } catch (...) {
    v.clear();  // out of memory: remove nothing
  }
  return v;
}

// The folders among `entries` (not links), each removed with the empty folders inside it
// when they are empty, deepest first.
void removeEmptyFolders(const std::vector<fs::directory_entry>& entries) noexcept {
  for (const auto& e : entries) {
    std::error_code ec;
    if (e.is_symlink(ec) || !e.is_directory(ec)) continue;
    removeEmptyFolders(entriesOf(e.path()));
    if (fs::is_empty(e.path(), ec) && !ec) fs::remove(e.path(), ec);
  }
}
}  // namespace

OutputFolder::OutputFolder(const std::string& path, const std::string& flag, bool lock, Kind kind)
    : m_exceptions(std::uncaught_exceptions()) {
  const std::string dir = kind == Kind::File ? fs::path(path).parent_path().string() : path;
  std::error_code ec;
  if (kind == Kind::File) {
    refuseFolderAsFile(path, flag + " " + path);
    refuseFileOnTheWay(dir, flag, path);
  }
  fs::path top = fs::absolute(dir.empty() ? "." : dir, ec).lexically_normal();
  if (!top.has_filename()) top = top.parent_path();  // "out/" is "out"
  for (fs::path p = top; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    m_created.push_back(p);  // deepest first
    if (p == p.parent_path()) break;
  }
  // A folder output's own folder is the run's while it holds the lock; a file's parent is not.
  if (kind == Kind::Folder) {
    m_dir = fs::path(dir);
    for (const auto& e : entriesOf(m_dir)) m_before.insert(e.path().filename().string());
  }
  try {
    if (!dir.empty()) createFolder(dir, flag);
    if (lock) m_lock.emplace(kind == Kind::File ? OutputLock::file(path) : OutputLock::folder(dir));
  } catch (...) {
    removeCreated(false);  // a run holding the lock may be making its folders there
    throw;
  }
}

OutputFolder::~OutputFolder() {
  // On success the lock is released (and its file removed); a rank that does not write leaves the folder
  // to the one that does.
  if (std::uncaught_exceptions() <= m_exceptions || !m_lock) return;
  m_lock->discard();
  removeCreated(true);
}

void OutputFolder::removeCreated(bool appeared) noexcept {
  // The folders that appeared in the output folder while the run held its lock are the run's
  // own: removed while empty, with the empty ones inside them.
  if (appeared && !m_dir.empty()) {
    std::vector<fs::directory_entry> mine = entriesOf(m_dir);
    std::erase_if(mine, [&](const fs::directory_entry& e) { return m_before.count(e.path().filename().string()) > 0; });
    removeEmptyFolders(mine);
  }
  for (const fs::path& p : m_created) {
    std::error_code ec;
    if (!fs::is_directory(p, ec) || !fs::is_empty(p, ec) || ec) return;  // something was written there
    fs::remove(p, ec);
  }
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

std::string formatBytes(double b) {
  char s[32];
  if (b >= 1e9) std::snprintf(s, sizeof s, "%.3g GB", b / 1e9);
  else if (b >= 1e6) std::snprintf(s, sizeof s, "%.3g MB", b / 1e6);
  else std::snprintf(s, sizeof s, "%.3g kB", b / 1e3);
  return s;
}

std::optional<double> finiteNumber(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  // strtod sets ERANGE both for an overflow (an infinity: refused below) and for an underflow,
  // whose result is the nearest subnormal or zero: a number, kept.
  if (end == text.c_str() || end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

double parseBytes(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  double f = 1;
  const std::string unit = end ? std::string(end) : "";
  if (unit == "K" || unit == "k" || unit == "KB" || unit == "kB") f = 1e3;
  else if (unit == "M" || unit == "MB") f = 1e6;
  else if (unit == "G" || unit == "GB") f = 1e9;
  else if (unit == "T" || unit == "TB") f = 1e12;
  else if (!unit.empty()) f = NAN;
  if (text.empty() || !(std::isfinite(v * f) && v * f > 0))
    throw InputError(flag + " " + text + ": expected a size in bytes, e.g. 8G, 500M or 1000000");
  return v * f;
}

double memoryLimitBytes(std::optional<double> maxMemory) {
  if (maxMemory) return *maxMemory;
  if (const char* e = std::getenv("GLINT_MAX_MEMORY"); e && *e) return parseBytes("GLINT_MAX_MEMORY", e);
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? 0.8 * double(pages) * double(page) : 8e9;
}

void checkResources(const std::string& what, double memoryBytes, double diskBytes, const std::string& folder,
                    std::optional<double> maxMemory) {
  const double limit = memoryLimitBytes(maxMemory);
  if (memoryBytes > limit)
    throw InputError(what + " needs about " + formatBytes(memoryBytes) + " of memory, more than the limit of " + formatBytes(limit) +
                     " (--max-memory or GLINT_MAX_MEMORY): run fewer positions, or in parts");
  if (folder.empty() || !(diskBytes > 0)) return;
  struct statvfs st {};
  if (::statvfs(folder.c_str(), &st) != 0) return;
  const double free = double(st.f_bavail) * double(st.f_frsize);
  if (diskBytes > free)
    throw InputError(what + " writes about " + formatBytes(diskBytes) + " into " + folder + ", which has " + formatBytes(free) +
                     " free: free some space or write elsewhere");
}

std::string num(double v) {
  std::string out;
  appendNum(out, v);
  return out;
}

void appendNum(std::string& out, double v) {
  if (!std::isfinite(v)) return;
  // to_chars with a precision is printf's %.15g, byte for byte, without the locale and the
  // multi-precision digit generation.
  char b[32];
  const auto end = std::to_chars(b, b + sizeof b, v, std::chars_format::general, 15).ptr;
  out.append(b, end);
}

std::string csvField(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace glint::studies
