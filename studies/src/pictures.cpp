#include "glint/studies/pictures.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "glint/localizer/frame.h"
#include "glint/localizer/registry.h"
#include "glint/localizer/triangle.h"
#include "glint/optics/error.h"
#include "glint/raytrace/paths.h"
#include "glint/raytrace/sweep.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/surface.h"
#include "glint/optics/streams.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/gap.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

namespace {

std::vector<std::string> splitOn(const std::string& s, char c) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == c) {
      out.push_back(cur), cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

double parseNumber(const std::string& flag, const std::string& text) {
  const std::optional<double> v = finiteNumber(text);
  if (!v) throw InputError(flag + ": \"" + text + "\" is not a finite number");
  return *v;
}

// The intersection curve of every sensor triangle through the readings (000 Sections V-VI:
// eq. 9 with the cross-pair w = P^(-1/2)), as world polylines over the admissible range of
// r^2, points farther than `reach` from the array's centre dropped.
std::vector<std::vector<Vec3>> triangleCurves(const localizer::Array& a, const localizer::Measurements& m, double reach) {
  std::vector<std::vector<Vec3>> out;
  const std::size_t n = a.size();
  if (n < 3) return out;
  const auto frame = localizer::PlaneFrame::of(a);
  if (!frame.planar || frame.collinear) return out;
  const auto w = localizer::PairW::of(m, std::nullopt);
  std::vector<Vec2> s(n);
  Vec3 centre = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) s[i] = frame.toLocal(a.sensor(i)).head<2>(), centre += a.sensor(i) / double(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        const auto tri = localizer::Triangle::make(s[i], s[j], s[k], {int(i), int(j), int(k)});
        if (!tri) continue;
        const auto P = std::size_t(tri->pqs[0]), Q = std::size_t(tri->pqs[1]), S = std::size_t(tri->pqs[2]);
        const Eigen::Vector3d v(w.combined(Eigen::Index(P), Eigen::Index(Q)), w.combined(Eigen::Index(Q), Eigen::Index(S)),
                                w.combined(Eigen::Index(P), Eigen::Index(S)));
        if (!v.allFinite()) continue;
        const auto curve = localizer::spheroidCurve(*tri, v);
        const auto u = curve.admissibleU();
        if (!u) continue;
        const double lo = u->first;
        double hi = u->second;
        if (!std::isfinite(hi)) hi = std::max(4 * lo, lo + 1.0);
        std::vector<Vec3> line;
        const int N = 240;
        for (int t = 0; t <= N; ++t) {
          const double uu = lo + (hi - lo) * 0.5 * (1 - std::cos(kPi * t / N));
          const Vec3 p = frame.toWorld(tri->toWorld(curve.pointClamped(uu)));
          if (!p.allFinite() || (p - centre).norm() > reach) {
            if (line.size() > 1) out.push_back(line);
            line.clear();
            continue;
          }
          line.push_back(p);
        }
        if (line.size() > 1) out.push_back(line);
      }
  return out;
}

// The sensors projected on the plot's axes (hu, hv). Sensors whose labels would fall within
// 1e-3 of the array's extent of each other (a side view of a symmetric layout) share one
// label, "L2, L3", so that no name is drawn over another.
void markSensors(render::Axes& ax, const scenes::SceneDesc& d, int hu, int hv, double unit, int emitter, int receiver) {
  struct Label {
    double u, v;
    std::string text;
  };
  std::vector<Label> labels;
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (const auto& s : d.sensors)
    for (const Vec3& p : {Vec3(s.emitterPosition() / unit), Vec3(s.receiverPosition() / unit)})
      for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], p[a ? hv : hu]), hi[a] = std::max(hi[a], p[a ? hv : hu]);
  const double tol = 1e-3 * std::max(hi[0] - lo[0], hi[1] - lo[1]);
  for (std::size_t k = 0; k < d.sensors.size(); ++k) {
    const Vec3 e = d.sensors[k].emitterPosition() / unit, r = d.sensors[k].receiverPosition() / unit;
    const bool hiE = int(k) == emitter, hiR = int(k) == receiver;
    if (d.sensors[k].receives()) ax.points({r[hu]}, {r[hv]}, render::Marker::Square, render::kReceiverColour, hiR ? 13 : 9);
    if (d.sensors[k].emits()) ax.points({e[hu]}, {e[hv]}, render::Marker::Circle, render::kEmitterColour, hiE ? 10 : 6);
    const auto same = std::find_if(labels.begin(), labels.end(),
                                   [&](const Label& l) { return std::abs(l.u - e[hu]) <= tol && std::abs(l.v - e[hv]) <= tol; });
    if (same != labels.end()) same->text += ", " + d.sensors[k].name;
    else labels.push_back({e[hu], e[hv], d.sensors[k].name});
  }
  for (const Label& l : labels) ax.text(l.u, l.v, "  " + l.text, {0, 0, 0});
}

}  // namespace

void writeImage(const std::string& path, const render::Image& img) { writeFileAtomically(path, render::pngBytes(img)); }

render::PlotFormat plotFormatFor(const std::string& flag, const std::string& path) {
  if (const auto f = render::plotFormatOf(path)) return *f;
  throw InputError(flag + " " + path + ": a plot is written as .png, .svg or .pdf (the extension picks the format)");
}

render::PlotFormat plotFormatNamed(const std::string& flag, const std::string& name) {
  if (const auto f = render::plotFormatOf("x." + name)) return *f;
  throw InputError(flag + " " + name + ": expected png, svg or pdf");
}

const char* plotExtension(render::PlotFormat f) {
  return f == render::PlotFormat::Svg ? ".svg" : f == render::PlotFormat::Pdf ? ".pdf" : ".png";
}

void writePlot(const std::string& path, const render::Figure& f) { writeFileAtomically(path, f.encode(plotFormatFor("output", path))); }

localizer::Measurements readingsAt(const scenes::SceneDesc& d, std::size_t index, const Vec3& position, int threads) {
  const std::size_t n = d.sensors.size();
  localizer::Measurements m(n);
  m.truth = position;
  if (d.simulation.model == scenes::SimulationModel::Raytrace) {
    const SweepPowers sp = tracePositions(d, scenes::PositionSet::fromList({position}), index, d.simulation.samples, threads);
    for (std::size_t e = 0; e < n; ++e)
      for (std::size_t r = 0; r < n; ++r) {
        m.power(Eigen::Index(e), Eigen::Index(r)) = sp.power(0, Eigen::Index(e * n + r));
        m.stderr_(Eigen::Index(e), Eigen::Index(r)) = sp.stderr_(0, Eigen::Index(e * n + r));
      }
  } else {
    for (std::size_t e = 0; e < n; ++e)
      for (std::size_t r = 0; r < n; ++r)
        if (d.measured(e, r))
          m.power(Eigen::Index(e), Eigen::Index(r)) = raytrace::idealPower(d, *scenes::idealModelOf(d.simulation.model), position, e, r);
  }
  return m;
}

double commonGain(const scenes::SceneDesc& d, const localizer::Measurements& m, const Vec3& position) {
  // bestCommonGain's factor on the scene's eq. 1 gain, times that gain: exp(mean ln(P s^2)).
  return d.simulation.gain * bestCommonGain(d, optics::IdealModel::Sum, position, [&](std::size_t e, std::size_t r) {
           return m.power(Eigen::Index(e), Eigen::Index(r));
         });
}

OverlayRequest parseShow(const std::vector<std::string>& items) {
  OverlayRequest r;
  for (const auto& list : items)
    for (const auto& it : splitOn(list, ',')) {
      if (it == "rays") r.rays = true;
      else if (it == "spheroid") r.spheroid = true;
      else if (it == "curves") r.curves = true;
      else if (it == "estimates") r.estimates = true;
      else if (it == "glints") r.glints = true;
      else if (it == "all") r.rays = r.spheroid = r.curves = r.estimates = r.glints = true;
      else if (it.empty()) continue;
      else throw InputError("--show: unknown overlay \"" + it + "\" (rays, spheroid, curves, estimates, glints, all)");
    }
  return r;
}

void parsePair(const scenes::SceneDesc& d, const std::string& text, OverlayRequest& r) {
  const auto parts = splitOn(text, ',');
  auto find = [&](const std::string& name) {
    for (std::size_t k = 0; k < d.sensors.size(); ++k)
      if (d.sensors[k].name == name) return int(k);
    throw InputError("--pair " + text + ": no sensor named \"" + name + "\" in " + d.path);
  };
  if (parts.size() != 2) throw InputError("--pair " + text + ": expected EMITTER,RECEIVER (sensor names)");
  r.emitter = find(parts[0]);
  r.receiver = find(parts[1]);
  if (!d.measured(std::size_t(r.emitter), std::size_t(r.receiver)))
    throw InputError("--pair " + text + ": the scene does not measure " + parts[0] + " -> " + parts[1] +
                     " (an emitter and a receiver of its pairs)");
}

