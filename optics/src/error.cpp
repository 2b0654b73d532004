#include "glint/optics/error.h"

namespace glint {

void checkFailed(const char* expr, const char* file, int line, const std::string& detail) {
  std::ostringstream os;
  os << file << ":" << line << ": check failed: " << expr;
  if (!detail.empty()) os << " (" << detail << ")";
  throw InternalError(os.str());
}

}  // namespace glint
