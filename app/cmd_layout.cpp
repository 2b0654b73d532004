// glint layout analyze SCENE [--out DIR]
// glint layout optimize SCENE --sensors N --board POLYGON [--objective crlb-worst|crlb-mean|gap-rms]
//                       [--min-spacing D] [--restarts R] [--seed S] [--method M] [--out FILE.toml]
// Where to put the sensors (issue 7): 000 Section IX and 004 over the scene's study volume
// (the [gap] sweep, else [positions]).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "layout_opt.h"
#include "npy.h"
#include "study.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/frame.h"
#include "glint/localizer/layout.h"
#include "glint/localizer/methods.h"
#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"

namespace glint::app {

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

// The sensors must lie in one horizontal plane for the 2-D layout tools.
double sensorPlaneZ(const scenes::SceneDesc& d) {
  const double z = d.sensors.front().position_m.z();
  for (const auto& s : d.sensors)
    if (std::abs(s.position_m.z() - z) > 1e-9)
      throw InputError(d.path + ": sensors: the layout tools need every sensor in one plane z = const (sensor " + s.name +
                       " is at z = " + num(s.position_m.z()) + " m)");
  return z;
}

std::vector<Vec2> sensorXY(const scenes::SceneDesc& d) {
  std::vector<Vec2> v;
  for (const auto& s : d.sensors) v.push_back(s.position_m.head<2>());
  return v;
}

// The array with sensor i moved to xy[i] (offsets kept).
localizer::Array arrayAt(const scenes::SceneDesc& d, const std::vector<Vec2>& xy, double z) {
  localizer::Array a;
  for (std::size_t i = 0; i < d.sensors.size(); ++i) {
    const Vec3 p(xy[i].x(), xy[i].y(), z);
    a.names.push_back(d.sensors[i].name);
    a.emitters.push_back(p + d.sensors[i].emitterOffset_m);
    a.receivers.push_back(p + d.sensors[i].receiverOffset_m);
  }
  return a;
}

struct PositionMeasures {
  double minAngle = NAN, medianAngle = NAN, crlb = NAN, gdop = NAN, esProduct = NAN, esVolume = NAN;
};

PositionMeasures measuresAt(const localizer::Array& a, const Vec3& p, double gain) {
  PositionMeasures m;
  std::vector<Vec3> tangents;
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const Vec3 t = localizer::curveTangent(a.sensor(i), a.sensor(j), a.sensor(k), p);
        if (t.norm() > 0) tangents.push_back(t);
      }
  std::vector<double> ang;
  for (std::size_t i = 0; i < tangents.size(); ++i)
    for (std::size_t j = i + 1; j < tangents.size(); ++j) ang.push_back(localizer::curveAngle(tangents[i], tangents[j]) * 180 / M_PI);
  if (!ang.empty()) {
    std::sort(ang.begin(), ang.end());
    m.minAngle = ang.front();
    m.medianAngle = ang.size() % 2 ? ang[ang.size() / 2] : 0.5 * (ang[ang.size() / 2 - 1] + ang[ang.size() / 2]);
  }
  localizer::NoiseModel noise;
  noise.rel = 0.01;
  const auto c = localizer::cramerRao(a, p, localizer::ForwardModel::Sum, gain, noise, true);
  if (c.ok) m.crlb = c.sqrtTrace, m.gdop = c.gdop;
  const auto es = localizer::ebrahimianScholtz(a.emitters, a.receivers, p);
  m.esProduct = es.product, m.esVolume = es.volume;
  return m;
}

}  // namespace

