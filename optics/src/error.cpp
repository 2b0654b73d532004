#include "glint/optics/error.h"

#include <filesystem>

namespace glint {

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
