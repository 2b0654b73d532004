#include "glint/studies/layout.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "glint/localizer/crlb.h"
#include "glint/localizer/registry.h"
#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

namespace fs = std::filesystem;

double sensorPlaneZ(const scenes::SceneDesc& d) {
  const double z = d.sensors.front().position_m.z();
  for (const auto& s : d.sensors)
    if (std::abs(s.position_m.z() - z) > 1e-9)
      throw InputError(d.path + ": sensors: the layout tools need every sensor in one plane z = const (sensor " + s.name +
                       " is at z = " + num(s.position_m.z()) + " m)");
  return z;
}

namespace {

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

localizer::NoiseModel onePercent() {
  localizer::NoiseModel noise;
  noise.rel = 0.01;
  return noise;
}

}  // namespace

PositionMeasures measuresAt(const localizer::Array& a, const Vec3& p, double gain) {
  PositionMeasures m;
  std::vector<Vec3> tangents;
  const std::size_t n = a.parts.empty() ? a.size() : 0;  // 000 Section IX's curves: co-located sensors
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
  const auto c = localizer::cramerRao(a, p, localizer::ForwardModel::Sum, gain, onePercent(), true);
  if (c.ok) m.crlb = c.sqrtTrace;
  m.gdop = c.gdop;  // NaN only where the range sums do not fix the position
  std::vector<Vec3> em, re;  // the emitting and the receiving elements (all of them when co-located)
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.emits(i)) em.push_back(a.emitters[i]);
    if (a.receives(i)) re.push_back(a.receivers[i]);
  }
  const auto es = localizer::ebrahimianScholtz(em, re, p);
  m.esProduct = es.product, m.esVolume = es.volume;
  return m;
}

LayoutAnalysis analyzeLayout(const scenes::SceneDesc& d) {
  sensorPlaneZ(d);
  LayoutAnalysis L;
  L.scene = d.path;
  const std::vector<Vec2> xy = sensorXY(d);
  const localizer::Array a = arrayOf(d);
  L.names = a.names;
  // 000 Section IX's circumcentres are those of co-located sensors: not defined for lone parts.
  if (d.separateParts()) L.coincidence = NAN;
  else {
    L.triangles = localizer::allCircumcentres(xy);
    L.coincidence = localizer::centreCoincidence(xy);
  }
  L.degenerate = L.coincidence < 1e-9;
  L.nearlyDegenerate = !L.degenerate && L.coincidence < localizer::kCentreCoincidenceWarning;
  if (d.sensors.size() == 4 && !d.separateParts()) {
    const std::array<Vec2, 4> s{xy[0], xy[1], xy[2], xy[3]};
    LayoutAnalysis::Eq20 e;
    e.centres = localizer::quadrilateralCentres(s);
    if (e.centres) {
      const localizer::Eq20 eq = localizer::sensorsFromCentres(*e.centres);
      e.rank = eq.rank;
      e.conditionNumber = eq.conditionNumber;
      if (eq.sensors) {
        double err = 0;
        for (int n = 0; n < 4; ++n) err = std::max(err, ((*eq.sensors)[std::size_t(n)] - s[std::size_t(n)]).norm());
        e.roundTripError = err;
      }
    }
    L.eq20 = e;
  }
  const scenes::PositionSet& sweep = d.gapSweep();
  double sumCrlb = 0;
  std::size_t okCrlb = 0;
  for (std::size_t i = 0; i < sweep.size(); ++i) {
    const Vec3 p = sweep.at(i);
    const PositionMeasures m = measuresAt(a, p, d.simulation.gain);
    L.positions.push_back(p);
    L.measures.push_back(m);
    if (std::isfinite(m.crlb)) L.worstCrlb = std::max(L.worstCrlb, m.crlb), sumCrlb += m.crlb, ++okCrlb;
    else ++L.singular;
    if (std::isfinite(m.minAngle)) L.minAngle = std::min(L.minAngle, m.minAngle);
  }
  if (okCrlb) L.meanCrlb = sumCrlb / double(okCrlb);
  if (L.minAngle == 180) L.minAngle = NAN;  // no two intersection curves (three sensors)
  L.identifiability = identifiabilityOf(d);
  return L;
}

