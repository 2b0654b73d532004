#pragma once
// Shared pieces of the command line: scene loading with --set overrides, atomic output
// files, hashing. Library code throws; only app/ maps errors to exit codes (main.cpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "glint/scenes/scene_desc.h"

namespace glint::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitInput = 2;

// The SCENE argument and --set overrides every scene command takes.
struct SceneArgs {
  std::string scene;
  std::vector<std::string> overrides;
  void add(CLI::App& cmd);
  scenes::SceneDesc load() const;  // parse + validate, warnings printed to stderr
};

void printWarnings(const std::vector<std::string>& warnings);

// Writes `path` through `body` into a temporary file beside it, then renames it into place:
// a reader never sees half a file, and a failed body leaves nothing behind.
void writeFileAtomically(const std::string& path, const std::function<void(std::FILE*)>& body);

// A progress bar on stderr for runs longer than two seconds, only when stderr is a terminal
// (empty function otherwise).
using ProgressFn = std::function<void(std::size_t, std::size_t)>;
ProgressFn progressBar();

std::string sha256File(const std::string& path);
std::string utcNowIso8601();
std::string glintVersion();

}  // namespace glint::app
