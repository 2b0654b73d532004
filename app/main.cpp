// glint: the command line. Parses flags, calls the modules, maps errors to exit codes:
// 0 ok, 2 bad input or usage, 1 runtime failure.
#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "commands.h"
#include "common.h"
#include "parallel.h"
#include "glint/optics/error.h"

namespace {
int run(int argc, char** argv);
}

int main(int argc, char** argv) {
  glint::app::parallelInit(&argc, &argv);
  const int code = run(argc, argv);
  glint::app::parallelFinalize();
  return code;
}

namespace {
int run(int argc, char** argv) {
  using namespace glint::app;
  CLI::App app{"glint: a physically based simulator of active infrared position sensors"};
  app.set_version_flag("--version", "glint " + glintVersion());
  app.require_subcommand(1);
  std::map<CLI::App*, Action> actions;
  auto reg = [&](Action (*add)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Action a = add(app);
    actions[app.get_subcommands({})[before]] = std::move(a);
  };
  reg(addCheck);
  reg(addSimulate);
  reg(addMesh);
  reg(addLocalize);
  reg(addCrlb);
  reg(addPaper);
  reg(addBench);
  reg(addGap);
  reg(addCalibrate);
  reg(addLayout);
  reg(addRender);
  reg(addPlot);
  reg(addReport);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version (code 0) or the error
    return code == 0 ? kExitOk : kExitInput;
  }
  try {
    for (auto& [cmd, action] : actions)
      if (cmd->parsed()) return action();
    return kExitInput;
  } catch (const glint::InputError& e) {
    if (isRoot()) std::cerr << "error: " << e.what() << "\n";
    return kExitInput;
  } catch (const std::exception& e) {
    std::cerr << "glint: runtime failure: " << e.what() << "\n";
    return kExitRuntime;
  }
}
}  // namespace