void writeLayoutFiles(const LayoutAnalysis& L, const std::string& dir) {
  using Json = nlohmann::ordered_json;
  const OutputFolder folder(dir, "--out");
  Json js;
  js["scene"] = L.scene;
  js["sensors"] = L.names.size();
  std::ostringstream cc;
  cc << "triangle,i,j,k,names,centre_x,centre_y,radius\n";
  for (std::size_t t = 0; t < L.triangles.size(); ++t) {
    const auto& tc = L.triangles[t];
    cc << t << "," << tc.idx[0] << "," << tc.idx[1] << "," << tc.idx[2] << "," << L.names[std::size_t(tc.idx[0])]
       << L.names[std::size_t(tc.idx[1])] << L.names[std::size_t(tc.idx[2])] << "," << num(tc.centre.x()) << ","
       << num(tc.centre.y()) << "," << num(tc.radius) << "\n";
  }
  js["centre_coincidence"] = L.coincidence;
  js["centre_coincidence_definition"] = "spread of the circumcentres of every triangle / spread of the sensors (spread: RMS distance from the mean)";
  js["degenerate"] = L.degenerate;
  if (L.eq20) {
    Json e;
    if (L.eq20->centres) {
      e["centres_m"] = Json::array();
      for (const auto& c : *L.eq20->centres) e["centres_m"].push_back({c.x(), c.y()});
      e["rank"] = L.eq20->rank;
      e["condition_number"] = std::isfinite(L.eq20->conditionNumber) ? Json(L.eq20->conditionNumber) : Json(nullptr);
      e["degenerate"] = L.eq20->rank < 8;
      if (!std::isnan(L.eq20->roundTripError)) e["round_trip_error_m"] = L.eq20->roundTripError;
    } else {
      e["degenerate"] = true;
      e["note"] = "three sensors are collinear";
    }
    js["eq20"] = e;
  }
  std::ostringstream lc;
  lc << "position,x,y,z,min_curve_angle_deg,median_curve_angle_deg,crlb_sqrt_trace_m,gdop,es_product,es_volume\n";
  std::vector<double> npy;
  for (std::size_t i = 0; i < L.positions.size(); ++i) {
    const Vec3& p = L.positions[i];
    const PositionMeasures& m = L.measures[i];
    lc << i << "," << num(p.x()) << "," << num(p.y()) << "," << num(p.z()) << "," << num(m.minAngle) << "," << num(m.medianAngle)
       << "," << num(m.crlb) << "," << num(m.gdop) << "," << num(m.esProduct) << "," << num(m.esVolume) << "\n";
    for (double v : {m.minAngle, m.medianAngle, m.crlb, m.gdop, m.esProduct, m.esVolume}) npy.push_back(v);
  }
  js["positions"] = L.positions.size();
  js["crlb_noise"] = "rel=0.01, gain unknown, sum model";
  // Positions where the Fisher matrix is singular make the worst case unbounded.
  js["crlb_singular_positions"] = L.singular;
  js["crlb_worst_m"] = L.singular ? Json(nullptr) : Json(L.worstCrlb);
  js["crlb_mean_m"] = std::isfinite(L.meanCrlb) ? Json(L.meanCrlb) : Json(nullptr);
  js["min_curve_angle_deg"] = std::isfinite(L.minAngle) ? Json(L.minAngle) : Json(nullptr);
  auto ident = [](const localizer::LayoutIdentifiability& li) {
    return Json{{"identifiable", li.identifiable},
                {"reason", li.identifiable ? Json(nullptr) : Json(li.reason)},
                {"positions_checked", li.checked},
                {"rank_deficient_positions", li.rankDeficient},
                {"smallest_relative_singular_value", li.checked ? Json(li.worstRelativeSingularValue) : Json(nullptr)}};
  };
  js["identifiability"] = {{"model", "sum"},
                           {"threshold", localizer::kRankThreshold},
                           {"gain_unknown", ident(L.identifiability.unknownGain)},
                           {"gain_known", ident(L.identifiability.knownGain)}};
  js["npy"] = {{"file", "layout.npy"},
               {"shape", {L.positions.size(), 6}},
               {"fields", {"min_curve_angle_deg", "median_curve_angle_deg", "crlb_sqrt_trace_m", "gdop", "es_product", "es_volume"}}};
  const fs::path p(dir);
  FileSet files;
  files.write((p / "centres.csv").string(), cc.str());
  files.write((p / "layout.csv").string(), lc.str());
  files.write((p / "layout.npy").string(), npyBytes({L.positions.size(), 6}, npy.data()));
  files.write((p / "analysis.json").string(), js.dump(2) + "\n");
  files.commit();
}

