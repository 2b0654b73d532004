// glint localize SCENE --measurements FILE [--method M,...] [--model sum|product]
//                      [--gain unknown|VALUE] [--column power|measured] [--noise rel=X|abs=X]
//                      [--out FILE]
// and glint crlb SCENE [--noise rel=X|abs=X] [--gain unknown|known] [--model sum|product] [--out FILE]
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "study.h"
#include "glint/localizer/calibrated.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/hanebeck_set.h"
#include "glint/localizer/measurement_file.h"
#include "glint/localizer/methods.h"
#include "glint/optics/error.h"

namespace glint::app {

localizer::NoiseModel parseNoise(const std::string& flag, const std::string& text) {
  localizer::NoiseModel n;
  const auto eq = text.find('=');
  const std::string kind = text.substr(0, eq == std::string::npos ? 0 : eq);
  double v = 0;
  try {
    std::size_t used = 0;
    v = std::stod(text.substr(eq + 1), &used);
    if (used != text.size() - eq - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw InputError(flag + " " + text + ": expected rel=NUMBER or abs=NUMBER");
  }
  if (!(v > 0) || !std::isfinite(v)) throw InputError(flag + " " + text + ": the noise level must be > 0");
  if (kind == "rel") n.rel = v;
  else if (kind == "abs") n.abs = v;
  else throw InputError(flag + " " + text + ": expected rel=NUMBER or abs=NUMBER");
  return n;
}

localizer::ForwardModel parseModel(const std::string& s) {
  if (s == "sum") return localizer::ForwardModel::Sum;
  if (s == "product") return localizer::ForwardModel::Product;
  throw InputError("--model " + s + ": expected sum or product");
}

namespace {
std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}
}  // namespace

Action addLocalize(CLI::App& app) {
  auto* cmd = app.add_subcommand("localize", "Run the localisers on a measurement file; write estimates.csv");
  struct Opts {
    SceneArgs scene;
    std::vector<std::string> methods{"all"};
    std::string measurements, model = "sum", gain = "unknown", column = "power", out, noise, ellipsoids;
    double bound = 3.0;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--measurements", o->measurements, "Measurement file (docs/measurements.md)")->required();
  cmd->add_option("--method", o->methods, "Comma list of spheroid, sphere, hanebeck, trilateration, selig, ml; or all")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--model", o->model,
                  "Forward model assumed: sum (000 eq. 1), product (eq. 2), or a calibrated model file (glint calibrate): "
                  "maximum likelihood against it, written as method \"calibrated\"")
      ->capture_default_str();
  cmd->add_option("--gain", o->gain, "unknown, or the known gain VALUE (W m^2 for sum)")->capture_default_str();
  cmd->add_option("--column", o->column, "Which reading to use: power or measured")->capture_default_str();
  cmd->add_option("--noise", o->noise, "Noise model for the weights: rel=X or abs=X (default: the stderr column)");
  cmd->add_option("--out", o->out, "Output file (default: estimates.csv beside the measurement file)");
  cmd->add_option("--ellipsoids", o->ellipsoids,
                  "Also write Hanebeck's error set Omega, d_point, d_plane and the point/plane hypothesis (001 eqs. 14-19)");
  cmd->add_option("--bound", o->bound, "Error bound of --ellipsoids, in standard errors (S = K^2 diag(sigma_R^2))")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    const localizer::Array array = arrayOf(d);
    localizer::Options opt;
    std::optional<localizer::CalibratedModel> cal;
    if (o->model == "sum" || o->model == "product") {
      opt.model = parseModel(o->model);
    } else if (std::filesystem::exists(o->model)) {
      cal = loadModelFor(o->model, array);
    } else {
      throw InputError("--model " + o->model + ": expected sum, product or a calibrated model file (no such file)");
    }
    if (o->gain != "unknown") {
      try {
        std::size_t used = 0;
        const double g = std::stod(o->gain, &used);
        if (used != o->gain.size() || !(g > 0) || !std::isfinite(g)) throw std::invalid_argument("bad");
        opt.gain = g;
      } catch (const std::exception&) {
        throw InputError("--gain " + o->gain + ": expected unknown or a positive number");
      }
    }
    if (!o->noise.empty()) opt.noise = parseNoise("--noise", o->noise);
    if (o->column != "power" && o->column != "measured") throw InputError("--column " + o->column + ": expected power or measured");
    std::vector<localizer::Method> chosen = chooseMethods("--method", o->methods);
    if (cal) {
      const localizer::CalibratedModel* cm = &*cal;
      chosen = {{"calibrated", [cm](const localizer::Array& a, const localizer::Measurements& m, const localizer::Options& op) {
                   return localizer::locateCalibrated(*cm, a, m, op);
                 }}};
    }
    const localizer::MeasurementSet set = localizer::readMeasurementFile(o->measurements, array, o->column);
    for (const auto& n : set.notes) std::cerr << "warning: " << n << "\n";
    const std::string out =
        o->out.empty() ? (std::filesystem::path(o->measurements).parent_path() / "estimates.csv").string() : o->out;
    std::size_t okCount = 0, rows = 0;
    std::ostringstream text;
    text << "position,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error\n";
    for (std::size_t i = 0; i < set.positions.size(); ++i) {
      const auto& m = set.data[i];
      for (const auto& meth : chosen) {
        const localizer::Estimate e = meth.run(array, m, opt);
        const bool ok = e.status == localizer::Status::Ok;
        okCount += ok;
        ++rows;
        text << set.positions[i] << "," << meth.name << "," << localizer::statusName(e.status) << ",";
        if (ok) text << num(e.position.x()) << "," << num(e.position.y()) << "," << num(e.position.z()) << ","
                     << num(e.scale) << "," << num(e.residual) << ",";
        else text << ",,,,,";
        if (m.truth) {
          text << num(m.truth->x()) << "," << num(m.truth->y()) << "," << num(m.truth->z()) << ",";
          if (ok) text << num((e.position - *m.truth).norm());
        } else {
          text << ",,,";
        }
        text << "\n";
      }
    }
    std::string ell;
    if (!o->ellipsoids.empty()) {
      std::ostringstream et;
      et << "position,x,y,z,s_xx,s_xy,s_xz,s_yy,s_yz,s_zz,d_point,d_plane,hypothesis\n";
      for (std::size_t i = 0; i < set.positions.size(); ++i) {
        const auto& m = set.data[i];
        const localizer::Estimate e = localizer::locateHanebeck(array, m, opt);
        const localizer::HanebeckSet hs = localizer::hanebeckErrorSet(array, m, opt, e, o->bound);
        et << set.positions[i] << ",";
        if (e.status == localizer::Status::Ok)
          et << num(e.position.x()) << "," << num(e.position.y()) << "," << num(e.position.z()) << ",";
        else et << ",,,";
        if (hs.ok) {
          const auto& S = hs.Spsi;
          et << num(S(0, 0)) << "," << num(S(0, 1)) << "," << num(S(0, 2)) << "," << num(S(1, 1)) << "," << num(S(1, 2))
             << "," << num(S(2, 2)) << ",";
        } else {
          et << ",,,,,,";
        }
        const bool have = hs.note.empty() || hs.note == "the point model has no estimate" ||
                          hs.note == "the estimator is not differentiable here";
        if (have) et << (std::isfinite(hs.dPoint) ? num(hs.dPoint) : "") << "," << num(hs.dPlane) << "," << hs.hypothesis;
        else et << ",,";
        et << "\n";
        if (!have && i == 0) std::cerr << "warning: --ellipsoids: " << hs.note << "\n";
      }
      ell = et.str();
    }
    const std::string s = text.str();
    writeFileAtomically(out, [&](std::FILE* f) { std::fputs(s.c_str(), f); });
    if (!o->ellipsoids.empty()) writeFileAtomically(o->ellipsoids, [&](std::FILE* f) { std::fputs(ell.c_str(), f); });
    std::cout << "localize: " << set.positions.size() << " positions x " << chosen.size() << " methods, " << okCount
              << " of " << rows << " ok -> " << out << "\n";
    return kExitOk;
  };
}

