#pragma once
// Shared pieces of the command line that define no flags (and so do not include CLI11):
// exit codes, messages on stderr, the progress bar. Library code throws; only main.cpp maps
// errors to exit codes.
#include <functional>
#include <string>
#include <vector>

#include "glint/scenes/scene_desc.h"
#include "glint/studies/sweep.h"

namespace CLI {
class App;
}

namespace glint::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitInput = 2;

// Each command registers itself and returns the action to run when it was chosen; the
// action returns the exit code (or throws: InputError -> 2, anything else -> 1).
using Action = std::function<int()>;

void printWarnings(const std::vector<std::string>& warnings);
// The warnings of building the scene's object (the mesh), printed; the scene file's own
// were printed when SceneArgs::load read it.
void printSceneWarnings(const scenes::SceneDesc& d);
// A warning when the scene's layout does not fix positions with the gain unknown
// (studies::identifiabilityOf), naming the reason and --gain known.
void printIdentifiability(const scenes::SceneDesc& d);

// A progress bar on stderr for runs longer than two seconds, only when stderr is a terminal
// and not `quiet` (an empty function otherwise, and on MPI ranks other than 0).
studies::ProgressFn progressBar(bool quiet = false);
// Prints a study's notices ("resume: ...") on stderr.
studies::NoticeFn noticePrinter();

}  // namespace glint::app