Action addLayout(CLI::App& app) {
  auto* cmd = app.add_subcommand("layout", "Analyse or optimise the sensor layout (000 Section IX, 004)");
  cmd->require_subcommand(1);
  auto* an = cmd->add_subcommand("analyze", "Circumcentres, eq. 20, curve angles, CRLB, GDOP and 004's measures over the study volume");
  auto* op = cmd->add_subcommand("optimize", "Place N sensors inside a board outline to minimise an objective");
  struct Opts {
    SceneArgs scene, sceneOpt;
    std::string out = "layout", outToml, board, objective = "crlb-worst", method = "selig";
    int sensors = 0, restarts = 4, maxEval = 400, globalEval = -1;
    double minSpacing = 0.5;
    std::uint64_t seed = 1;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*an);
  an->add_option("--out", o->out, "Output folder")->capture_default_str();
  o->sceneOpt.add(*op);
  op->add_option("--sensors", o->sensors,
                 "N: the number of sensors to place (the scene's first N, or all plus copies of the last; default: the scene's)");
  op->add_option("--board", o->board, "The board outline in the scene's unit: \"x1,y1;x2,y2;...\"")->required();
  op->add_option("--objective", o->objective, "crlb-worst | crlb-mean (1 % noise, gain unknown) | gap-rms (ray-traced, --method)")
      ->capture_default_str();
  op->add_option("--method", o->method, "The localiser of gap-rms")->capture_default_str();
  op->add_option("--min-spacing", o->minSpacing, "Minimum distance between sensors, scene unit")->capture_default_str()->check(CLI::NonNegativeNumber);
  op->add_option("--restarts", o->restarts, "Random starts besides the scene's layout")->capture_default_str()->check(CLI::NonNegativeNumber);
  op->add_option("--max-evaluations", o->maxEval, "Objective evaluations per start")->capture_default_str()->check(CLI::PositiveNumber);
  op->add_option("--global-evaluations", o->globalEval,
                 "Evaluations of the global ISRES stage (default 3000 for the CRLB objectives, 0 for gap-rms)")
      ->check(CLI::NonNegativeNumber);
  op->add_option("--seed", o->seed, "Seed of the random starts")->capture_default_str();
  op->add_option("--out", o->outToml, "Write the optimised scene (TOML) here");
  return [o, an, op]() {
    namespace fs = std::filesystem;
    if (an->parsed()) {
      const scenes::SceneDesc d = o->scene.load();
      sensorPlaneZ(d);  // the layout tools need one horizontal sensor plane
      const std::vector<Vec2> xy = sensorXY(d);
      const localizer::Array a = arrayOf(d);
      fs::create_directories(o->out);
      nlohmann::ordered_json js;
      js["scene"] = d.path;
      js["sensors"] = d.sensors.size();
      // Circumcentres of every triangle.
      std::ostringstream cc;
      cc << "triangle,i,j,k,names,centre_x,centre_y,radius\n";
      const auto tris = localizer::allCircumcentres(xy);
      for (std::size_t t = 0; t < tris.size(); ++t) {
        const auto& tc = tris[t];
        cc << t << "," << tc.idx[0] << "," << tc.idx[1] << "," << tc.idx[2] << "," << a.names[std::size_t(tc.idx[0])]
           << a.names[std::size_t(tc.idx[1])] << a.names[std::size_t(tc.idx[2])] << "," << num(tc.centre.x()) << ","
           << num(tc.centre.y()) << "," << num(tc.radius) << "\n";
      }
      const double coincidence = localizer::centreCoincidence(xy);
      const bool degenerate = coincidence < 1e-9;
      js["centre_coincidence"] = coincidence;
      js["centre_coincidence_definition"] = "spread of the circumcentres of every triangle / spread of the sensors (spread: RMS distance from the mean)";
      js["degenerate"] = degenerate;
      if (degenerate)
        std::cerr << "warning: " << d.path << ": the layout is DEGENERATE: every circumcentre coincides (a square or a rectangle "
                  << "of sensors; 000 Section IX): all intersection curves coincide and the position cannot be determined\n";
      else if (coincidence < localizer::kCentreCoincidenceWarning)
        std::cerr << "warning: " << d.path << ": the circumcentres nearly coincide (spread ratio " << coincidence << " < "
                  << localizer::kCentreCoincidenceWarning << "): the intersection curves are nearly parallel (000 Section IX)\n";
      if (d.sensors.size() == 4) {
        std::array<Vec2, 4> s{xy[0], xy[1], xy[2], xy[3]};
        const auto qc = localizer::quadrilateralCentres(s);
        nlohmann::ordered_json e;
        if (qc) {
          const localizer::Eq20 eq = localizer::sensorsFromCentres(*qc);
          e["centres_m"] = nlohmann::ordered_json::array();
          for (const auto& c : *qc) e["centres_m"].push_back({c.x(), c.y()});
          e["rank"] = eq.rank;
          e["condition_number"] = std::isfinite(eq.conditionNumber) ? nlohmann::ordered_json(eq.conditionNumber) : nlohmann::ordered_json(nullptr);
          e["degenerate"] = eq.rank < 8;
          if (eq.sensors) {
            double err = 0;
            for (int n = 0; n < 4; ++n) err = std::max(err, ((*eq.sensors)[std::size_t(n)] - s[std::size_t(n)]).norm());
            e["round_trip_error_m"] = err;
          }
        } else {
          e["degenerate"] = true;
          e["note"] = "three sensors are collinear";
        }
        js["eq20"] = e;
      }
      // Measures over the study volume.
      const scenes::PositionSet& sweep = d.gapSweep();
      std::ostringstream lc;
      lc << "position,x,y,z,min_curve_angle_deg,median_curve_angle_deg,crlb_sqrt_trace_m,gdop,es_product,es_volume\n";
      std::vector<double> npy;
      double worstCrlb = 0, sumCrlb = 0, minAngle = 180;
      std::size_t okCrlb = 0, singular = 0;
      for (std::size_t i = 0; i < sweep.size(); ++i) {
        const Vec3 p = sweep.at(i);
        const PositionMeasures m = measuresAt(a, p, d.simulation.gain);
        lc << i << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << "," << num(m.minAngle) << ","
           << num(m.medianAngle) << "," << num(m.crlb) << "," << num(m.gdop) << "," << num(m.esProduct) << "," << num(m.esVolume) << "\n";
        for (double v : {m.minAngle, m.medianAngle, m.crlb, m.gdop, m.esProduct, m.esVolume}) npy.push_back(v);
        if (std::isfinite(m.crlb)) worstCrlb = std::max(worstCrlb, m.crlb), sumCrlb += m.crlb, ++okCrlb;
        else ++singular;
        if (std::isfinite(m.minAngle)) minAngle = std::min(minAngle, m.minAngle);
      }
      js["positions"] = sweep.size();
      js["crlb_noise"] = "rel=0.01, gain unknown, sum model";
      // Positions where the Fisher matrix is singular make the worst case unbounded.
      js["crlb_singular_positions"] = singular;
      js["crlb_worst_m"] = singular ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(worstCrlb);
      js["crlb_mean_m"] = okCrlb ? nlohmann::ordered_json(sumCrlb / double(okCrlb)) : nlohmann::ordered_json(nullptr);
      js["min_curve_angle_deg"] = minAngle;
      js["npy"] = {{"file", "layout.npy"},
                   {"shape", {sweep.size(), 6}},
                   {"fields", {"min_curve_angle_deg", "median_curve_angle_deg", "crlb_sqrt_trace_m", "gdop", "es_product", "es_volume"}}};
      const std::string c = cc.str(), l = lc.str(), j = js.dump(2) + "\n";
      writeFileAtomically((fs::path(o->out) / "centres.csv").string(), [&](std::FILE* f) { std::fputs(c.c_str(), f); });
      writeFileAtomically((fs::path(o->out) / "layout.csv").string(), [&](std::FILE* f) { std::fputs(l.c_str(), f); });
      writeFileAtomically((fs::path(o->out) / "layout.npy").string(), [&](std::FILE* f) { writeNpy(f, {sweep.size(), 6}, npy.data()); });
      writeFileAtomically((fs::path(o->out) / "analysis.json").string(), [&](std::FILE* f) { std::fputs(j.c_str(), f); });
      std::cout << "layout analyze: " << d.sensors.size() << " sensors, centre coincidence " << coincidence
                << (degenerate ? " (DEGENERATE)" : "") << ", worst CRLB "
                << (singular ? "unbounded (singular at " + std::to_string(singular) + " positions)" : num(worstCrlb) + " m")
                << ", smallest curve angle "
                << minAngle << " deg over " << sweep.size() << " positions -> " << o->out << "\n";
      return kExitOk;
    }
    // optimize: the optimised layout has N sensors, the scene's first N, or all of them plus
    // copies of the last one (named S<k>) started near the board's centroid.
    const scenes::SceneDesc d0 = o->sceneOpt.load();
    const double z = sensorPlaneZ(d0);
    const double unit = scenes::toMetres(1.0, d0.units);
    const Polygon board = parsePolygon(o->board, unit, "--board");
    if (o->sensors != 0 && o->sensors < 3)
      throw InputError("--sensors " + std::to_string(o->sensors) + ": at least 3 sensors");
    if (o->sensors > 64) throw InputError("--sensors " + std::to_string(o->sensors) + ": at most 64 sensors");
    const std::size_t n = o->sensors == 0 ? d0.sensors.size() : std::size_t(o->sensors);
    if (o->objective != "crlb-worst" && o->objective != "crlb-mean" && o->objective != "gap-rms")
      throw InputError("--objective " + o->objective + ": expected crlb-worst, crlb-mean or gap-rms");
    const localizer::Method* method = nullptr;
    for (const auto& m : localizer::methods())
      if (m.name == o->method) method = &m;
    if (!method) throw InputError("--method " + o->method + ": unknown method");
    scenes::SceneDesc d = d0;
    d.sensors.resize(std::min(n, d0.sensors.size()));
    Vec2 centroid = Vec2::Zero();
    for (const auto& v : board.v) centroid += v;
    centroid /= double(board.v.size());
    for (std::size_t k = d.sensors.size(); k < n; ++k) {
      scenes::SensorDesc s = d0.sensors.back();
      std::string name = "S" + std::to_string(k + 1);
      for (int suffix = 2; std::any_of(d.sensors.begin(), d.sensors.end(), [&](const auto& x) { return x.name == name; }); ++suffix)
        name = "S" + std::to_string(k + 1) + "_" + std::to_string(suffix);
      s.name = name;
      const double a = 2 * M_PI * double(k) / double(n);
      const double rad = 0.1 * (board.bboxMax() - board.bboxMin()).norm();
      s.position_m = Vec3(centroid.x() + rad * std::cos(a), centroid.y() + rad * std::sin(a), z);
      d.sensors.push_back(s);
    }
    const std::vector<Vec2> all = sensorXY(d);
    const std::vector<Vec2> initial = all;
    const scenes::PositionSet& sweep = d.gapSweep();
    auto layoutOf = [&](const std::vector<Vec2>& moved) {
      std::vector<Vec2> xy = all;
      std::copy(moved.begin(), moved.end(), xy.begin());
      return xy;
    };
    LayoutObjective f;
    if (o->objective != "gap-rms") {
      const bool worst = o->objective == "crlb-worst";
      f = [&, worst](const std::vector<Vec2>& moved) {
        const localizer::Array a = arrayAt(d, layoutOf(moved), z);
        localizer::NoiseModel noise;
        noise.rel = 0.01;
        double agg = 0;
        for (std::size_t i = 0; i < sweep.size(); ++i) {
          const auto c = localizer::cramerRao(a, sweep.at(i), localizer::ForwardModel::Sum, d.simulation.gain, noise, true);
          const double v = c.ok && std::isfinite(c.sqrtTrace) ? c.sqrtTrace : 1e3;
          agg = worst ? std::max(agg, v) : agg + v / double(sweep.size());
        }
        return agg;
      };
    } else {
      f = [&](const std::vector<Vec2>& moved) {
        scenes::SceneDesc moved_d = d;
        const auto xy = layoutOf(moved);
        for (std::size_t i = 0; i < d.sensors.size(); ++i) moved_d.sensors[i].position_m = Vec3(xy[i].x(), xy[i].y(), z);
        const SweepPowers sp = traceSweep(moved_d, sweep, 0, d.simulation.samples, 0, {});
        const localizer::Array a = arrayOf(moved_d);
        const std::size_t ns = a.size();
        double s2 = 0;
        for (std::size_t i = 0; i < sweep.size(); ++i) {
          localizer::Measurements m(ns);
          for (std::size_t k = 0; k < ns * ns; ++k) {
            const double P = sp.power(Eigen::Index(i), Eigen::Index(k));
            m.power(Eigen::Index(k / ns), Eigen::Index(k % ns)) = P > 0 ? P : std::nan("");
            m.stderr_(Eigen::Index(k / ns), Eigen::Index(k % ns)) = sp.stderr_(Eigen::Index(i), Eigen::Index(k));
          }
          const localizer::Estimate e = method->run(a, m, localizer::Options{});
          // A failed estimate counts as an error of the layout's diameter.
          const double err = e.status == localizer::Status::Ok ? (e.position - sp.positions[i]).norm() : a.diameter();
          s2 += err * err;
        }
        return std::sqrt(s2 / double(sweep.size()));
      };
    }
    OptimizeOptions opt;
    opt.minSpacing = o->minSpacing * unit;
    opt.seed = o->seed;
    opt.restarts = o->restarts;
    opt.maxEvaluations = o->maxEval;
    opt.globalEvaluations = o->globalEval >= 0 ? o->globalEval : (o->objective == "gap-rms" ? 0 : 3000);
    for (const auto& p : initial)
      if (board.signedDistance(p) < 0) std::cerr << "warning: the scene's layout is not inside --board: it only scores the start\n";
    const OptimizeResult r = optimizeLayout(initial, board, f, opt, [](int k, int of, double best) {
      std::cerr << "layout optimize: start " << k << "/" << of << " done, best objective " << best << "\n";
    });
    // Before/after table.
    std::cout << "layout optimize: objective " << o->objective << " over " << sweep.size() << " positions, " << r.evaluations
              << " evaluations\n";
    std::cout << "| sensor | before (" << scenes::unitName(d.units) << ") | after (" << scenes::unitName(d.units) << ") |\n|---|---|---|\n";
    for (std::size_t i = 0; i < n; ++i) {
      char b[160];
      std::snprintf(b, sizeof b, "| %s | (%.4g, %.4g) | (%.4g, %.4g) |\n", d.sensors[i].name.c_str(), initial[i].x() / unit,
                    initial[i].y() / unit, r.best[i].x() / unit, r.best[i].y() / unit);
      std::cout << b;
    }
    std::cout << "| " << o->objective << " (m) | " << r.initialObjective << " | " << r.objective << " |\n";
    std::cout << "improvement: " << r.initialObjective / r.objective << "x\n";
    if (!o->outToml.empty()) {
      std::vector<Vec3> pos;
      const auto xy = layoutOf(r.best);
      for (const auto& p : xy) pos.emplace_back(p.x(), p.y(), z);
      std::vector<std::string> names;
      for (const auto& s : d.sensors) names.push_back(s.name);
      const std::string text = "# Optimised by glint layout optimize --objective " + o->objective + " (" + num(r.initialObjective) +
                               " -> " + num(r.objective) + " m) from " + d.path + "\n" + scenes::sceneWithSensors(d, names, pos);
      writeFileAtomically(o->outToml, [&](std::FILE* fp) { std::fputs(text.c_str(), fp); });
      std::cout << "layout optimize: -> " << o->outToml << "\n";
    }
    return kExitOk;
  };
}

}  // namespace glint::app
