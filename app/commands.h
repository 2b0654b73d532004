#pragma once
// The commands: each adds its subcommand (flags, help) and returns what to run.
#include "common.h"

namespace glint::app {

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
