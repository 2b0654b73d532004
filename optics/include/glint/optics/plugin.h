#pragma once
// Plugins: parts of glint that need a heavy library (OSMesa and its LLVM, assimp) are built
// as shared modules and opened with dlopen the first time they are used, so a command that
// needs neither starts without mapping them. A plugin exports one extern "C" function of type
// `const void* ()` returning a pointer to its table of entry points; the table's first member
// is an ABI number the caller checks.
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace glint {

// Where a plugin named `fileName` (e.g. "libglint_render_gl.so") is looked for, in order:
// $envVar when set (a path to the plugin), the folder of the shared object (or executable)
// that holds `address`, then `builtIn` (the build tree's and the install prefix's paths,
// fixed at configure time).
std::vector<std::string> pluginCandidates(const std::string& fileName, const char* envVar, const void* address,
                                          const std::vector<std::string>& builtIn);

// Opens the first candidate that loads, exports `symbol` and whose table's leading int
// equals `abi`; returns the table (the module stays open for the process's life). Throws
// std::runtime_error naming `what`, every path tried and dlerror()'s reason for each.
const void* openPlugin(const std::string& what, const std::vector<std::string>& candidates, const char* symbol, int abi);

// The table of type Table from openPlugin(what, where(), symbol, abi), opened on the first
// call (thread-safe); a failure is remembered and thrown again by every later call.
template <class Table>
const Table& pluginTable(const std::string& what, std::vector<std::string> (*where)(), const char* symbol, int abi) {
  static std::once_flag once;
  static const Table* table = nullptr;
  static std::string failure;
  std::call_once(once, [&] {
    try {
      table = static_cast<const Table*>(openPlugin(what, where(), symbol, abi));
    } catch (const std::exception& e) {
      failure = e.what();
    }
  });
  if (!table) throw std::runtime_error(failure);
  return *table;
}

}  // namespace glint