void defaultPair(const scenes::SceneDesc& d, OverlayRequest& r) {
  const std::size_t n = d.sensors.size();
  if (n >= 2 && d.measured(0, 1)) {
    r.emitter = 0, r.receiver = 1;
    return;
  }
  for (std::size_t k = 0; k < n * n; ++k)
    if (d.measured(k / n, k % n)) {
      r.emitter = int(k / n), r.receiver = int(k % n);
      return;
    }
}

render::Overlays makeOverlays(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, std::size_t index,
                              const Vec3& position, const localizer::Measurements& m, const OverlayRequest& r) {
  render::Overlays ov;
  const render::SceneExtent ext = render::sceneExtent(d, g, position);
  if (r.rays) {
    for (auto& p : raytrace::samplePaths(d, g, index, position, r.raysPerEmitter, 0.25 * ext.radius))
      ov.rays.push_back({std::move(p.points), p.power});
  }
  const double gain = commonGain(d, m, position);
  if (r.spheroid && r.emitter < int(d.sensors.size()) && r.receiver < int(d.sensors.size())) {
    const double P = m.power(r.emitter, r.receiver);
    if (P > 0 && gain > 0)
      ov.spheroid = render::Overlays::Spheroid{d.sensors[std::size_t(r.emitter)].emitterPosition(),
                                               d.sensors[std::size_t(r.receiver)].receiverPosition(), std::sqrt(gain / P)};
  }
  const localizer::Array a = arrayOf(d);
  if (r.curves) ov.curves = triangleCurves(a, m, 2.0 * ext.radius);
  if (r.estimates) {
    ov.truth = position;
    for (const auto& method : localizer::methods()) {
      const auto e = method.run(a, m, localizer::Options{});
      if (e.status == localizer::Status::Ok) ov.estimates.push_back({method.name, e.position});
    }
  }
  if (r.glints) ov.glints = glintPoints(d, g, position);
  return ov;
}

render::Camera objectCloseUp(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, const Vec3& position) {
  const scenes::PlaneRect rect = scenes::sensorPlaneRect(d);
  const scenes::TriangleMesh m = g.placed(position);
  const Vec3 centre = m.vertices.empty() ? position : Vec3(0.5 * (m.bboxMin() + m.bboxMax()));
  const double rho = m.vertices.empty() ? 1e-3 : std::max(0.5 * (m.bboxMax() - m.bboxMin()).norm(), 1e-4);
  const double h = std::max((centre - rect.origin).dot(rect.normal), rho);
  const double az = -115.0 * kPi / 180;  // render::defaultCamera's azimuth
  const Vec3 across = std::cos(az) * rect.u + std::sin(az) * rect.v;
  render::Camera c;
  c.target = centre, c.up = rect.normal;
  c.eye = centre + std::max(3.0 * rho, 1.2 * h) * across - 0.85 * h * rect.normal;
  c.fov_deg = std::clamp(2 * std::atan(1.25 * rho / (c.eye - centre).norm()) * 180 / kPi, 5.0, 120.0);
  return c;
}

std::vector<render::Overlays::GlintPoint> glintPoints(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g, const Vec3& position,
                                                      std::optional<std::pair<std::size_t, std::size_t>> pair) {
  const scenes::SurfaceQuery q(g, position);
  const std::size_t n = d.sensors.size();
  std::vector<render::Overlays::GlintPoint> out;
  for (std::size_t k = 0; k < n * n; ++k) {
    const std::size_t e = k / n, r = k % n;
    if (pair ? std::make_pair(e, r) != *pair : !d.measured(e, r)) continue;
    out.push_back({d.sensors[e].name + " -> " + d.sensors[r].name, q.glintPoint(d.sensors[e].emitterPosition(), d.sensors[r].receiverPosition())});
  }
  return out;
}

