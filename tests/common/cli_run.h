#pragma once
// Running the glint executable from a test: exit code, stdout and stderr, in a scratch folder
// of the test process (GLINT_EXE is the binary, set by CMake).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace clitest {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline fs::path scratch() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("glint_test_cli_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

inline std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline Result glint(const std::vector<std::string>& args) {
  static int counter = 0;
  const fs::path o = scratch() / ("run" + std::to_string(counter) + ".out");
  const fs::path e = scratch() / ("run" + std::to_string(counter++) + ".err");
  // (Appends one piece at a time: GCC 12 warns falsely on "literal" + std::string&&.)
  std::string cmd = shellQuote(GLINT_EXE);
  for (const auto& a : args) cmd.append(" ").append(shellQuote(a));
  cmd.append(" >").append(shellQuote(o.string())).append(" 2>").append(shellQuote(e.string()));
  const int st = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

inline std::string src(const std::string& rel) { return std::string(GLINT_SOURCE_DIR) + "/" + rel; }

}  // namespace clitest
