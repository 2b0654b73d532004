#include "glint/optics/error.h"

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace glint {

OsError OsError::fromErrno(const std::string& path, const char* what) {
  const int e = errno;  // before anything below can change it
  return OsError(path + ": " + what + " (" + std::strerror(e) + ")", e);
}

void refuseFolderAsInput(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a folder, not a " + what);
}

void checkFailed(const char* expr, const char* file, int line, const std::string& detail) {
  std::ostringstream os;
  os << file << ":" << line << ": check failed: " << expr;
  if (!detail.empty()) os << " (" << detail << ")";
  throw InternalError(os.str());
}

}  // namespace glint