double curvesMiss(const std::vector<std::vector<Vec3>>& curves, const Vec3& pos) {
  double worst = 0;
  for (const auto& c : curves) {
    double best = 1e300;
    for (std::size_t k = 1; k < c.size(); ++k) {
      const Vec3 ab = c[k] - c[k - 1];
      const double t = std::clamp((pos - c[k - 1]).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
      best = std::min(best, (pos - (c[k - 1] + t * ab)).norm());
    }
    worst = std::max(worst, best);
  }
  return worst;
}

Vec3 parsePoint(const std::string& flag, const std::string& text, scenes::LengthUnit unit) {
  const auto parts = splitOn(text, ',');
  if (parts.size() != 3) throw InputError(flag + ": expected three comma-separated numbers");
  Vec3 v;
  for (int k = 0; k < 3; ++k) v[k] = scenes::toMetres(parseNumber(flag, parts[std::size_t(k)]), unit);
  return v;
}

LayoutPanel layoutPanelOf(const scenes::SceneDesc& d, const Vec3& point, const std::string& title) {
  LayoutPanel p;
  p.title = title;
  for (const auto& s : d.sensors) p.sensors.push_back(s.position_m.head<2>()), p.names.push_back(s.name);
  p.point = point;
  if (d.separateParts() || !d.pairMask.empty()) {
    const std::size_t n = d.sensors.size();
    for (const auto& s : d.sensors) p.parts.push_back(s.part);
    for (std::size_t k = 0; k < n * n; ++k)
      if (d.measured(k / n, k % n)) p.pairs.push_back({k / n, k % n});
  }
  return p;
}

void checkSweepIndex(const std::string& flag, std::size_t index, const scenes::SceneDesc& d) {
  if (index < d.positions.size()) return;
  throw InputError(flag + " " + std::to_string(index) + ": the scene has " + std::to_string(d.positions.size()) + " sweep positions (0.." +
                   std::to_string(d.positions.size() - 1) + ")");
}

render::Camera parseCamera(const std::vector<std::string>& tokens, const render::Camera& base, scenes::LengthUnit unit,
                           const std::string& flag) {
  render::Camera c = base;
  std::vector<std::string> items;
  for (const auto& t : tokens) {
    std::istringstream in(t);
    std::string w;
    while (in >> w) items.push_back(w);
  }
  std::vector<std::string> seen;
  for (const auto& it : items) {
    const auto eq = it.find('=');
    if (eq == std::string::npos) throw InputError(flag + " " + it + ": expected KEY=VALUE (eye, target, up, fov)");
    const std::string key = it.substr(0, eq), val = it.substr(eq + 1);
    if (std::find(seen.begin(), seen.end(), key) != seen.end())
      throw InputError(flag + " " + it + ": " + key + " is given twice (the camera takes each of eye, target, up, fov once)");
    seen.push_back(key);
    if (key == "fov") {
      c.fov_deg = parseNumber(flag + " fov", val);
      if (!(c.fov_deg > 0.5 && c.fov_deg < 170)) throw InputError(flag + " fov=" + val + ": must be in (0.5, 170) degrees");
      continue;
    }
    if (key == "eye" || key == "target") {
      const Vec3 v = parsePoint(flag + " " + it, val, unit);
      if (!(v.cwiseAbs().maxCoeff() <= 1e6)) throw InputError(flag + " " + it + ": out of range (within 1e6 m, as the scene's positions)");
      (key == "eye" ? c.eye : c.target) = v;
    } else if (key == "up") {
      const Vec3 v = parsePoint(flag + " " + it, val, scenes::LengthUnit::Metre);
      if (!(v.cwiseAbs().maxCoeff() > 0)) throw InputError(flag + " up=" + val + ": must not be zero");
      c.up = v.stableNormalized();  // any magnitude a double holds
    } else {
      throw InputError(flag + " " + it + ": unknown key \"" + key + "\" (eye, target, up, fov)");
    }
  }
  if (!((c.eye - c.target).norm() > 0)) throw InputError(flag + ": eye and target coincide");
  const Vec3 view = (c.target - c.eye).normalized();
  // A view along the default up (a top view) without an up of the user's: +y up (north up,
  // as a map), else +x.
  if (std::find(seen.begin(), seen.end(), "up") == seen.end() && !(view.cross(c.up).norm() > 1e-6))
    c.up = std::abs(view.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  if (!(view.cross(c.up).norm() > 1e-6)) throw InputError(flag + ": up is parallel to the view direction");
  return c;
}

render::Colour parseColour(const std::string& flag, const std::string& text) {
  if (text == "white") return {1, 1, 1};
  if (text == "black") return {0, 0, 0};
  if (text.size() == 7 && text[0] == '#') {
    render::Colour c{};
    for (int k = 0; k < 3; ++k) {
      const std::string h = text.substr(std::size_t(1 + 2 * k), 2);
      if (!std::isxdigit(static_cast<unsigned char>(h[0])) || !std::isxdigit(static_cast<unsigned char>(h[1])))
        throw InputError(flag + " " + text + ": expected #rrggbb");
      c[std::size_t(k)] = std::stoi(h, nullptr, 16) / 255.0;
    }
    return c;
  }
  const auto parts = splitOn(text, ',');
  if (parts.size() == 3) {
    render::Colour c{};
    for (int k = 0; k < 3; ++k) {
      c[std::size_t(k)] = parseNumber(flag, parts[std::size_t(k)]);
      if (c[std::size_t(k)] < 0 || c[std::size_t(k)] > 1) throw InputError(flag + " " + text + ": components must be in [0, 1]");
    }
    return c;
  }
  throw InputError(flag + " " + text + ": expected white, black, #rrggbb or r,g,b (0..1)");
}

std::optional<Slice> parseSlice(const std::string& text, scenes::LengthUnit unit) {
  if (text.size() < 3 || text[1] != '=' || (text[0] != 'x' && text[0] != 'y' && text[0] != 'z')) return std::nullopt;
  Slice s;
  s.axis = text[0];
  s.level = scenes::toMetres(parseNumber("--slice", text.substr(2)), unit);
  if (!(std::abs(s.level) <= 1e6)) throw InputError("--slice " + text + ": out of range (within 1e6 m, as the scene's positions)");
  return s;
}

Slice defaultSlice(const scenes::SceneDesc& d) {
  Slice s;
  s.axis = 'z';
  const auto& ps = d.gapSweep();
  double z = 0;
  if (ps.isGrid()) {
    z = 0.5 * (ps.gridMin_m().z() + ps.gridMax_m().z());
  } else {
    for (std::size_t i = 0; i < ps.size(); ++i) z += ps.at(i).z() / double(ps.size());
  }
  s.level = z;
  return s;
}

namespace {

// The cells of a slice: the sensor-plane rectangle across, 0.15x to 1.5x the sweep's height
// up; axes hu (across) and hv (up the picture) of the held axis ax; g has the extent in scene
// units and no values yet; pts the cell centres (metres), row by row; above: whether each lies
// above the sensors' plane (the side its normal faces), where an object can be.
struct SliceCells {
  int ax = 2, hu = 0, hv = 1;
  std::vector<Vec3> pts;
  std::vector<char> above;
  render::Grid2 g;
  // v, with NaN (no value, drawn grey) at the cells on or below the sensors' plane.
  double valueAt(std::size_t i, double v) const { return above[i] ? v : std::nan(""); }
};

SliceCells sliceCells(const scenes::SceneDesc& d, const Slice& s) {
  SliceCells c;
  const int n = s.n;
  const scenes::PlaneRect rect = scenes::sensorPlaneRect(d);
  const int ax = c.ax = s.axis - 'x';
  const int hu = c.hu = ax == 0 ? 1 : 0, hv = c.hv = ax == 2 ? 1 : 2;
  Vec3 lo = rect.origin.cwiseMin(rect.origin + rect.width * rect.u + rect.height * rect.v);
  Vec3 hi = rect.origin.cwiseMax(rect.origin + rect.width * rect.u + rect.height * rect.v);
  double top = 0;
  const auto& ps = d.gapSweep();
  for (std::size_t i = 0; i < ps.size() && i < 100000; ++i) top = std::max(top, ps.at(i).z());
  if (ps.isGrid()) top = std::max(top, ps.gridMax_m().z());
  if (!(top > 0)) top = 0.5 * std::max(rect.width, rect.height);
  lo.z() = 0.15 * top, hi.z() = 1.5 * top;
  if (s.within)
    for (const int a : {hu, hv}) lo[a] = s.within->first[a], hi[a] = s.within->second[a];
  std::vector<Vec3>& pts = c.pts;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      Vec3 p;
      p[ax] = s.level;
      p[hu] = lo[hu] + (i + 0.5) * (hi[hu] - lo[hu]) / n;
      p[hv] = lo[hv] + (j + 0.5) * (hi[hv] - lo[hv]) / n;
      pts.push_back(p);
    }
  render::Grid2& g = c.g;
  g.nx = g.ny = n;
  const double unit = scenes::toMetres(1.0, d.units);
  g.x0 = lo[hu] / unit, g.x1 = hi[hu] / unit, g.y0 = lo[hv] / unit, g.y1 = hi[hv] / unit;
  for (const Vec3& p : pts) c.above.push_back((p - rect.origin).dot(rect.normal) > 0);
  if (std::none_of(c.above.begin(), c.above.end(), [](char a) { return a != 0; })) {
    char t[160];
    std::snprintf(t, sizeof t, "slice %c = %.6g %s lies on or below the sensors' plane, where no object can be", s.axis, s.level / unit,
                  scenes::unitName(d.units));
    throw InputError(d.path + ": " + t);
  }
  return c;
}

}  // namespace

namespace {

// The map of one pair on the slice's cells: g holds its values (NaN where no object can be).
render::Figure intensityFigure(const scenes::SceneDesc& d, const SliceCells& cells, const render::Grid2& g, int emitter, int receiver,
                               const Slice& s, int width, int height) {
  const int ax = cells.ax, hu = cells.hu, hv = cells.hv;
  const double unit = scenes::toMetres(1.0, d.units);
  double vmin = 1e300, vmax = 0;
  for (double v : g.v)
    if (v > 0 && std::isfinite(v)) vmin = std::min(vmin, v), vmax = std::max(vmax, v);  // a cell on a sensor is infinite
  if (!(vmax > 0)) {
    char t[200];
    std::snprintf(t, sizeof t, "slice %c = %.6g %s: %s -> %s has no power at any cell above the sensors' plane (every cell is dark)",
                  s.axis, s.level / unit, scenes::unitName(d.units), d.sensors[std::size_t(emitter)].name.c_str(),
                  d.sensors[std::size_t(receiver)].name.c_str());
    throw InputError(d.path + ": " + t);
  }
  if (vmax <= vmin) vmax = vmin * 10;
  render::Figure f(width, height);
  auto& a = f.axes(0, 0.04, 1, 0.96, true);
  // A vertical slice also shows the sensor plane (z = 0), where the sensors are marked.
  const double yBottom = ax == 2 ? g.y0 : std::min(g.y0, -0.05 * (g.y1 - g.y0));
  a.limits(g.x0, g.x1, yBottom, g.y1, true);
  a.heatmap(g, render::Colormap::Viridis, vmin, vmax, "power (W), log scale", true);
  // Iso-power contours at each decade.
  std::vector<double> levels;
  for (double l = std::ceil(std::log10(vmin)); l <= std::log10(vmax); l += 1) levels.push_back(l);
  render::Grid2 lg = g;
  for (double& v : lg.v) v = v > 0 && std::isfinite(v) ? std::log10(v) : std::nan("");
  a.contour(lg, levels, {1, 1, 1}, 1.0, true);  // dashed white: every decade
  markSensors(a, d, hu, hv, unit, emitter, receiver);  // vertical slices: their projection on the slice
  const std::string u = scenes::unitName(d.units);
  a.labels(std::string(1, char('x' + hu)) + " (" + u + ")", std::string(1, char('x' + hv)) + " (" + u + ")");
  char t[200];
  std::snprintf(t, sizeof t, "P(%s -> %s), %s = %.4g %s, %s (dashed: decades)", d.sensors[std::size_t(emitter)].name.c_str(),
                d.sensors[std::size_t(receiver)].name.c_str(), std::string(1, s.axis).c_str(), s.level / unit, u.c_str(),
                scenes::simulationModelName(d.simulation.model));
  a.title(t);
  return f;
}

}  // namespace

std::vector<render::Figure> intensityMapPlots(const scenes::SceneDesc& d, const std::vector<std::pair<int, int>>& pairs, const Slice& s,
                                              int threads, int width, int height) {
  const SliceCells cells = sliceCells(d, s);
  const std::size_t N = d.sensors.size();
  std::optional<SweepPowers> sp;  // a ray-traced scene: every pair of every cell, traced once
  std::optional<optics::IdealModel> model;
  if (d.simulation.model == scenes::SimulationModel::Raytrace)
    sp = tracePositions(d, scenes::PositionSet::fromList(cells.pts), optics::streams::kIntensityMapPositions, d.simulation.samples,
                        threads);
  else
    model = *scenes::idealModelOf(d.simulation.model);
  std::vector<render::Figure> out;
  for (const auto& [emitter, receiver] : pairs) {
    render::Grid2 g = cells.g;
    const std::size_t k = std::size_t(emitter) * N + std::size_t(receiver);
    for (std::size_t i = 0; i < cells.pts.size(); ++i) {
      const double v = sp ? sp->power(Eigen::Index(i), Eigen::Index(k))
                          : raytrace::idealPower(d, *model, cells.pts[i], std::size_t(emitter), std::size_t(receiver));
      g.v.push_back(cells.valueAt(i, v));
    }
    out.push_back(intensityFigure(d, cells, g, emitter, receiver, s, width, height));
  }
  return out;
}

render::Figure intensityMapPlot(const scenes::SceneDesc& d, int emitter, int receiver, const Slice& s, int threads, int width,
                               int height) {
  return std::move(intensityMapPlots(d, {{emitter, receiver}}, s, threads, width, height).front());
}

namespace {

Slice crlbSlice(const scenes::SceneDesc& d, Slice s, const CrlbOptions& o) {
  if (s.within || !o.calibrated) return s;
  Vec3 lo = o.calibrated->lo, hi = o.calibrated->hi;
  for (const auto& sd : d.sensors) {
    lo = lo.cwiseMin(sd.emitterPosition()).cwiseMin(sd.receiverPosition());
    hi = hi.cwiseMax(sd.emitterPosition()).cwiseMax(sd.receiverPosition());
  }
  // Up the slice: the box's heights alone (a side view shows the sensor plane below them anyway).
  lo.z() = o.calibrated->lo.z(), hi.z() = o.calibrated->hi.z();
  const Vec3 pad = 0.1 * (hi - lo);
  s.within = std::make_pair(Vec3(lo - pad), Vec3(hi + pad));
  s.within->first.z() = std::max(s.within->first.z(), 0.5 * lo.z());
  return s;
}

}  // namespace

CrlbMaps crlbMaps(const scenes::SceneDesc& d, const Slice& given, const CrlbOptions& o) {
  const Slice s = crlbSlice(d, given, o);
  const SliceCells cells = sliceCells(d, s);
  CrlbMaps m;
  m.sqrtTrace = m.gdop = cells.g;
  const CrlbResult r = crlbOver(arrayOf(d), cells.pts, o);
  for (std::size_t i = 0; i < r.bounds.size(); ++i) {
    const auto& b = r.bounds[i];
    m.sqrtTrace.v.push_back(cells.valueAt(i, b.ok && std::isfinite(b.sqrtTrace) ? b.sqrtTrace : std::nan("")));
    m.gdop.v.push_back(cells.valueAt(i, std::isfinite(b.gdop) ? b.gdop : std::nan("")));
  }
  // A map with no value: the note of its first cell above the sensors' plane.
  auto why = [&](const render::Grid2& g, const char* none) -> std::string {
    if (std::any_of(g.v.begin(), g.v.end(), [](double v) { return std::isfinite(v); })) return "";
    for (std::size_t i = 0; i < r.bounds.size(); ++i)
      if (cells.above[i] && !r.bounds[i].note.empty()) return r.bounds[i].note;
    return none;
  };
  m.sqrtTraceNote = why(m.sqrtTrace, "no finite bound");
  m.gdopNote = why(m.gdop, "no finite GDOP");
  return m;
}

render::Figure crlbMapPlot(const scenes::SceneDesc& d, const Slice& s, const CrlbOptions& o, int width, int height,
                           std::vector<std::string>* warnings) {
  const CrlbMaps m = crlbMaps(d, s, o);
  Slice axesOnly = crlbSlice(d, s, o);
  axesOnly.n = 2;
  const SliceCells cells = sliceCells(d, axesOnly);  // the axes only
  const double unit = scenes::toMetres(1.0, d.units);
  const std::string u = scenes::unitName(d.units);
  render::Figure f(width, height);
  const std::pair<const render::Grid2*, const char*> panels[] = {{&m.sqrtTrace, "sqrt(trace CRLB) (mm), log scale"},
                                                                  {&m.gdop, "GDOP of the range sums, log scale"}};
  for (int k = 0; k < 2; ++k) {
    render::Grid2 g = *panels[k].first;
    if (k == 0)
      for (double& v : g.v) v *= 1e3;  // mm
    double vmin = 1e300, vmax = 0;
    for (double v : g.v)
      if (v > 0 && std::isfinite(v)) vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    if (!(vmax > 0)) vmin = 1, vmax = 10;
    if (vmax <= vmin * 1.001) vmin /= 1.5, vmax *= 1.5;
    auto& a = f.axes(0.5 * k, 0.07, 0.5, 0.93, true);
    const double yBottom = cells.ax == 2 ? g.y0 : std::min(g.y0, -0.05 * (g.y1 - g.y0));
    a.limits(g.x0, g.x1, yBottom, g.y1, true);
    a.heatmap(g, render::Colormap::Viridis, vmin, vmax, panels[k].second, true);
    markSensors(a, d, cells.hu, cells.hv, unit, -1, -1);
    a.labels(std::string(1, char('x' + cells.hu)) + " (" + u + ")", std::string(1, char('x' + cells.hv)) + " (" + u + ")");
    const std::string& why = k == 0 ? m.sqrtTraceNote : m.gdopNote;
    const char* name = k == 0 ? "Cramer-Rao bound" : "GDOP";
    const bool outside = why.rfind("outside the calibrated box", 0) == 0;
    a.title(!why.empty() ? std::string(name) + (outside ? ": outside the calibrated box" : ": all singular")
                         : k == 0 ? "Cramer-Rao bound of the position" : "Geometric dilution of precision");
    if (!why.empty() && warnings) warnings->push_back(std::string("the ") + name + " is missing at every cell of the slice: " + why);
  }
  char t[240];
  char noise[64];
  if (o.sigma) std::snprintf(noise, sizeof noise, "the scene's [noise]");
  else if (o.noise.rel > 0) std::snprintf(noise, sizeof noise, "noise %.3g P", o.noise.rel);
  else std::snprintf(noise, sizeof noise, "noise %.3g W", o.noise.abs);
  const char* model = o.calibrated ? "calibrated" : o.model == localizer::ForwardModel::Sum ? "sum" : "product";
  std::snprintf(t, sizeof t, "%s = %.4g %s: %s model, %s, gain %s (grey: %s)", std::string(1, s.axis).c_str(), s.level / unit, u.c_str(),
                model, noise, o.gainUnknown ? "unknown" : "known", o.calibrated ? "singular or outside the calibrated box" : "singular");
  f.title(t);
  return f;
}

render::Overlays::ObjectColours objectIrradiance(const scenes::SceneDesc& d, const scenes::ObjectGeometry& drawn, std::size_t index,
                                                 const Vec3& position, std::size_t emitter, int threads,
                                                 std::optional<std::size_t> receiver) {
  if (emitter >= d.sensors.size() || !d.sensors[emitter].emits())
    throw InputError("object irradiance: " + (emitter < d.sensors.size() ? d.sensors[emitter].name : std::string("?")) + " is not an emitter");
  if (d.material.model == scenes::MaterialModel::Mirror)
    throw InputError(d.path + ": material.model: the object's irradiance is traced by the Monte Carlo estimator of diffuse "
                              "materials; a mirror has deterministic terms only (use lambert, phong or cone)");
  raytrace::TraceOptions to = traceOptionsOf(d, d.simulation.samples, threads);
  to.objectMaps = true;
  to.bidirectional = false;  // the object map is the emitter side's (raytrace::ObjectMap)
  const scenes::ObjectGeometry traced = scenes::buildObject(d, 0);
  const raytrace::PositionPowers pp = raytrace::Transport(d, traced, to).simulate(index, position);
  const raytrace::ObjectCells cells = raytrace::ObjectCells::of(traced);
  const raytrace::ObjectMap& m = pp.objectMaps.at(emitter);
  if (receiver && (*receiver >= m.detected.size() || m.detected[*receiver].empty()))
    throw InputError("object colours: " + d.sensors.at(*receiver).name + " is not a receiver");
  const std::vector<double>& values = receiver ? m.detected[*receiver] : m.incident;
  const scenes::TriangleMesh mesh = drawn.placed(position);
  render::Overlays::ObjectColours oc;
  oc.label = receiver ? "light reaching " + d.sensors[*receiver].name + " from " + d.sensors[emitter].name + ", per area (W/m^2)"
                      : "irradiance from " + d.sensors[emitter].name + " (W/m^2)";
  double hi = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    std::size_t c = t;
    if (cells.sphere) {
      const Vec3 centroid = (mesh.vertices[std::size_t(tri[0])] + mesh.vertices[std::size_t(tri[1])] + mesh.vertices[std::size_t(tri[2])]) / 3.0;
      c = cells.cellOf(centroid - position);
    }
    const double E = c < values.size() ? values[c] / cells.area(c, traced.radius_m(), traced.mesh) : std::nan("");
    oc.perTriangle.push_back(E);
    if (E > 0) hi = std::max(hi, E);
  }
  oc.hi = hi > 0 ? hi : 1;
  oc.lo = oc.hi * 1e-3;  // three decades
  return oc;
}