const char* layoutObjectiveName(LayoutObjective o) {
  switch (o) {
    case LayoutObjective::CrlbWorst: return "crlb-worst";
    case LayoutObjective::CrlbMean: return "crlb-mean";
    case LayoutObjective::GapRms: return "gap-rms";
  }
  return "crlb-worst";
}

namespace {

// The scene with N sensors: its first N, or all plus copies of the last one (named S<k>)
// started on a circle around the board's centroid.
scenes::SceneDesc withSensorCount(const scenes::SceneDesc& d0, std::size_t n, const Polygon& board, double z) {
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
  return d;
}

LayoutObjectiveFn crlbObjective(const scenes::SceneDesc& d, const std::vector<Vec2>& all, double z, bool worst) {
  return [&d, all, z, worst](const std::vector<Vec2>& moved) {
    std::vector<Vec2> xy = all;
    std::copy(moved.begin(), moved.end(), xy.begin());
    const localizer::Array a = arrayAt(d, xy, z);
    const scenes::PositionSet& sweep = d.gapSweep();
    double agg = 0;
    for (std::size_t i = 0; i < sweep.size(); ++i) {
      const auto c = localizer::cramerRao(a, sweep.at(i), localizer::ForwardModel::Sum, d.simulation.gain, onePercent(), true);
      // A singular Fisher matrix anywhere makes either aggregate unbounded.
      if (!c.ok) return std::numeric_limits<double>::infinity();
      agg = worst ? std::max(agg, c.sqrtTrace) : agg + c.sqrtTrace / double(sweep.size());
    }
    return agg;
  };
}

LayoutObjectiveFn gapRmsObjective(const scenes::SceneDesc& d, const std::vector<Vec2>& all, double z, const localizer::Method* method) {
  return [&d, all, z, method](const std::vector<Vec2>& moved) {
    scenes::SceneDesc md = d;
    std::vector<Vec2> xy = all;
    std::copy(moved.begin(), moved.end(), xy.begin());
    for (std::size_t i = 0; i < d.sensors.size(); ++i) md.sensors[i].position_m = Vec3(xy[i].x(), xy[i].y(), z);
    const scenes::PositionSet& sweep = d.gapSweep();
    const SweepPowers sp = tracePositions(md, sweep, 0, d.simulation.samples, 0);
    const localizer::Array a = arrayOf(md);
    const std::size_t ns = a.size();
    double s2 = 0;
    for (std::size_t i = 0; i < sweep.size(); ++i) {
      localizer::Measurements m(ns);
      for (std::size_t k = 0; k < ns * ns; ++k) {
        const double P = sp.power(Eigen::Index(i), Eigen::Index(k));
        m.power(Eigen::Index(k / ns), Eigen::Index(k % ns)) = P > 0 ? P : std::nan("");
        m.stderr_(Eigen::Index(k / ns), Eigen::Index(k % ns)) = sp.stderr_(Eigen::Index(i), Eigen::Index(k));
      }
      const localizer::Estimate e = method->locate(a, m, localizer::Options{});
      // A failed estimate counts as an error of the layout's diameter.
      const double err = e.status == localizer::Status::Ok ? (e.position - sp.positions[i]).norm() : a.diameter();
      s2 += err * err;
    }
    return std::sqrt(s2 / double(sweep.size()));
  };
}

}  // namespace

