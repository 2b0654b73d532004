// glint calibrate SCENE --out MODEL [--form table|parametric] [--gain unknown|known] [--samples N] [--threads N] [--quiet] [--resume]
// Traces the calibration sweep and writes the calibrated forward model (docs/gap.md):
// studies/calibrate.h.
#include <iostream>
#include <optional>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/studies/calibrate.h"
#include "glint/studies/files.h"
#include "glint/studies/localize.h"
#include "glint/studies/parallel.h"

namespace glint::app {

Action addCalibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "Learn each pair's power over the working volume from a ray-traced sweep");
  struct Opts {
    SceneArgs scene;
    std::string out, form = "table", gain = "unknown";
    std::optional<std::int64_t> samples;
    int threads = 0;
    std::string maxMemory;
    bool quiet = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "The model file to write (JSON)")->required();
  cmd->add_option("--form", o->form, "table (Catmull-Rom field on the calibration grid) or parametric (eq. 1 with cosines and exponents)")
      ->capture_default_str();
  cmd->add_option("--gain", o->gain,
                  "unknown (the localiser estimates it with the position) or known (the readings will be in the "
                  "calibration's units: g = 1), recorded in the model")
      ->capture_default_str();
  addSamples(*cmd, o->samples, "calibration.samples");
  addThreads(*cmd, o->threads);
  addQuiet(*cmd, o->quiet);
  addMaxMemory(*cmd, o->maxMemory);
  cmd->add_flag("--resume", o->resume, "Continue a killed calibration from MODEL.journal");
  footer(*cmd, "glint calibrate scenes/mouse4.toml --out model.json", "docs/gap.md");
  return [o]() {
    scenes::SceneDesc d = o->scene.load();
    if (o->form != "table" && o->form != "parametric") throw InputError("--form " + o->form + ": expected table or parametric");
    if (o->samples) d.calibrationSamples = *o->samples;
    printSceneWarnings(d);
    studies::CalibrateOptions co;
    co.gainKnown = !studies::parseGain("--gain", o->gain, false).unknown();
    if (!co.gainKnown) printIdentifiability(d);
    co.form = o->form == "table" ? localizer::CalibratedModel::Form::Table : localizer::CalibratedModel::Form::Parametric;
    co.threads = o->threads;
    co.maxMemory = maxMemoryOf(o->maxMemory);
    co.progress = progressBar(o->quiet);
    co.notice = noticePrinter();
    co.journal = o->out + ".journal";
    // One writer of MODEL and its journal (rank 0 writes).
    const studies::OutputFolder folder(o->out, "--out", studies::isRoot(), studies::OutputFolder::Kind::File);
    co.resume = o->resume;
    const studies::CalibrationResult r = studies::runCalibration(d, co);
    if (!studies::isRoot()) return kExitOk;  // MPI: the other ranks only traced
    studies::writeCalibratedModel(r, o->out);
    const auto& p = r.parametric;
    std::cout << "calibrate: " << o->form << " model of " << r.usable << " usable pairs from " << r.data.positions.size()
              << " positions x " << r.samples << " samples -> " << o->out << "\n";
    std::cout << "calibrate: parametric fit aE " << p.aE << ", aR " << p.aR << ", k_sum " << p.kSum << ", k_product " << p.kProd
              << ", b_phase " << p.bPhase << ", RMS ln-residual (positive readings) " << r.parametricRmsLnResidual << "\n";
    std::cout << "calibrate: " << studies::modelErrorSentence(r) << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