render::Figure irradianceMapPlot(const scenes::SceneDesc& d, std::size_t index, int res, int threads, int width, int height) {
  raytrace::TraceOptions to = traceOptionsOf(d, d.simulation.samples, threads);
  to.mapResolution = res;
  const auto geometry = scenes::buildObject(d);
  const raytrace::Transport t(d, geometry, to);
  const Vec3 pos = d.positions.at(index);
  const raytrace::PositionPowers pp = t.simulate(index, pos);
  const raytrace::MapGrid mg = raytrace::MapGrid::of(d, res);
  std::vector<std::size_t> emitters;  // one panel per emitter (lone receivers have no map)
  for (std::size_t k = 0; k < d.sensors.size(); ++k)
    if (d.sensors[k].emits()) emitters.push_back(k);
  const std::size_t N = emitters.size();
  const int cols = N <= 2 ? int(N) : N <= 4 ? 2 : 3, rows = int((N + std::size_t(cols) - 1) / std::size_t(cols));
  render::Figure f(width, height);
  double vmax = 0, vmin = 1e300;
  for (const auto& m : pp.maps)
    for (double v : m)
      if (v > 0) vmax = std::max(vmax, v), vmin = std::min(vmin, v);
  if (!(vmax > 0)) vmin = 1e-9, vmax = 1e-8;
  vmin = std::max(vmin, vmax * 1e-4);
  const double unit = scenes::toMetres(1.0, d.units);
  const std::string u = scenes::unitName(d.units);
  for (std::size_t panel = 0; panel < N; ++panel) {
    const std::size_t k = emitters[panel];
    const double cw = 1.0 / cols, rh = 0.94 / rows;
    auto& a = f.axes(cw * double(int(panel) % cols), 0.06 + rh * double(int(panel) / cols), cw, rh, true);
    render::Grid2 g;
    g.nx = g.ny = res;
    const double u0 = mg.origin.dot(mg.u), v0 = mg.origin.dot(mg.v);
    g.x0 = u0 / unit, g.x1 = (u0 + mg.width) / unit, g.y0 = v0 / unit, g.y1 = (v0 + mg.height) / unit;
    g.v = k < pp.maps.size() ? pp.maps[k] : std::vector<double>(std::size_t(res * res), 0.0);
    a.limits(g.x0, g.x1, g.y0, g.y1, true);
    a.heatmap(g, render::Colormap::Inferno, vmin, vmax, "irradiance (W/m^2)", true);
    for (std::size_t s = 0; s < d.sensors.size(); ++s) {
      // The panel's emitter as a red disc, receivers as blue squares, other lone emitters small.
      const Vec3 p = d.sensors[s].position_m;
      const bool lit = s == k, receives = d.sensors[s].receives();
      a.points({p.dot(mg.u) / unit}, {p.dot(mg.v) / unit}, lit || !receives ? render::Marker::Circle : render::Marker::Square,
               lit || !receives ? render::kEmitterColour : render::kReceiverColour, lit || receives ? 8 : 5);
    }
    a.labels("u (" + u + ")", "v (" + u + ")");
    a.title("emitter " + d.sensors[k].name);
  }
  char ttl[160];
  std::snprintf(ttl, sizeof ttl, "Reflected irradiance on the sensor plane, position %zu", index);
  f.title(ttl);
  return f;
}

