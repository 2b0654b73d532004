#pragma once
// The two error channels of glint (../shared/STYLE.md, "Two error channels").
//
// InputError: bad input (scene file, measurement file, command line). The message names
// where it came from ("scene.toml:12:5: object.radius must be > 0 (got -1)"). Only app/
// turns it into a message and exit code 2; no library calls exit().
//
// OsError: a runtime failure of the operating system (exit code 1 in app/).
//
// GLINT_CHECK: a broken invariant of the code itself, with the values printed; it throws
// InternalError (exit code 1 in app/).
#include <sstream>
#include <stdexcept>
#include <string>

namespace glint {

class InputError : public std::runtime_error {
public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A runtime failure of the operating system: a file or folder that cannot be created or
// written, a full disk, an output another run holds. The message names the path and the
// reason; code() is the errno. app/ exits 1 as for every runtime failure; Python raises
// OSError with that errno (FileNotFoundError, PermissionError, ... as the errno says).
class OsError : public std::runtime_error {
public:
  OsError(const std::string& message, int code) : std::runtime_error(message), m_code(code) {}
  // "PATH: WHAT (the reason errno names)", with the errno of the call that just failed.
  static OsError fromErrno(const std::string& path, const char* what);
  int code() const noexcept { return m_code; }

private:
  int m_code;
};

class InternalError : public std::logic_error {
public:
  explicit InternalError(const std::string& message) : std::logic_error(message) {}
};

// InputError "PATH: is a folder, not a WHAT" when `path` names a folder: a folder opens as a
// stream and then reads as nothing or fails mid-way, never as a file's content. Anything else
// (a missing file, a pipe) is left to the reader.
void refuseFolderAsInput(const std::string& path, const std::string& what);

[[noreturn]] void checkFailed(const char* expr, const char* file, int line, const std::string& detail);

}  // namespace glint

#define GLINT_CHECK(cond, detail)                                                   \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::ostringstream glint_check_os_;                                           \
      glint_check_os_ << detail;                                                    \
      ::glint::checkFailed(#cond, __FILE__, __LINE__, glint_check_os_.str());       \
    }                                                                               \
  } while (false)
