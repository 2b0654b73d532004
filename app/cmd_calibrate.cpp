// glint calibrate SCENE --out MODEL [--form table|parametric] [--threads N] [--quiet]
// Traces the scene's calibration sweep ([calibration], else [positions]) and writes the
// calibrated forward model (localizer/calibrated.h, docs/gap.md).
#include <cmath>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "common.h"
#include "parallel.h"
#include "study.h"
#include "glint/optics/error.h"
#include "glint/scenes/build.h"

namespace glint::app {

Action addCalibrate(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "Learn each pair's power over the working volume from a ray-traced sweep");
  struct Opts {
    SceneArgs scene;
    std::string out, form = "table";
    int threads = 0;
    bool quiet = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "The model file to write (JSON)")->required();
  cmd->add_option("--form", o->form, "table (Catmull-Rom field on the calibration grid) or parametric (eq. 1 with cosines and exponents)")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads for the ray tracer (0: all); the output does not depend on it")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--quiet", o->quiet, "No progress bar");
  cmd->add_flag("--resume", o->resume, "Continue a killed calibration from MODEL.journal");
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    if (o->form != "table" && o->form != "parametric") throw InputError("--form " + o->form + ": expected table or parametric");
    printWarnings(scenes::buildObject(d, 0).warnings);
    const scenes::PositionSet& sweep = d.calibrationSweep();
    const bool table = o->form == "table";
    if (table && !sweep.isGrid())
      throw InputError(d.path + ": calibration: --form table needs a grid sweep ([calibration] grid or [positions] grid)");
    const std::int64_t samples = d.calibrationSamples.value_or(d.simulation.samples);
    const localizer::Array a = arrayOf(d);
    SweepJournal journal;
    journal.path = o->out + ".journal";
    journal.resume = o->resume;
    journal.fingerprint = "calibrate " + o->form + " " + sha256File(d.path) + " overrides";
    for (const auto& ov : d.overrides) journal.fingerprint += " " + ov;
    journal.fingerprint += " seed " + std::to_string(d.simulation.seed) + " bounces " + std::to_string(d.simulation.maxBounces) +
                           " glint " + glintVersion();
    if (const auto parent = std::filesystem::path(o->out).parent_path(); !parent.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(parent, ec);
    }
    const SweepPowers sp =
        traceSweep(d, sweep, kCalibrationStreams, samples, o->threads, o->quiet ? ProgressFn{} : progressBar(), &journal);
    localizer::CalibrationData data{sp.positions, sp.power, sp.stderr_};
    if (!isRoot()) return kExitOk;  // MPI: the other ranks only traced
    localizer::CalibratedModel m;
    if (table) {
      const auto& st = sweep.gridSteps();
      m = localizer::fitCalibratedTable(a, sensorNormals(d), data, sweep.gridMin_m(), sweep.gridMax_m(),
                                        {int(st[0]), int(st[1]), int(st[2])});
    } else {
      m = localizer::fitCalibratedParametric(a, sensorNormals(d), data);
    }
    m.provenance = "glint " + glintVersion() + " calibrate " + d.path + " (sha256 " + sha256File(d.path) + "), seed " +
                   std::to_string(d.simulation.seed) + ", " + std::to_string(samples) + " samples, " +
                   std::to_string(sweep.size()) + " positions, streams from 2^32";
    std::size_t usable = 0;
    for (std::size_t k = 0; k < a.size() * a.size(); ++k) usable += m.usable(k);
    if (usable < 4) throw InputError(d.path + ": calibration: only " + std::to_string(usable) +
                                     " pairs see the object everywhere on the calibration sweep (need 4)");
    const std::string text = localizer::calibratedModelJson(m);
    if (const auto parent = std::filesystem::path(o->out).parent_path(); !parent.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(parent, ec);
      if (ec) throw InputError("--out " + o->out + ": cannot create folder (" + ec.message() + ")");
    }
    writeFileAtomically(o->out, [&](std::FILE* f) { std::fputs(text.c_str(), f); });
    std::filesystem::remove(journal.path);
    // How well the parametric form describes the same data (the table reproduces its nodes).
    const localizer::CalibratedModel par = localizer::fitCalibratedParametric(a, sensorNormals(d), data);
    double s2 = 0;
    std::size_t cnt = 0;
    for (std::size_t i = 0; i < sp.positions.size(); ++i)
      for (std::size_t k = 0; k < a.size() * a.size(); ++k) {
        if (!par.usable(k) || !(sp.power(Eigen::Index(i), Eigen::Index(k)) > 0)) continue;
        const double r = std::log(sp.power(Eigen::Index(i), Eigen::Index(k))) - par.logPower(k, sp.positions[i]);
        s2 += r * r, ++cnt;
      }
    std::cout << "calibrate: " << o->form << " model of " << usable << " usable pairs from " << sweep.size()
              << " positions x " << samples << " samples -> " << o->out << "\n";
    std::cout << "calibrate: parametric fit aE " << par.aE << ", aR " << par.aR << ", k_sum " << par.kSum << ", k_product "
              << par.kProd << ", b_phase " << par.bPhase << ", RMS ln-residual (positive readings) " << std::sqrt(s2 / double(std::max<std::size_t>(cnt, 1))) << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
