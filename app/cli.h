#pragma once
// The flags every command shares, defined once so that a concept has one name everywhere:
// SCENE and --set, --out, --threads, --samples, --quiet, --methods; and each command's help
// footer (an example and the doc to read).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common.h"

namespace glint::app {

// The SCENE argument and --set overrides of every scene command.
struct SceneArgs {
  std::string scene;
  std::vector<std::string> overrides;
  bool allowOverlap = false;  // --allow-overlap: an object cutting the sensor plane is a warning
  void add(CLI::App& cmd);
  // Parse + validate + studies::checkClearance; the file's warnings printed (and kept in
  // the scene's warnings).
  scenes::SceneDesc load() const;
};

// --threads N: 0 (default) uses every hardware thread; a negative count is an error naming the flag.
void addThreads(CLI::App& cmd, int& threads);
// --samples N (> 0): samples per emitter, overriding the scene's `what`.
void addSamples(CLI::App& cmd, std::optional<std::int64_t>& samples, const std::string& what = "simulation.samples");
void addQuiet(CLI::App& cmd, bool& quiet);
// --max-memory SIZE (8G, 500M, bytes): the memory a run may use (default GLINT_MAX_MEMORY or
// 80 % of the machine's); a run estimated beyond it is refused before it starts.
void addMaxMemory(CLI::App& cmd, std::string& size);
std::optional<double> maxMemoryOf(const std::string& size);
// --methods (or its old spelling --method, kept out of the help): a comma list of method
// names or "all". flag() is the spelling the user typed, for messages.
struct MethodsArg {
  std::vector<std::string> names{"all"}, alias;
  void add(CLI::App& cmd);
  const std::vector<std::string>& value() const { return alias.empty() ? names : alias; }
  std::string flag() const { return alias.empty() ? "--methods" : "--method"; }
};
// Checks of a number flag with short messages ("must be >= 0 (got -1)"); NaN and infinities
// are refused.
CLI::Validator atLeast(double lo);
CLI::Validator above(double lo);

// The end of `--help`: an example command and the document that explains the command.
void footer(CLI::App& cmd, const std::string& example, const std::string& doc);

}  // namespace glint::app
