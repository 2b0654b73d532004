#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace glint::app {

// Each command registers itself and returns the action to run when it was chosen; the
// action returns the exit code (or throws: InputError -> 2, anything else -> 1).
using Action = std::function<int()>;
Action addCheck(CLI::App& app);
Action addSimulate(CLI::App& app);
Action addMesh(CLI::App& app);
Action addLocalize(CLI::App& app);
Action addCrlb(CLI::App& app);
Action addPaper(CLI::App& app);
Action addBench(CLI::App& app);
Action addGap(CLI::App& app);
Action addCalibrate(CLI::App& app);
Action addLayout(CLI::App& app);
Action addRender(CLI::App& app);
Action addPlot(CLI::App& app);
Action addReport(CLI::App& app);

}  // namespace glint::app
