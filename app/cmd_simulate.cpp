// glint simulate SCENE [--out DIR] [--model M] [--samples N] [--threads T] [--resume] [--maps RES]
// Writes DIR/measurements.csv and DIR/meta.json (docs/measurements.md): studies/simulate.h.
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "glint/studies/localize.h"
#include "glint/studies/parallel.h"
#include "glint/studies/simulate.h"

namespace glint::app {

Action addSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Simulate the measurements of every sweep position");
  struct Opts {
    SceneArgs scene;
    std::string out = "out", model;
    std::optional<std::int64_t> samples;
    int threads = 0, maps = 0;
    double targetRelError = 0.0;
    std::string maxMemory;
    bool quiet = false, resume = false;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--out", o->out, "Output folder (created if missing)")->capture_default_str();
  cmd->add_option("--model", o->model, "Override simulation.model: ideal-sum | ideal-product | raytrace")
      ->check(CLI::IsMember({"ideal-sum", "ideal-product", "raytrace"}));
  addSamples(*cmd, o->samples);
  addThreads(*cmd, o->threads);
  addQuiet(*cmd, o->quiet);
  addMaxMemory(*cmd, o->maxMemory);
  cmd->add_flag("--resume", o->resume,
                "Continue a killed run from its journal (DIR/measurements.csv.journal); the result is the same bytes");
  cmd->add_option("--maps", o->maps,
                  "Raytrace: also write the reflected irradiance over the sensor plane, RES x RES per position and "
                  "emitter, to DIR/maps (NPY float64 W/m^2, JSON sidecar, grey PNG preview)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--target-rel-error", o->targetRelError,
                  "Raytrace: add batches of 4096 samples until every receiver's relative standard error is at most this "
                  "(or the samples are spent)")
      ->check(atLeast(0));
  footer(*cmd, "glint simulate scenes/mouse4.toml --model raytrace --out out/mouse4", "docs/measurements.md");
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    printSceneWarnings(d);  // building the object validates the mesh even for the ideal models
    studies::SimulateOptions so;
    if (!o->model.empty()) so.model = scenes::parseSimulationModel(o->model);
    so.samples = o->samples;
    so.targetRelError = o->targetRelError;
    so.threads = o->threads;
    so.maxMemory = maxMemoryOf(o->maxMemory);
    so.progress = progressBar(o->quiet);
    const studies::SimulateSummary s = studies::simulateToFolder(d, so, {o->out, o->resume, o->maps, noticePrinter()});
    if (!studies::isRoot()) return kExitOk;  // rank 0 writes and reports
    const auto model = so.model.value_or(d.simulation.model);
    std::cout << "simulate: " << scenes::simulationModelName(model) << ", " << d.positions.size() << " positions x "
              << d.pairCount() << " pairs = " << s.rows << " rows -> " << s.csv << "\n";
    if (model == scenes::SimulationModel::Raytrace)
      std::cout << "simulate: " << s.seconds << " s, " << double(d.positions.size()) / s.seconds << " positions/s\n";
    if (const std::string dark = studies::darkPositionsSentence(d, s.dark, d.positions.size(), d.positions.at(s.dark.first)); !dark.empty())
      std::cerr << "warning: simulate: " << dark << " (meta.json dark_positions)\n";
    if (const std::string miss = studies::targetMissesSentence(d, s.misses, s.rows, so.targetRelError,
                                                                      so.samples.value_or(d.simulation.samples)); !miss.empty())
      std::cerr << "warning: simulate: " << miss << " (meta.json target_rel_error_missed)\n";
    if (const auto ideal = scenes::idealModelOf(model))
      if (const std::string g = studies::defaultGainSentence(d, *ideal); !g.empty())
        std::cerr << "warning: simulate: " << g << ": the measured column is the reading of no real board; set simulation.gain "
                  << "(glint gap fits it per position: pairs.csv's gain_" << (*ideal == optics::IdealModel::Sum ? "sum" : "product")
                  << " column)\n";
    if (const std::int64_t bad = s.budget.nonFiniteTotal(); bad > 0)
      std::cerr << "warning: simulate: " << bad << " Monte Carlo samples or deterministic terms met a NaN or an infinity; those values were dropped "
                << "(meta.json non_finite_samples, per emitter)\n";
    return kExitOk;
  };
}

}  // namespace glint::app