Action addCrlb(CLI::App& app) {
  auto* cmd = app.add_subcommand("crlb", "Cramer-Rao bound of the position at every sweep position");
  struct Opts {
    SceneArgs scene;
    std::string noise = "rel=0.01", gain = "unknown", model = "sum", out = "crlb.csv";
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*cmd);
  cmd->add_option("--noise", o->noise, "Gaussian noise on the powers: rel=X (sigma = X P) or abs=X (W)")->capture_default_str();
  cmd->add_option("--gain", o->gain, "unknown (Schur complement) or known")->capture_default_str();
  cmd->add_option("--model", o->model, "sum or product")->capture_default_str();
  cmd->add_option("--out", o->out, "Output CSV")->capture_default_str();
  return [o]() {
    const scenes::SceneDesc d = o->scene.load();
    const localizer::Array array = arrayOf(d);
    const localizer::NoiseModel noise = parseNoise("--noise", o->noise);
    if (o->gain != "unknown" && o->gain != "known") throw InputError("--gain " + o->gain + ": expected unknown or known");
    const auto model = parseModel(o->model);
    std::ostringstream text;
    text << "position,x,y,z,crlb_xx,crlb_xy,crlb_xz,crlb_yy,crlb_yz,crlb_zz,sqrt_trace,gdop\n";
    for (std::size_t i = 0; i < d.positions.size(); ++i) {
      const Vec3 p = d.positions.at(i);
      const auto c = localizer::cramerRao(array, p, model, d.simulation.gain, noise, o->gain == "unknown");
      text << i << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z());
      if (c.ok) {
        text << "," << num(c.cov(0, 0)) << "," << num(c.cov(0, 1)) << "," << num(c.cov(0, 2)) << "," << num(c.cov(1, 1))
             << "," << num(c.cov(1, 2)) << "," << num(c.cov(2, 2)) << "," << num(c.sqrtTrace) << "," << num(c.gdop) << "\n";
      } else {
        text << ",,,,,,,,\n";
      }
    }
    const std::string s = text.str();
    writeFileAtomically(o->out, [&](std::FILE* f) { std::fputs(s.c_str(), f); });
    std::cout << "crlb: " << d.positions.size() << " positions -> " << o->out << "\n";
    return kExitOk;
  };
}

}  // namespace glint::app
