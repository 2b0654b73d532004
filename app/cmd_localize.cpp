// glint localize SCENE --measurements FILE [--methods M,...] [--model sum|product|MODEL.json]
//                      [--gain unknown|known|VALUE] [--column power|measured] [--noise rel=X|abs=X|scene] [--out FILE]
// glint crlb SCENE [--noise rel=X|abs=X|scene] [--gain unknown|known] [--model sum|product|MODEL.json] [--out FILE]
// The localisers and the Cramer-Rao bound (docs/localizers.md): studies/localize.h.
#include <filesystem>
#include <iostream>
#include <limits>

#include "cli.h"
#include "commands.h"
#include "glint/optics/error.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/localize.h"

namespace glint::app {

namespace {
optics::IdealModel parseModel(const std::string& s) {
  if (const auto m = optics::parseIdealModel(s)) return *m;
  throw InputError("--model " + s + ": expected sum or product");
}
}  // namespace

Action addLocalize(CLI::App& app) {
  auto* cmd = app.add_subcommand("localize", "Run the localisers on a measurement file; write estimates.csv");
  struct Opts {
    SceneArgs scene;
    MethodsArg methods;
    std::string measurements, model = "sum", gain, column = "power", out, noise, ellipsoids;
    double bound = 3.0;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--measurements", o->measurements, "Measurement file (docs/measurements.md)")->required();
  o->methods.add(*cmd);
  cmd->add_option("--model", o->model,
                  "Forward model assumed: sum (000 eq. 1), product (eq. 2), or a calibrated model file (glint calibrate): "
                  "maximum likelihood against it, written as method \"calibrated\"")
      ->capture_default_str();
  cmd->add_option("--gain", o->gain,
                  "unknown, known (the scene's simulation.gain; 1 against a calibrated model) or the gain VALUE (W m^2 for sum); "
                  "default unknown, or known for a model calibrated with --gain known")->capture_default_str();
  cmd->add_option("--column", o->column, "Which reading to use: power or measured")->capture_default_str();
  cmd->add_option("--noise", o->noise,
                  "Noise model for the weights: rel=X, abs=X, or scene (the scene's [noise] at each reading, with its stderr); "
                  "default: the stderr column");
  cmd->add_option("--out", o->out, "Output file (default: estimates.csv beside the measurement file)");
  cmd->add_option("--ellipsoids", o->ellipsoids,
                  "Also write Hanebeck's error set Omega, d_point, d_plane and the point/plane hypothesis (001 eqs. 14-19)");
  cmd->add_option("--bound", o->bound, "Error bound of --ellipsoids, in standard errors (S = K^2 diag(sigma_R^2))")
      ->capture_default_str()
      ->check(above(0));
  addThreads(*cmd, o->threads);
  footer(*cmd, "glint localize scenes/mouse4.toml --measurements out/measurements.csv --methods ml,selig", "docs/localizers.md");
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    const localizer::Array array = studies::arrayOf(d);
    studies::LocalizeOptions lo;
    std::optional<localizer::CalibratedModel> cal;
    if (o->model == "sum" || o->model == "product") lo.options.model = parseModel(o->model);
    else if (std::filesystem::exists(o->model)) cal = studies::loadModelFor(o->model, array);
    else throw InputError("--model " + o->model + ": expected sum, product or a calibrated model file (no such file)");
    if (cal)
      if (const std::string w = studies::modelSceneWarning(*cal, d, o->model); !w.empty()) std::cerr << "warning: localize: " << w << "\n";
    std::optional<studies::GainSetting> gain;
    if (!o->gain.empty()) gain = studies::parseGain("--gain", o->gain);
    studies::applyGain(gain, d.simulation.gain, cal ? &*cal : nullptr, lo.options);
    studies::NoiseChoice noise;
    if (!o->noise.empty()) noise = studies::parseNoiseChoice("--noise", o->noise, d);
    lo.options.noise = noise.model;
    if (o->column != "power" && o->column != "measured") throw InputError("--column " + o->column + ": expected power or measured");
    lo.methods = studies::chooseMethods(o->methods.flag(), o->methods.value());
    lo.calibrated = cal ? &*cal : nullptr;
    lo.threads = o->threads;
    std::optional<localizer::Readout> readout;
    if (d.readout)
      readout = localizer::Readout{d.readout->offsetCounts, d.readout->wattsPerCount,
                                   d.readout->saturationCounts.value_or(std::numeric_limits<double>::infinity())};
    localizer::MeasurementSet set =
        localizer::readMeasurementFile(o->measurements, array, o->column, readout ? &*readout : nullptr, o->threads);
    if (noise.scene) studies::weighBySceneNoise(d, set);
    printWarnings(set.notes);
    if (set.unnamed)
      std::cerr << "warning: " << o->measurements << ": " << set.unnamed << " more readings left out (the first "
                << localizer::MeasurementSet::kNamedNotes << " are named above)\n";
    if (set.saturated) std::cerr << "localize: " << set.saturated << " saturated readings left out\n";
    const std::string out = o->out.empty() ? (std::filesystem::path(o->measurements).parent_path() / "estimates.csv").string() : o->out;
    const studies::LocalizeResult r = studies::localizeSet(array, set, lo);
    // The stderr column is the error of the power column: it tests the fit of no other column.
    const bool fitTest = o->column == "power" || noise.given();
    if (!fitTest && d.noise)
      std::cerr << "note: the measured column is weighted by the stderr column, the power's Monte Carlo error; "
                   "--noise scene weighs each reading by the scene's [noise]\n";
    for (const std::string& w : studies::localizeWarnings(array, lo.calibrated, r, fitTest)) std::cerr << "warning: " << w << "\n";
    for (const std::string& w : studies::statusNotes(r)) std::cerr << "note: " << w << "\n";
    studies::FileSet files;
    const std::size_t estimates = files.begin(out);
    studies::writeEstimatesCsv(r, lo.threads, [&](std::string_view part) { files.append(estimates, part); });
    files.end(estimates);
    if (!o->ellipsoids.empty()) {
      std::string warning;
      files.write(o->ellipsoids, studies::ellipsoidsCsv(array, set, lo.options, o->bound, &warning));
      if (!warning.empty()) std::cerr << "warning: --ellipsoids: " << warning << "\n";
    }
    files.commit();
    std::cout << "localize: " << set.positions.size() << " positions x " << r.methods.size() << " methods, " << r.ok << " of "
              << r.estimates.size() << " ok -> " << out << "\n";
    return kExitOk;
  };
}

Action addCrlb(CLI::App& app) {
  auto* cmd = app.add_subcommand("crlb", "Cramer-Rao bound of the position at every sweep position");
  struct Opts {
    SceneArgs scene;
    std::string noise = "rel=0.01", gain, model = "sum", out = "crlb.csv";
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--noise", o->noise,
                  "Gaussian noise on the powers: rel=X (sigma = X P), abs=X (W), or scene (the scene's [noise] at each mean power)")
      ->capture_default_str();
  cmd->add_option("--gain", o->gain, "unknown (Schur complement) or known; default unknown, or known for a model calibrated with --gain known");
  cmd->add_option("--model", o->model, "sum, product, or a calibrated model file (glint calibrate): the bound against its powers")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output CSV")->capture_default_str();
  footer(*cmd, "glint crlb scenes/mouse4.toml --noise rel=0.01 --out crlb.csv", "docs/localizers.md");
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    std::optional<localizer::CalibratedModel> cal;
    const studies::CrlbOptions co = studies::crlbOptionsFor(d, o->noise, o->gain, o->model, cal);
    if (const std::string w = studies::crlbGainWarning(d, co); !w.empty()) std::cerr << "warning: crlb: " << w << "\n";
    if (cal)
      if (const std::string w = studies::modelSceneWarning(*cal, d, o->model); !w.empty()) std::cerr << "warning: crlb: " << w << "\n";
    std::vector<Vec3> positions;
    for (std::size_t i = 0; i < d.positions.size(); ++i) positions.push_back(d.positions.at(i));
    studies::writeFileAtomically(o->out, studies::crlbCsv(studies::crlbOver(studies::arrayOf(d), positions, co)));
    std::cout << "crlb: " << d.positions.size() << " positions -> " << o->out << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