LayoutOptimizeResult optimizeSensorLayout(const scenes::SceneDesc& d0, const LayoutOptimizeOptions& o) {
  if (d0.separateParts() || !d0.pairMask.empty())
    throw InputError(d0.path + ": layout optimize moves [[sensors]] (co-located pairs, every pair measured); this scene has "
                     "[[emitters]], [[receivers]] or a pairs list");
  const double z = sensorPlaneZ(d0);
  if (o.sensors != 0 && o.sensors < 3) throw InputError("--sensors " + std::to_string(o.sensors) + ": at least 3 sensors");
  if (o.sensors > 64) throw InputError("--sensors " + std::to_string(o.sensors) + ": at most 64 sensors");
  const localizer::Method* method = localizer::findMethod(o.method);
  if (!method) throw InputError("--methods " + o.method + ": unknown method (methods: " + localizer::methodNames() + ")");
  LayoutOptimizeResult r;
  r.scene = withSensorCount(d0, o.sensors == 0 ? d0.sensors.size() : o.sensors, o.board, z);
  const scenes::SceneDesc& d = r.scene;
  r.initial = sensorXY(d);
  r.positions = d.gapSweep().size();
  const LayoutObjectiveFn f = o.objective == LayoutObjective::GapRms
                                  ? gapRmsObjective(d, r.initial, z, method)
                                  : crlbObjective(d, r.initial, z, o.objective == LayoutObjective::CrlbWorst);
  if (o.objective != LayoutObjective::GapRms && !std::isfinite(f(r.initial))) {
    const localizer::LayoutIdentifiability li = identifiabilityOf(d).unknownGain;
    throw InputError("--objective " + std::string(layoutObjectiveName(o.objective)) +
                     " is infinite for the starting layout: the CRLB (gain unknown) does not exist at every position" +
                     (li.identifiable ? std::string() : " (" + li.reason + ")") +
                     "; start from a layout that is identifiable (glint layout analyze says) or use --objective gap-rms");
  }
  OptimizeOptions opt = o.optimizer;
  opt.minSpacing = o.minSpacing_m;
  for (const auto& p : r.initial) r.startOutsideBoard = r.startOutsideBoard || o.board.signedDistance(p) < 0;
  const OptimizeResult res = optimizeLayout(r.initial, o.board, f, opt, o.progress);
  if (!std::isfinite(res.objective)) {
    char spacing[64];
    std::snprintf(spacing, sizeof spacing, "%.6g %s", o.minSpacing_m / scenes::toMetres(1.0, d.units), scenes::unitName(d.units));
    throw InputError(res.feasibleLayouts == 0
                         ? "--board: no layout of " + std::to_string(r.initial.size()) + " sensors at least " + spacing +
                               " apart was found inside the board (the start, " + std::to_string(opt.restarts) +
                               " random starts and the optimiser's runs); a larger board, a smaller --min-spacing or fewer --sensors"
                         : "--objective " + std::string(layoutObjectiveName(o.objective)) + " is infinite for every layout found inside --board (" +
                               std::to_string(res.feasibleLayouts) + " scored)");
  }
  r.best = res.best;
  r.objective = res.objective;
  r.initialObjective = res.initialObjective;
  r.evaluations = res.evaluations;
  return r;
}

std::string layoutOptimizeTable(const LayoutOptimizeResult& r, LayoutObjective objective) {
  const scenes::SceneDesc& d = r.scene;
  const double unit = scenes::toMetres(1.0, d.units);
  std::ostringstream out;
  out << "layout optimize: objective " << layoutObjectiveName(objective) << " over " << r.positions << " positions, "
      << r.evaluations << " evaluations\n";
  out << "| sensor | before (" << scenes::unitName(d.units) << ") | after (" << scenes::unitName(d.units) << ") |\n|---|---|---|\n";
  for (std::size_t i = 0; i < r.initial.size(); ++i) {
    char b[160];
    std::snprintf(b, sizeof b, "| %s | (%.4g, %.4g) | (%.4g, %.4g) |\n", d.sensors[i].name.c_str(), r.initial[i].x() / unit,
                  r.initial[i].y() / unit, r.best[i].x() / unit, r.best[i].y() / unit);
    out << b;
  }
  out << "| " << layoutObjectiveName(objective) << " (m) | " << r.initialObjective << " | " << r.objective << " |\n";
  out << "improvement: " << r.initialObjective / r.objective << "x\n";
  return out.str();
}

std::string optimisedSceneToml(const LayoutOptimizeResult& r, LayoutObjective objective) {
  const scenes::SceneDesc& d = r.scene;
  const double z = d.sensors.front().position_m.z();
  std::vector<Vec3> pos;
  std::vector<Vec2> xy = r.initial;
  std::copy(r.best.begin(), r.best.end(), xy.begin());
  for (const auto& p : xy) pos.emplace_back(p.x(), p.y(), z);
  std::vector<std::string> names;
  for (const auto& s : d.sensors) names.push_back(s.name);
  return "# Optimised by glint layout optimize --objective " + std::string(layoutObjectiveName(objective)) + " (" +
         num(r.initialObjective) + " -> " + num(r.objective) + " m) from " + d.path + "\n" + scenes::sceneWithSensors(d, names, pos);
}

}  // namespace glint::studies
