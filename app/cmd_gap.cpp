// glint gap SCENE [--out DIR] [--methods M,...] [--models sum,product] [--calibrated MODEL] [--gain unknown|known|VALUE]
// The gap study (docs/gap.md): studies/gap.h.
#include <iostream>
#include <optional>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"
#include "glint/studies/simulate.h"
#include "glint/studies/parallel.h"

namespace glint::app {

Action addGap(CLI::App& app) {
  auto* cmd = app.add_subcommand("gap", "The gap study: ideal model vs ray-traced physics, per method and model");
  struct Opts {
    SceneArgs scene;
    std::string out = "gap", calibrated, gain = "unknown";
    MethodsArg methods;
    std::vector<std::string> models{"sum", "product"};
    std::optional<std::int64_t> samples;
    int threads = 0;
    std::string maxMemory;
    bool quiet = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "Output folder")->capture_default_str();
  o->methods.add(*cmd);
  cmd->add_option("--models", o->models, "Assumed forward models: sum (000 eq. 1), product (eq. 2)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--calibrated", o->calibrated, "Also run the calibrated localiser of this model file (glint calibrate)");
  cmd->add_option("--gain", o->gain,
                  "unknown; known (the scene's gain on the ideal input, the sweep's common gain on the ray-traced ones, 1 for "
                  "the calibrated model); or the gain VALUE")
      ->capture_default_str();
  addSamples(*cmd, o->samples);
  addThreads(*cmd, o->threads);
  addQuiet(*cmd, o->quiet);
  addMaxMemory(*cmd, o->maxMemory);
  cmd->add_flag("--resume", o->resume, "Continue a killed study from DIR/gap.journal (the traced blocks are kept)");
  footer(*cmd, "glint gap scenes/mouse4.toml --calibrated model.json --out out/gap", "docs/gap.md");
  return [o]() {
    scenes::SceneDesc d = o->scene.load();
    if (o->samples) d.simulation.samples = *o->samples;
    printSceneWarnings(d);
    studies::GapOptions go;
    go.methods = studies::chooseMethods(o->methods.flag(), o->methods.value());
    go.models.clear();
    for (const auto& m : o->models) {
      const auto im = optics::parseIdealModel(m);
      if (!im) throw InputError("--models: unknown model \"" + m + "\" (expected sum, product)");
      go.models.push_back(*im);
    }
    if (go.models.empty()) throw InputError("--models: no model given");
    go.gain = studies::parseGain("--gain", o->gain);
    if (!o->calibrated.empty()) {
      go.calibrated = studies::loadModelFor(o->calibrated, studies::arrayOf(d));
      go.calibratedFile = o->calibrated;
    }
    if (go.gain.unknown()) printIdentifiability(d);
    const studies::OutputFolder folder(o->out, "--out", studies::isRoot());  // one writer, for the whole run (rank 0 writes)
    go.threads = o->threads;
    go.maxMemory = maxMemoryOf(o->maxMemory);
    go.progress = progressBar(o->quiet);
    go.notice = noticePrinter();
    go.journal = o->out + "/gap.journal";
    go.outputFolder = o->out;
    go.resume = o->resume;
    const studies::GapResult r = studies::runGapToFolder(d, go, o->out);
    if (!studies::isRoot()) return kExitOk;  // MPI: the other ranks only traced
    if (r.atCalibrationNodes > 0)
      std::cerr << "warning: " << r.atCalibrationNodes << " of the " << r.positions.size()
                << " gap positions are nodes of the calibration grid: they are not held out\n";
    std::cout << "gap: " << r.positions.size() << " positions x " << r.inputs.size() << " inputs x " << r.models.size()
              << " models x " << r.methods.size() << " methods -> " << o->out << "/summary.md (" << r.traceSeconds << " s tracing)\n";
    const studies::DarkPositions dark = studies::darkPositions(r.power);
    if (dark.count) std::cerr << "warning: gap: " << studies::darkPositionsSentence(d, dark, r.positions.size(), r.positions[dark.first]) << "\n";
    for (const std::string& w : studies::gapWarnings(r)) std::cerr << "warning: gap: " << w << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