namespace {

// A panel of separate emitters and receivers: the parts and the measured pairs.
void separatePartsPanel(render::Axes& a, const LayoutPanel& P, double unitMetres, const std::string& unitName) {
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& s : P.sensors)
    for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], s[c]), hi[c] = std::max(hi[c], s[c]);
  const double m = 0.15 * std::max(hi[0] - lo[0], hi[1] - lo[1]);
  // Head room for the legend (four rows) above the topmost part, so that it covers none
  // whatever the layout's symmetry (a square of receivers has one in every corner).
  double room = 0;
  for (int pass = 0; pass < 4; ++pass) {
    a.limits((lo[0] - m) / unitMetres, (hi[0] + m) / unitMetres, (lo[1] - m) / unitMetres, (hi[1] + m) / unitMetres + room, true);
    room = 7.2 * a.fontSize() / (a.py(0) - a.py(1));  // the legend's height in data units
  }
  bool first = true;
  for (const auto& [e, r] : P.pairs) {
    a.line({P.sensors[e].x() / unitMetres, P.sensors[r].x() / unitMetres}, {P.sensors[e].y() / unitMetres, P.sensors[r].y() / unitMetres},
           {0.3, 0.3, 0.3}, 1.2, first ? "measured pairs" : "");
    first = false;
  }
  std::vector<double> ex, ey, rx, ry;
  for (std::size_t i = 0; i < P.sensors.size(); ++i) {
    const double x = P.sensors[i].x() / unitMetres, y = P.sensors[i].y() / unitMetres;
    if (P.parts[i] != scenes::SensorPart::Emitter) rx.push_back(x), ry.push_back(y);
    if (P.parts[i] != scenes::SensorPart::Receiver) ex.push_back(x), ey.push_back(y);
  }
  a.points(rx, ry, render::Marker::Square, render::kReceiverColour, 10, "receivers");
  a.points(ex, ey, render::Marker::Circle, render::kEmitterColour, 8, "emitters");
  for (std::size_t i = 0; i < P.sensors.size(); ++i) a.text(P.sensors[i].x() / unitMetres, P.sensors[i].y() / unitMetres, "  " + P.names[i]);
  a.points({P.point.x() / unitMetres}, {P.point.y() / unitMetres}, render::Marker::Cross, {0, 0, 0}, 11, "point (projected)");
  a.labels("x (" + unitName + ")", "y (" + unitName + ")");
  a.title(P.title);
  a.legendCorner(0);
}

}  // namespace

render::Figure layoutPlot(const std::vector<LayoutPanel>& panels, double unitMetres, const std::string& unitName, int width,
                         int height) {
  render::Figure f(width, height);
  const double pw = 1.0 / double(std::max<std::size_t>(1, panels.size()));
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const auto& P = panels[k];
    auto& a = f.axes(pw * double(k), 0.02, pw, 0.98);
    if (!P.parts.empty()) {
      separatePartsPanel(a, P, unitMetres, unitName);
      continue;
    }
    const std::size_t n = P.sensors.size();
    localizer::Array arr;
    for (std::size_t i = 0; i < n; ++i) {
      arr.names.push_back(P.names[i]);
      arr.emitters.push_back(Vec3(P.sensors[i].x(), P.sensors[i].y(), 0));
      arr.receivers.push_back(arr.emitters.back());
    }
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const auto& s : P.sensors)
      for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], s[c]), hi[c] = std::max(hi[c], s[c]);
    // Circumcentres of every triangle.
    std::vector<double> cx, cy;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        for (std::size_t l = j + 1; l < n; ++l) {
          const auto t = localizer::Triangle::make(P.sensors[i], P.sensors[j], P.sensors[l], {int(i), int(j), int(l)});
          if (!t) continue;
          cx.push_back(t->circumcentre.x() / unitMetres), cy.push_back(t->circumcentre.y() / unitMetres);
          for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], t->circumcentre[c]), hi[c] = std::max(hi[c], t->circumcentre[c]);
        }
    const double m = 0.12 * std::max(hi[0] - lo[0], hi[1] - lo[1]);
    a.limits((lo[0] - m) / unitMetres, (hi[0] + m) / unitMetres, (lo[1] - m) / unitMetres, (hi[1] + m) / unitMetres, true);
    // Every side and diagonal: the quadrilateral and the triangles spanned by the sensors.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        a.line({P.sensors[i].x() / unitMetres, P.sensors[j].x() / unitMetres}, {P.sensors[i].y() / unitMetres, P.sensors[j].y() / unitMetres},
               {0.3, 0.3, 0.3}, 1.2, i == 0 && j == 1 ? "triangles" : "");
    // The intersection curves through the point, projected on the plane (ideal readings).
    localizer::Measurements meas(n);
    for (std::size_t e = 0; e < n; ++e)
      for (std::size_t r = 0; r < n; ++r)
        meas.power(Eigen::Index(e), Eigen::Index(r)) =
            optics::idealPower(optics::IdealModel::Sum, P.point, arr.emitters[e], arr.receivers[r], 1.0);
    const auto curves = triangleCurves(arr, meas, 3 * std::max(hi[0] - lo[0], hi[1] - lo[1]));
    bool first = true;
    for (const auto& c : curves) {
      std::vector<double> x, y;
      for (const auto& p : c) x.push_back(p.x() / unitMetres), y.push_back(p.y() / unitMetres);
      a.line(x, y, {0.75, 0.05, 0.75}, 1.8, first ? "intersection curves" : "");
      first = false;
    }
    a.points(cx, cy, render::Marker::Circle, {1, 1, 1}, 9, "circumcentres");
    std::vector<double> sx, sy;
    for (const auto& s : P.sensors) sx.push_back(s.x() / unitMetres), sy.push_back(s.y() / unitMetres);
    a.points(sx, sy, render::Marker::Square, render::kReceiverColour, 10, "sensors");
    for (std::size_t i = 0; i < n; ++i) a.text(sx[i], sy[i], "  " + P.names[i]);
    a.points({P.point.x() / unitMetres}, {P.point.y() / unitMetres}, render::Marker::Cross, {0, 0, 0}, 11, "point (projected)");
    a.labels("x (" + unitName + ")", "y (" + unitName + ")");
    a.title(P.title);
    a.legendCorner(0);
  }
  return f;
}

