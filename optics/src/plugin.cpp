#include "glint/optics/plugin.h"

#include <dlfcn.h>

#include <cstdlib>
#include <stdexcept>

namespace glint {

std::vector<std::string> pluginCandidates(const std::string& fileName, const char* envVar, const void* address,
                                          const std::vector<std::string>& builtIn) {
  std::vector<std::string> out;
  if (const char* env = envVar ? std::getenv(envVar) : nullptr; env && *env) out.emplace_back(env);
  Dl_info self{};
  if (address && dladdr(address, &self) && self.dli_fname && *self.dli_fname) {
    const std::string lib = self.dli_fname;
    const auto slash = lib.rfind('/');
    out.push_back((slash == std::string::npos ? std::string(".") : lib.substr(0, slash)) + "/" + fileName);
  }
  out.insert(out.end(), builtIn.begin(), builtIn.end());
  return out;
}

const void* openPlugin(const std::string& what, const std::vector<std::string>& candidates, const char* symbol, int abi) {
  std::string tried;
  for (const auto& path : candidates) {
    void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* why = dlerror();
      tried += "\n  " + path + ": " + (why ? why : "cannot be opened");
      continue;
    }
    // Every plugin's entry point has exactly this type (a call through another is undefined).
    using Entry = const void* (*)();
    const auto entry = reinterpret_cast<Entry>(dlsym(h, symbol));
    const void* table = entry ? entry() : nullptr;
    if (table && *static_cast<const int*>(table) == abi) return table;
    tried += "\n  " + path + ": " + (table ? "built for another version of glint" : "has no " + std::string(symbol));
    dlclose(h);
  }
  throw std::runtime_error("cannot load " + what + "; tried:" + tried);
}

}  // namespace glint
