// glint layout analyze SCENE [--out DIR]
// glint layout optimize SCENE --board POLYGON [--sensors N] [--objective crlb-worst|crlb-mean|gap-rms]
//                       [--min-spacing D] [--restarts R] [--seed S] [--methods M] [--out FILE.toml]
// Where to put the sensors (docs/layout.md): studies/layout.h.
#include <cmath>
#include <cstdlib>
#include <iostream>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/studies/files.h"
#include "glint/studies/layout.h"

namespace glint::app {

namespace {

int analyze(const scenes::SceneDesc& d, const std::string& out) {
  const studies::LayoutAnalysis L = studies::analyzeLayout(d);
  if (L.degenerate)
    std::cerr << "warning: " << d.path << ": the layout is DEGENERATE: every circumcentre coincides (a square or a rectangle "
              << "of sensors; 000 Section IX): all intersection curves coincide and the position cannot be determined\n";
  else if (L.nearlyDegenerate)
    std::cerr << "warning: " << d.path << ": the circumcentres nearly coincide (spread ratio " << L.coincidence << " < "
              << localizer::kCentreCoincidenceWarning << "): the intersection curves are nearly parallel (000 Section IX)\n";
  if (!L.identifiability.unknownGain.identifiable)
    std::cerr << "warning: " << d.path << ": with the gain unknown, positions are "
              << studies::identifiabilityLine(L.identifiability.unknownGain) << "\n";
  if (!L.identifiability.knownGain.identifiable)
    std::cerr << "warning: " << d.path << ": with the gain known, positions are " << studies::identifiabilityLine(L.identifiability.knownGain)
              << "\n";
  studies::writeLayoutFiles(L, out);
  std::cout << "layout analyze: " << d.sensors.size() << " sensors, centre coincidence ";
  if (std::isfinite(L.coincidence)) std::cout << L.coincidence << (L.degenerate ? " (DEGENERATE)" : "");
  else std::cout << "n/a (separate emitters and receivers)";
  std::cout << ", worst CRLB "
            << (L.singular ? "unbounded (singular at " + std::to_string(L.singular) + " positions)" : studies::num(L.worstCrlb) + " m")
            << ", gain unknown " << (L.identifiability.unknownGain.identifiable ? "identifiable" : "NOT identifiable")
            << ", gain known " << (L.identifiability.knownGain.identifiable ? "identifiable" : "NOT identifiable")
            << ", smallest curve angle ";
  if (std::isfinite(L.minAngle)) std::cout << L.minAngle << " deg";
  else std::cout << (std::isfinite(L.coincidence) ? "none (one triangle)" : "n/a");
  std::cout << " over " << L.positions.size() << " positions -> " << out << "\n";
  return kExitOk;
}

}  // namespace

Action addLayout(CLI::App& app) {
  auto* cmd = app.add_subcommand("layout", "Analyse or optimise the sensor layout (000 Section IX, 004)");
  cmd->require_subcommand(1);
  auto* an = cmd->add_subcommand("analyze", "Circumcentres, eq. 20, curve angles, CRLB, GDOP and 004's measures over the study volume");
  auto* op = cmd->add_subcommand("optimize", "Place N sensors inside a board outline to minimise an objective");
  struct Opts {
    SceneArgs scene, sceneOpt;
    std::string out = "layout", outToml, board, objective = "crlb-worst";
    MethodsArg method;
    int sensors = 0, restarts = 4, maxEval = 400, globalEval = -1;
    double minSpacing = 0.5;
    std::uint64_t seed = 1;
    bool quiet = false;
  };
  auto o = std::make_shared<Opts>();
  o->method.names = {"selig"};
  o->scene.add(*an);
  an->add_option("--out", o->out, "Output folder")->capture_default_str();
  o->sceneOpt.add(*op);
  op->add_option("--sensors", o->sensors,
                 "N: the number of sensors to place (the scene's first N, or all plus copies of the last; default: the scene's)");
  op->add_option("--board", o->board, "The board outline in the scene's unit: \"x1,y1;x2,y2;...\"")->required();
  op->add_option("--objective", o->objective, "crlb-worst | crlb-mean (1 % noise, gain unknown) | gap-rms (ray-traced, --methods)")
      ->capture_default_str();
  o->method.add(*op);
  op->add_option("--min-spacing", o->minSpacing, "Minimum distance between sensors, scene unit")->capture_default_str()->check(atLeast(0));
  op->add_option("--restarts", o->restarts, "Random starts besides the scene's layout")->capture_default_str()->check(atLeast(0));
  op->add_option("--max-evaluations", o->maxEval, "Objective evaluations per start")->capture_default_str()->check(above(0));
  op->add_option("--global-evaluations", o->globalEval,
                 "Evaluations of the global ISRES stage (default 3000 for the CRLB objectives, 0 for gap-rms)")
      ->check(atLeast(0));
  op->add_option("--seed", o->seed, "Seed of the random starts")->capture_default_str();
  op->add_option("--out", o->outToml, "Write the optimised scene (TOML) here");
  addQuiet(*op, o->quiet);
  footer(*an, "glint layout analyze scenes/mouse4.toml --out out/layout", "docs/layout.md");
  footer(*op, "glint layout optimize scenes/mouse4.toml --board \"0,0;12,0;12,12;0,12\" --out better.toml", "docs/layout.md");
  footer(*cmd, "glint layout analyze scenes/mouse4.toml", "docs/layout.md");
  return [o, an]() {
    if (an->parsed()) return analyze(o->scene.load(), o->out);
    const scenes::SceneDesc d = o->sceneOpt.load();
    studies::LayoutOptimizeOptions lo;
    const double unit = scenes::toMetres(1.0, d.units);
    lo.board = studies::parsePolygon(o->board, unit, "--board");
    if (o->sensors < 0) throw InputError("--sensors " + std::to_string(o->sensors) + ": at least 3 sensors");
    lo.sensors = std::size_t(o->sensors);
    if (o->objective == "crlb-worst") lo.objective = studies::LayoutObjective::CrlbWorst;
    else if (o->objective == "crlb-mean") lo.objective = studies::LayoutObjective::CrlbMean;
    else if (o->objective == "gap-rms") lo.objective = studies::LayoutObjective::GapRms;
    else throw InputError("--objective " + o->objective + ": expected crlb-worst, crlb-mean or gap-rms");
    if (o->method.value().size() != 1) throw InputError(o->method.flag() + ": the gap-rms objective takes one method");
    lo.method = o->method.value().front();
    lo.minSpacing_m = o->minSpacing * unit;
    lo.optimizer.seed = o->seed;
    lo.optimizer.restarts = o->restarts;
    lo.optimizer.maxEvaluations = o->maxEval;
    lo.optimizer.globalEvaluations = o->globalEval >= 0 ? o->globalEval : (lo.objective == studies::LayoutObjective::GapRms ? 0 : 3000);
    if (std::getenv("GLINT_DEBUG_NLOPT")) lo.optimizer.trace = [](const std::string& s) { std::cerr << s << "\n"; };
    if (!o->quiet)
      lo.progress = [](int k, int of, double best) {
        std::cerr << "layout optimize: start " << k << "/" << of << " done, best objective " << best << "\n";
      };
    const studies::LayoutOptimizeResult r = studies::optimizeSensorLayout(d, lo);
    if (r.startOutsideBoard) std::cerr << "warning: the scene's layout is not inside --board: it only scores the start\n";
    std::cout << studies::layoutOptimizeTable(r, lo.objective);
    if (!o->outToml.empty()) {
      studies::writeFileAtomically(o->outToml, studies::optimisedSceneToml(r, lo.objective));
      std::cout << "layout optimize: -> " << o->outToml << "\n";
    }
    return kExitOk;
  };
}

}  // namespace glint::app