namespace {

struct PlotRow {
  std::string method;
  Vec3 truth, error;
  double err = std::nan("");
};

// What the three gap figures share: the rows of one input and model, the methods in order,
// the middle layer of the sweep's heights, the xy extent, the largest error, the panel grid.
struct GapPlotData {
  std::string input, model, unitName;
  double unit = 1;
  std::vector<PlotRow> rows;
  std::vector<std::string> methods;
  double zMid = 0, xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300, emax = 0, margin = 0;
  int cols = 1, nrows = 1;
  render::Axes& panel(render::Figure& f, int k, bool bar) const {
    const double cw = 1.0 / cols, rh = 0.93 / nrows;
    return f.axes(cw * (k % cols), 0.07 + rh * (k / cols), cw, rh, bar);
  }
  int heightPx() const { return int(420.0 * nrows + 60); }
  // The font of two rows of panels for more rows too (the default grows with the height).
  double fontPx() const { return nrows > 2 ? 20.0 : 0.0; }
};

GapPlotData gapPlotData(const GapResult& gap, const std::string& inputWanted, const std::string& model) {
  auto has = [&](const std::string& name) {
    return std::any_of(gap.inputs.begin(), gap.inputs.end(), [&](GapInput in) { return gapInputName(in) == name; });
  };
  GapPlotData p;
  p.input = has(inputWanted) ? inputWanted : has("raytrace") ? "raytrace" : "ideal";
  p.model = model;
  for (std::size_t i = 0; i < gap.positions.size(); ++i)
    for (std::size_t in = 0; in < gap.inputs.size(); ++in)
      for (std::size_t mo = 0; mo < gap.models.size(); ++mo)
        for (std::size_t me = 0; me < gap.methods.size(); ++me) {
          const GapRow& r = gap.row(i, in, mo, me);
          // The calibrated model's rows (ml on the ray-traced input) join the ideal model's
          // as one more panel, "calibrated", beside the methods that assume the ideal law.
          const bool calibrated = gap.models[mo].calibrated && model != "calibrated";
          if (!r.present || gapInputName(gap.inputs[in]) != p.input || (gap.models[mo].name() != model && !calibrated)) continue;
          PlotRow g;
          g.method = calibrated ? "calibrated" : gap.methods[me];
          g.truth = r.truth;
          const bool ok = r.est.status == localizer::Status::Ok;
          g.error = ok ? r.err : Vec3::Constant(std::nan(""));
          g.err = ok ? r.err.norm() : std::nan("");
          if (std::find(p.methods.begin(), p.methods.end(), g.method) == p.methods.end()) p.methods.push_back(g.method);
          p.rows.push_back(g);
        }
  if (p.rows.empty()) throw InputError("gap study " + gap.scene + ": no rows for input " + p.input + ", model " + model);
  std::vector<double> zs;
  for (const auto& r : p.rows) zs.push_back(r.truth.z());
  std::sort(zs.begin(), zs.end());
  zs.erase(std::unique(zs.begin(), zs.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), zs.end());
  p.zMid = zs[zs.size() / 2];
  for (const auto& r : p.rows) {
    p.xlo = std::min(p.xlo, r.truth.x()), p.xhi = std::max(p.xhi, r.truth.x());
    p.ylo = std::min(p.ylo, r.truth.y()), p.yhi = std::max(p.yhi, r.truth.y());
    if (std::isfinite(r.err)) p.emax = std::max(p.emax, r.err);
  }
  p.margin = 0.08 * std::max(p.xhi - p.xlo, p.yhi - p.ylo) + 1e-9;
  const int nm = int(p.methods.size());
  p.cols = std::min(3, nm), p.nrows = (nm + p.cols - 1) / p.cols;
  return p;
}

// Error over the middle layer, colour = error (mm); grey crosses: not ok.
render::Figure gapMapFigure(const GapPlotData& p) {
  const double u = p.unit, mx = p.margin, mm = 1e-3;
  render::Figure f(1500, p.heightPx(), p.fontPx());
  for (int k = 0; k < int(p.methods.size()); ++k) {
    auto& a = p.panel(f, k, true);
    a.limits((p.xlo - mx) / u, (p.xhi + mx) / u, (p.ylo - mx) / u, (p.yhi + mx) / u, true);
    for (const auto& r : p.rows) {
      if (r.method != p.methods[std::size_t(k)] || std::abs(r.truth.z() - p.zMid) > 1e-9) continue;
      if (std::isfinite(r.err)) {
        a.points({r.truth.x() / u}, {r.truth.y() / u}, render::Marker::Square,
                 render::colormap(render::Colormap::Viridis, p.emax > 0 ? r.err / p.emax : 0), 14);
      } else {
        a.points({r.truth.x() / u}, {r.truth.y() / u}, render::Marker::Cross, {0.5, 0.5, 0.5}, 10);
      }
    }
    a.colourbar(render::Colormap::Viridis, 0, p.emax / mm, "error (mm)");
    a.labels("x (" + p.unitName + ")", "y (" + p.unitName + ")");
    a.title(p.methods[std::size_t(k)]);
  }
  char t[200];
  std::snprintf(t, sizeof t, "Position error over z = %.4g %s (%s input, %s model; crosses: no estimate)", p.zMid / u,
                p.unitName.c_str(), p.input.c_str(), p.model.c_str());
  f.title(t);
  return f;
}

// Histograms of the error (all positions).
render::Figure gapHistogramFigure(const GapPlotData& p) {
  const double mm = 1e-3;
  render::Figure f(1500, p.heightPx(), p.fontPx());
  for (int k = 0; k < int(p.methods.size()); ++k) {
    auto& a = p.panel(f, k, false);
    std::vector<double> e;
    for (const auto& r : p.rows)
      if (r.method == p.methods[std::size_t(k)] && std::isfinite(r.err)) e.push_back(r.err / mm);
    const int nb = 20;
    const double top = p.emax > 0 ? p.emax / mm : 1;
    std::vector<double> edges, counts(nb, 0);
    for (int b = 0; b <= nb; ++b) edges.push_back(top * b / nb);
    for (double v : e) counts[std::size_t(std::min(nb - 1, int(v / top * nb)))] += 1;
    const double cmax = *std::max_element(counts.begin(), counts.end());
    a.limits(0, top, 0, std::max(1.0, cmax * 1.1));
    a.bars(edges, counts, render::methodStyle(p.methods[std::size_t(k)]).colour);
    a.labels("error (mm)", "positions");
    char t[120];
    std::snprintf(t, sizeof t, "%s (%zu ok)", p.methods[std::size_t(k)].c_str(), e.size());
    a.title(t);
  }
  f.title("Error histograms (" + p.input + " input, " + p.model + " model)");
  return f;
}

// Bias arrows: estimate - truth in the plane at the middle layer (true length).
render::Figure gapBiasFigure(const GapPlotData& p) {
  const double u = p.unit, mx = p.margin;
  render::Figure f(1500, p.heightPx(), p.fontPx());
  for (int k = 0; k < int(p.methods.size()); ++k) {
    auto& a = p.panel(f, k, false);
    a.limits((p.xlo - 3 * mx) / u, (p.xhi + 3 * mx) / u, (p.ylo - 3 * mx) / u, (p.yhi + 3 * mx) / u, true);
    std::vector<double> x, y, dx, dy, tx, ty;
    for (const auto& r : p.rows) {
      if (r.method != p.methods[std::size_t(k)] || std::abs(r.truth.z() - p.zMid) > 1e-9) continue;
      tx.push_back(r.truth.x() / u), ty.push_back(r.truth.y() / u);
      if (!r.error.allFinite()) continue;
      x.push_back(r.truth.x() / u), y.push_back(r.truth.y() / u);
      dx.push_back(r.error.x() / u), dy.push_back(r.error.y() / u);
    }
    a.points(tx, ty, render::Marker::Dot, {0, 0, 0}, 6);
    a.arrows(x, y, dx, dy, render::methodStyle(p.methods[std::size_t(k)]).colour, 1.4);
    a.labels("x (" + p.unitName + ")", "y (" + p.unitName + ")");
    a.title(p.methods[std::size_t(k)]);
  }
  char t[200];
  std::snprintf(t, sizeof t, "Bias: estimate - truth in the xy plane from each true position (dots), true length, z = %.4g %s",
                p.zMid / u, p.unitName.c_str());
  f.title(t);
  return f;
}

// The smallest positive gap between distinct values (the sweep's grid step), or `fallback`.
double gridStep(std::vector<double> v, double fallback) {
  std::sort(v.begin(), v.end());
  double step = 0;
  for (std::size_t k = 1; k < v.size(); ++k)
    if (v[k] - v[k - 1] > 1e-9 && (step == 0 || v[k] - v[k - 1] < step)) step = v[k] - v[k - 1];
  return step > 0 ? step : fallback;
}

// Estimate - truth at every position of the study, in 3-D as two orthographic views (top:
// x-y, side: x-z), one row per method; the arrows are exaggerated by one factor for the whole
// figure (the median error drawn as a third of the sweep's grid step), printed in the key.
render::Figure gapVectorFigure(const GapPlotData& p) {
  const double u = p.unit;
  std::vector<double> xs, zs;
  double zlo = 1e300, zhi = -1e300;
  for (const auto& r : p.rows) {
    xs.push_back(r.truth.x()), zs.push_back(r.truth.z());
    zlo = std::min(zlo, r.truth.z()), zhi = std::max(zhi, r.truth.z());
  }
  const double step = std::min(gridStep(xs, 2 * p.margin), gridStep(zs, 2 * p.margin));
  const int rows = int(p.methods.size());
  render::Figure f(1500, 380 * rows + 90, 16);
  const double mx = 2 * p.margin, mz = 0.1 * (zhi - zlo) + mx;
  for (int k = 0; k < rows; ++k) {
    const std::string& method = p.methods[std::size_t(k)];
    std::vector<double> errs;
    for (const auto& r : p.rows)
      if (r.method == method && std::isfinite(r.err)) errs.push_back(r.err);
    std::sort(errs.begin(), errs.end());
    const double median = errs.empty() ? 0 : errs[errs.size() / 2];
    // The method's exaggeration: its median error drawn as a third of the grid step (never shrunk).
    const double gain = median > 0 ? std::max(1.0, step / 3 / median) : 1.0;
    char key[160];
    std::snprintf(key, sizeof key, " (arrows x%.3g: 1 %s = %.3g mm)", gain, p.unitName.c_str(), u / gain * 1e3);
    for (int view = 0; view < 2; ++view) {
      auto& a = f.axes(0.5 * view, (60.0 + 380.0 * k) / f.height(), 0.5, 380.0 / f.height());
      const double y0 = view == 0 ? p.ylo - mx : zlo - mz, y1 = view == 0 ? p.yhi + mx : zhi + mz;
      a.limits((p.xlo - mx) / u, (p.xhi + mx) / u, y0 / u, y1 / u, true);
      std::vector<double> x, y, dx, dy, tx, ty;
      for (const auto& r : p.rows) {
        if (r.method != method) continue;
        const double ty0 = view == 0 ? r.truth.y() : r.truth.z();
        tx.push_back(r.truth.x() / u), ty.push_back(ty0 / u);
        if (!r.error.allFinite()) continue;
        x.push_back(r.truth.x() / u), y.push_back(ty0 / u);
        dx.push_back(gain * r.error.x() / u), dy.push_back(gain * (view == 0 ? r.error.y() : r.error.z()) / u);
      }
      a.points(tx, ty, render::Marker::Dot, {0.35, 0.35, 0.35}, 4);
      a.arrows(x, y, dx, dy, render::methodStyle(method).colour, 1.2);
      a.labels("x (" + p.unitName + ")", std::string(view == 0 ? "y" : "z") + " (" + p.unitName + ")");
      a.title(method + (view == 0 ? ", top view" : ", side view") + key);
    }
  }
  f.title("Estimate - truth, every position (" + p.input + " input, " + p.model + " model; scale in each title)");
  return f;
}

// The cumulative error of every method under every assumed law in one panel: the fraction
// of all positions (failures count as never within) whose error is at most e. A method has
// its colour, a law its line style (render/style.h), so the two models read apart.
render::Figure gapCdfFigure(const GapResult& gap, const std::string& input) {
  const double mm = 1e-3;
  struct Curve {
    std::string method, model;
    std::vector<double> err;  // mm, the ok positions
  };
  std::vector<Curve> curves;
  std::size_t in = 0;
  while (in < gap.inputs.size() && gapInputName(gap.inputs[in]) != input) ++in;
  if (in == gap.inputs.size()) throw InputError("gap study " + gap.scene + ": no input " + input);
  for (std::size_t mo = 0; mo < gap.models.size(); ++mo)
    for (std::size_t me = 0; me < gap.methods.size(); ++me) {
      Curve c{gap.models[mo].calibrated ? "calibrated" : gap.methods[me], gap.models[mo].name(), {}};
      bool present = false;
      for (std::size_t i = 0; i < gap.positions.size(); ++i) {
        const GapRow& r = gap.row(i, in, mo, me);
        present = present || r.present;
        if (r.present && r.est.status == localizer::Status::Ok && std::isfinite(r.err.norm())) c.err.push_back(r.err.norm() / mm);
      }
      if (present) curves.push_back(std::move(c));
    }
  if (curves.empty()) throw InputError("gap study " + gap.scene + ": no rows for input " + input);
  const double n = double(gap.positions.size());
  double top = 0;  // the x range: 1.3 times the largest 90th percentile of any curve
  for (auto& c : curves) {
    std::sort(c.err.begin(), c.err.end());
    if (!c.err.empty()) top = std::max(top, c.err[std::min(c.err.size() - 1, std::size_t(0.9 * double(c.err.size())))]);
  }
  top = top > 0 ? 1.3 * top : 1.0;
  render::Figure f(1500, 1000);
  auto& a = f.axes(0, 0.06, 1, 0.94);
  a.limits(0, top, 0, 1.05);
  std::vector<std::string> methods, models, estimated;  // estimated: the methods with an estimate anywhere
  for (const auto& c : curves)
    if (!c.err.empty() && std::find(estimated.begin(), estimated.end(), c.method) == estimated.end()) estimated.push_back(c.method);
  for (const auto& c : curves) {
    if (c.err.empty()) {  // no estimate under this model: no line, and the legend says so when none has one
      if (std::find(methods.begin(), methods.end(), c.method) == methods.end()) methods.push_back(c.method);
      continue;
    }
    std::vector<double> x{0}, y{0};  // the empirical distribution as a staircase
    for (std::size_t k = 0; k < c.err.size(); ++k) {
      x.push_back(c.err[k]), y.push_back(double(k) / n);
      x.push_back(c.err[k]), y.push_back(double(k + 1) / n);
    }
    x.push_back(std::max(top, c.err.empty() ? 0.0 : c.err.back()) * 2), y.push_back(double(c.err.size()) / n);
    const render::ModelStyle ms = render::modelStyle(c.model);
    a.line(x, y, render::methodStyle(c.method).colour, ms.width, "", ms.dashed);
    if (std::find(methods.begin(), methods.end(), c.method) == methods.end()) methods.push_back(c.method);
    if (c.method != "calibrated" && std::find(models.begin(), models.end(), c.model) == models.end()) models.push_back(c.model);
  }
  for (const auto& m : methods) {
    const bool none = std::find(estimated.begin(), estimated.end(), m) == estimated.end();
    a.line({}, {}, render::methodStyle(m).colour, 2.0, none ? m + " (no estimate)" : m);
  }
  for (const auto& m : models) a.line({}, {}, {0.1, 0.1, 0.1}, render::modelStyle(m).width, m + " model", render::modelStyle(m).dashed);
  a.legendCorner(2);
  a.labels("error (mm)", "fraction of positions within");
  f.title("Cumulative position error (" + input + " input; colour: method, line: model)");
  return f;
}

}  // namespace

std::vector<std::pair<std::string, render::Figure>> gapPlots(const GapResult& gap, const std::string& inputWanted,
                                                             const std::string& model, double unit, const std::string& unitName) {
  GapPlotData p = gapPlotData(gap, inputWanted, model);
  p.unit = unit, p.unitName = unitName;
  std::vector<std::pair<std::string, render::Figure>> out;
  out.emplace_back("gap-map", gapMapFigure(p));
  out.emplace_back("gap-hist", gapHistogramFigure(p));
  out.emplace_back("gap-bias", gapBiasFigure(p));
  out.emplace_back("gap-vectors", gapVectorFigure(p));
  out.emplace_back("gap-cdf", gapCdfFigure(gap, p.input));
  return out;
}

namespace {

// The pairs of a pairs.csv in order of first appearance, with the rows of each.
struct PairSeries {
  std::string name;  // "E -> R"
  std::vector<const GapPairs::Row*> rows;
};

std::vector<PairSeries> pairSeries(const GapPairs& g) {
  std::vector<PairSeries> out;
  for (const auto& r : g.rows) {
    const std::string name = r.emitter + " -> " + r.receiver;
    auto it = std::find_if(out.begin(), out.end(), [&](const PairSeries& p) { return p.name == name; });
    if (it == out.end()) out.push_back({name, {}}), it = out.end() - 1;
    it->rows.push_back(&r);
  }
  return out;
}

// Panels in a grid of up to four columns; the figure's height follows the rows.
struct PairGrid {
  int cols = 1, rows = 1;
  explicit PairGrid(std::size_t n) : cols(int(std::min<std::size_t>(4, n))), rows(int((n + 3) / 4)) {}
  int width() const { return 520 * cols; }
  int height() const { return 470 * rows + 60; }
  render::Axes& panel(render::Figure& f, std::size_t k, bool bar) const {
    const double cw = 1.0 / cols, rh = (1.0 - 60.0 / height()) / rows;
    return f.axes(cw * double(int(k) % cols), 60.0 / height() + rh * double(int(k) / cols), cw, rh, bar);
  }
};


// Ratio P_rt / (g P_ideal) over the middle layer of the sweep, one panel per pair, log colour
// scale symmetric about 1 (CoolWarm: blue below, red above the ideal model).
render::Figure pairRatioFigure(const std::vector<PairSeries>& ps, std::size_t mi, const std::string& model, double u,
                               const std::string& un) {
  std::vector<double> zs, xs, ys;
  double xlo = 1e300, xhi = -1e300, ylo = 1e300, yhi = -1e300, span = 0;
  for (const auto& p : ps)
    for (const auto* r : p.rows) {
      zs.push_back(r->truth.z());
      xlo = std::min(xlo, r->truth.x()), xhi = std::max(xhi, r->truth.x());
      ylo = std::min(ylo, r->truth.y()), yhi = std::max(yhi, r->truth.y());
      if (r->ratio[mi] > 0 && std::isfinite(r->ratio[mi])) span = std::max(span, std::abs(std::log10(r->ratio[mi])));
    }
  std::sort(zs.begin(), zs.end());
  zs.erase(std::unique(zs.begin(), zs.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), zs.end());
  const double zMid = zs[zs.size() / 2];
  for (const auto& p : ps)
    for (const auto* r : p.rows)
      if (std::abs(r->truth.z() - zMid) < 1e-9) xs.push_back(r->truth.x()), ys.push_back(r->truth.y());
  const double step = std::min(gridStep(xs, 1), gridStep(ys, 1)), m = 0.6 * step;
  span = std::max(span, 0.01);  // at least 1/1.023 .. 1.023
  const PairGrid grid(ps.size());
  render::Figure f(grid.width(), grid.height(), 15);
  for (std::size_t k = 0; k < ps.size(); ++k) {
    auto& a = grid.panel(f, k, true);
    a.limits((xlo - m) / u, (xhi + m) / u, (ylo - m) / u, (yhi + m) / u, true);
    const double size = std::max(3.0, 0.92 * (a.px(step / u) - a.px(0)));
    for (const auto* r : ps[k].rows) {
      if (std::abs(r->truth.z() - zMid) > 1e-9) continue;
      const double q = r->ratio[mi];
      if (q > 0 && std::isfinite(q)) {
        a.points({r->truth.x() / u}, {r->truth.y() / u}, render::Marker::Square,
                 render::colormap(render::Colormap::CoolWarm, 0.5 + 0.5 * std::log10(q) / span), size);
      } else {
        a.points({r->truth.x() / u}, {r->truth.y() / u}, render::Marker::Cross, {0.5, 0.5, 0.5}, 0.6 * size);
      }
    }
    a.colourbar(render::Colormap::CoolWarm, std::pow(10.0, -span), std::pow(10.0, span), "P / (g P_" + model + ")", true);
    a.labels("x (" + un + ")", "y (" + un + ")");
    a.title(ps[k].name);
  }
  char t[240];
  std::snprintf(t, sizeof t, "Ray-traced / ideal (%s) power after the best common gain, z = %.4g %s (crosses: no light)", model.c_str(),
                zMid / u, un.c_str());
  f.title(t);
  return f;
}

// ln P against ln s over every position of each pair: the fitted exponent k of P ~ s^-k
// (pairs.csv's, the line through the points' centroid) and the ideal slope -2 (dashed).
render::Figure pairExponentFigure(const std::vector<PairSeries>& ps) {
  const PairGrid grid(ps.size());
  render::Figure f(grid.width(), grid.height(), 15);
  for (std::size_t k = 0; k < ps.size(); ++k) {
    auto& a = grid.panel(f, k, false);
    std::vector<double> x, y;
    double k2 = NAN;
    for (const auto* r : ps[k].rows)
      if (r->power > 0 && r->rangeSum > 0) x.push_back(std::log(r->rangeSum)), y.push_back(std::log(r->power)), k2 = r->exponent;
    a.labels("ln(s / 1 m)", "ln(P / 1 W)");
    if (x.empty()) {
      a.limits(0, 1, 0, 1);
      a.text(0.3, 0.5, "no light");
      a.title(ps[k].name);
      continue;
    }
    const auto [xa, xb] = std::minmax_element(x.begin(), x.end());
    const auto [ya, yb] = std::minmax_element(y.begin(), y.end());
    const double mx = 0.05 * (*xb - *xa) + 1e-3, my = 0.05 * (*yb - *ya) + 1e-3;
    a.limits(*xa - mx, *xb + mx, *ya - my, *yb + my);
    double cx = 0, cy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) cx += x[i] / double(x.size()), cy += y[i] / double(x.size());
    a.points(x, y, render::Marker::Dot, {0.1, 0.1, 0.1}, 6);
    const double x0 = *xa - mx, x1 = *xb + mx;
    char fit[64];
    std::snprintf(fit, sizeof fit, "fit: k = %.3g", k2);
    if (std::isfinite(k2)) a.line({x0, x1}, {cy - k2 * (x0 - cx), cy - k2 * (x1 - cx)}, {0.80, 0.10, 0.10}, 1.8, fit);
    a.line({x0, x1}, {cy - 2 * (x0 - cx), cy - 2 * (x1 - cx)}, {0.2, 0.2, 0.2}, 1.4, "ideal: k = 2", true);
    a.legendCorner(3);  // the points fall from top left to bottom right
    a.title(ps[k].name);
  }
  f.title("Range-sum exponent: ln P against ln s, every sweep position (P ~ s^-k; the ideal model has k = 2)");
  return f;
}

}  // namespace

std::vector<std::pair<std::string, render::Figure>> pairPlots(const GapPairs& g, const std::string& model, double unit,
                                                              const std::string& unitName) {
  const auto it = std::find(g.models.begin(), g.models.end(), model);
  if (it == g.models.end()) throw InputError("--model " + model + ": pairs.csv has no ratio_" + model + " column");
  const auto ps = pairSeries(g);
  std::vector<std::pair<std::string, render::Figure>> out;
  out.emplace_back("pairs-ratio", pairRatioFigure(ps, std::size_t(it - g.models.begin()), model, unit, unitName));
  out.emplace_back("pairs-exponent", pairExponentFigure(ps));
  return out;
}

}  // namespace glint::studies
