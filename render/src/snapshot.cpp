// Snapshots (snapshot.h): the scene as batches of triangles and lines, drawn by the OpenGL
// plugin (gl_pass.h), then labelled with cairo. World positions are shifted by the extent's
// centre before they become floats, so centimetre scenes keep their precision.
#include "glint/render/snapshot.h"

#include "glint/render/style.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "glint/render/colormap.h"
#include "cairo_image.h"
#include "gl_pass.h"
#include "label.h"

namespace glint::render {

namespace {

using gl::Batch;

class Builder {
public:
  explicit Builder(const Vec3& origin) : m_origin(origin) {}
  void vertex(Batch& b, const Vec3& p, const Vec3& n, const Colour& c, double alpha) const {
    const Vec3 q = p - m_origin;
    b.v.push_back({{float(q.x()), float(q.y()), float(q.z())},
                   {float(n.x()), float(n.y()), float(n.z())},
                   {float(c[0]), float(c[1]), float(c[2]), float(alpha)}});
  }
  void triangle(Batch& b, const Vec3& a, const Vec3& bb, const Vec3& c, const Colour& col, double alpha) const {
    Vec3 n = (bb - a).cross(c - a);
    const double len = n.norm();
    n = len > 0 ? Vec3(n / len) : Vec3(Vec3::UnitZ());
    vertex(b, a, n, col, alpha), vertex(b, bb, n, col, alpha), vertex(b, c, n, col, alpha);
  }
  void quad(Batch& b, const Vec3& a, const Vec3& bb, const Vec3& c, const Vec3& d, const Colour& col, double alpha) const {
    triangle(b, a, bb, c, col, alpha), triangle(b, a, c, d, col, alpha);
  }
  void segment(Batch& b, const Vec3& a, const Vec3& c, const Colour& col, double alpha = 1.0) const {
    vertex(b, a, Vec3::UnitZ(), col, alpha), vertex(b, c, Vec3::UnitZ(), col, alpha);
  }
  // A small icosphere-free marker: an octahedron of radius r.
  void marker(Batch& b, const Vec3& p, double r, const Colour& col) const {
    const Vec3 ax[6] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
    const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    for (const auto& t : f) triangle(b, p + r * ax[t[0]], p + r * ax[t[1]], p + r * ax[t[2]], col, 1.0);
  }

private:
  Vec3 m_origin;
};

Eigen::Matrix4d lookAt(const Vec3& eye, const Vec3& target, const Vec3& up) {
  const Vec3 f = (target - eye).normalized();
  Vec3 s = f.cross(up);
  if (s.norm() < 1e-9) s = f.cross(std::abs(f.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY());
  s.normalize();
  const Vec3 u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye), m(1, 3) = -u.dot(eye), m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4d perspective(double fovy_rad, double aspect, double n, double f) {
  const double t = 1.0 / std::tan(fovy_rad / 2);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = t / aspect, m(1, 1) = t;
  m(2, 2) = (f + n) / (n - f), m(2, 3) = 2 * f * n / (n - f);
  m(3, 2) = -1;
  return m;
}

Vec3 planeNormal(const scenes::SceneDesc& s) { return scenes::sensorPlaneRect(s).normal; }

}  // namespace

std::array<Vec3, 2> glyphFrame(const Vec3& normal) {
  const optics::Frame f(normal);
  return {f.toWorld(Vec3::UnitX()), f.toWorld(Vec3::UnitY())};
}

double glyphSize(const scenes::SceneDesc& scene) {
  double diam = 0;
  for (const auto& a : scene.sensors)
    for (const auto& b : scene.sensors) diam = std::max(diam, (a.position_m - b.position_m).norm());
  return std::max(0.06 * diam, 1e-3);
}

SceneExtent sceneExtent(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  auto add = [&](const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  const scenes::PlaneRect r = scenes::sensorPlaneRect(scene);
  add(r.origin), add(r.origin + r.width * r.u), add(r.origin + r.height * r.v), add(r.origin + r.width * r.u + r.height * r.v);
  for (const auto& s : scene.sensors) add(s.emitterPosition()), add(s.receiverPosition());
  const scenes::TriangleMesh placed = geometry.placed(objectPosition);
  if (!placed.vertices.empty()) add(placed.bboxMin()), add(placed.bboxMax());
  for (const auto& f : geometry.fixed) add(f.mesh.bboxMin()), add(f.mesh.bboxMax());
  const auto& ps = scene.positions;
  if (ps.isGrid()) {
    add(ps.gridMin_m()), add(ps.gridMax_m());
  } else {
    for (std::size_t i = 0; i < ps.size() && i < 100000; ++i) add(ps.at(i));
  }
  SceneExtent e;
  e.lo = lo, e.hi = hi;
  e.centre = 0.5 * (lo + hi);
  e.radius = std::max(0.5 * (hi - lo).norm(), 1e-3);
  return e;
}

double lobeLength(const scenes::SceneDesc& scene) {
  const Vec3 n = planeNormal(scene);
  const Vec3 p0 = scene.sensors.front().position_m;
  double h = 0;
  const auto& ps = scene.positions;
  for (std::size_t i = 0; i < ps.size() && i < 100000; ++i) h = std::max(h, (ps.at(i) - p0).dot(n));
  if (ps.isGrid()) h = std::max({h, (ps.gridMin_m() - p0).dot(n), (ps.gridMax_m() - p0).dot(n)});
  return std::max(0.6 * h, 8.0 * glyphSize(scene));
}

Camera defaultCamera(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition,
                     double aspect) {
  const SceneExtent e = sceneExtent(scene, geometry, objectPosition);
  const scenes::PlaneRect r = scenes::sensorPlaneRect(scene);
  const double az = degToRad(-115.0), el = degToRad(35.0);
  const Vec3 dir = std::cos(el) * (std::cos(az) * r.u + std::sin(az) * r.v) + std::sin(el) * r.normal;
  Camera c;
  c.fov_deg = 35.0;
  c.target = e.centre;
  c.up = r.normal;
  double dist = 1.05 * e.radius / std::sin(degToRad(c.fov_deg) / 2);
  // Tighten: centre the extent box's projection and let it fill 90 % of the frame (three
  // fixed-point steps; the projected size scales about as 1 / distance).
  const Vec3 right = dir.cross(r.normal).normalized() * -1.0, upv = right.cross(-dir).normalized();
  for (int it = 0; it < 3; ++it) {
    c.eye = c.target + dir * dist;
    const Projection p = projectionOf(c, e, 1000, std::max(1, int(std::lround(1000 / aspect))));
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    bool behind = false;
    for (int k = 0; k < 8; ++k) {
      const Vec3 q(k & 1 ? e.hi.x() : e.lo.x(), k & 2 ? e.hi.y() : e.lo.y(), k & 4 ? e.hi.z() : e.lo.z());
      const Eigen::Vector4d h = p.proj * p.view * Eigen::Vector4d(q.x(), q.y(), q.z(), 1.0);
      if (h.w() <= 0) {
        behind = true;
        break;
      }
      x0 = std::min(x0, h.x() / h.w()), x1 = std::max(x1, h.x() / h.w());
      y0 = std::min(y0, h.y() / h.w()), y1 = std::max(y1, h.y() / h.w());
    }
    if (behind) {
      dist *= 2;
      continue;
    }
    const double halfH = dist * std::tan(degToRad(c.fov_deg) / 2), halfW = halfH * aspect;
    c.target += 0.5 * (x0 + x1) * halfW * right + 0.5 * (y0 + y1) * halfH * upv;
    const double m = std::max(0.5 * (x1 - x0), 0.5 * (y1 - y0));
    if (m > 0) dist *= m / 0.9;
  }
  c.eye = c.target + dir * dist;
  return c;
}

std::optional<Vec2> Projection::pixel(const Vec3& world) const {
  const Eigen::Vector4d c = proj * view * Eigen::Vector4d(world.x(), world.y(), world.z(), 1.0);
  if (c.w() <= 0) return std::nullopt;
  return Vec2((c.x() / c.w() + 1) / 2 * width, (1 - c.y() / c.w()) / 2 * height);
}

Projection projectionOf(const Camera& camera, const SceneExtent& extent, int width, int height) {
  Projection p;
  p.width = width, p.height = height;
  p.view = lookAt(camera.eye, camera.target, camera.up);
  const double d = (extent.centre - camera.eye).norm();
  const double reach = 2.0 * extent.radius;  // lobes and spheroids reach beyond the extent
  p.far_m = d + reach;
  p.near_m = std::max(d - reach, 1e-3 * p.far_m);
  p.proj = perspective(degToRad(camera.fov_deg), double(width) / height, p.near_m, p.far_m);
  return p;
}

namespace {

// A colour bar with its right edge `right` pixels from the picture's: Inferno's [t0, t1] from
// lo (bottom) to hi (top) on a log scale, ticks at 1, 2 and 5 times the powers of ten inside
// the range, the label rotated beside it.
struct BarSpec {
  double lo, hi, t0, t1;
  std::string label;
};
void drawColourBar(Image& img, const BarSpec& oc, double font, double right = 0) {
  if (!(oc.lo > 0) || !(oc.hi > oc.lo)) return;
  CairoImage ci(img);
  cairo_t* cr = ci.cr();
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font);
  const double bw = 1.1 * font, x = img.width - right - 6.5 * font, y0 = 0.2 * img.height, y1 = 0.8 * img.height;
  const double L = std::log(oc.hi / oc.lo);
  for (int k = 0; k < 200; ++k) {
    const Colour c = colormap(Colormap::Inferno, oc.t0 + (oc.t1 - oc.t0) * (k + 0.5) / 200);
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
    cairo_rectangle(cr, x, y1 - (y1 - y0) * (k + 1) / 200.0, bw, (y1 - y0) / 200.0 + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, x, y0, bw, y1 - y0);
  cairo_stroke(cr);
  std::vector<double> ticks;
  for (int e = int(std::floor(std::log10(oc.lo))); e <= int(std::ceil(std::log10(oc.hi))); ++e)
    for (const double f : {1.0, 2.0, 5.0})
      if (const double v = f * std::pow(10.0, e); v >= oc.lo * (1 - 1e-9) && v <= oc.hi * (1 + 1e-9)) ticks.push_back(v);
  if (ticks.size() < 2) ticks = {oc.lo, oc.hi};  // a narrow range: its ends
  for (const double v : ticks) {
    const double y = y1 - (y1 - y0) * std::log(v / oc.lo) / L;
    cairo_move_to(cr, x + bw, y), cairo_line_to(cr, x + bw + 0.3 * font, y);
    cairo_stroke(cr);
    char t[32];
    std::snprintf(t, sizeof t, "%.3g", v);
    cairo_move_to(cr, x + bw + 0.45 * font, y + 0.35 * font);
    cairo_show_text(cr, t);
  }
  cairo_text_extents_t te;
  cairo_text_extents(cr, oc.label.c_str(), &te);
  cairo_save(cr);
  cairo_translate(cr, x - 0.5 * font, 0.5 * (y0 + y1) + 0.5 * te.x_advance);
  cairo_rotate(cr, -kPi / 2);
  cairo_move_to(cr, 0, 0);
  cairo_show_text(cr, oc.label.c_str());
  cairo_restore(cr);
}

// What one snapshot draws, before the GL pass: opaque geometry, lines, translucent parts
// (blended, without depth writes), then the glyphs again where they are the nearest opaque
// surface, so that nothing translucent (lobes, the spheroid) covers a sensor.
struct Batches {
  std::vector<Batch> opaque, lines, translucent;
  std::vector<std::size_t> onTop;  // indices into opaque
};

// The inputs every part of the picture shares.
struct Painter {
  const scenes::SceneDesc& scene;
  const Builder& B;
  scenes::PlaneRect rect;
  double g;       // glyphSize
  double axisLen; // metres: the world axes' length, a round number of the scene's unit
  double objectRadius;  // metres: half the diagonal of the placed object's box
};

// A round number of the scene's unit near a quarter of the sensor-plane rectangle's width.
double axisLength(const scenes::SceneDesc& scene, const scenes::PlaneRect& rect) {
  const double unitM = scenes::toMetres(1.0, scene.units);
  const double want = 0.25 * std::max(rect.width, rect.height) / unitM, p10 = std::pow(10.0, std::floor(std::log10(want)));
  const double f = want / p10;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p10 * unitM;
}

// Board (or the grey sensor-plane rectangle) just below the sensor plane; the glyphs:
// receivers' squares, then emitters' discs a little above them.
void addBoardAndGlyphs(const Painter& p, Batches& out) {
  const auto& B = p.B;
  const auto& rect = p.rect;
  const double g = p.g;
  {
    Batch b;
    const Colour col = p.scene.board ? Colour{0.16, 0.42, 0.26} : Colour{0.80, 0.80, 0.78};
    const Vec3 down = -(p.scene.board ? p.scene.board->depth_m : 0.05 * g) * rect.normal;
    const Vec3 a = rect.origin + down;
    B.quad(b, a, a + rect.width * rect.u, a + rect.width * rect.u + rect.height * rect.v, a + rect.height * rect.v, col, 1.0);
    out.opaque.push_back(std::move(b));
  }
  Batch b;
  for (const auto& s : p.scene.sensors) {
    const auto [u, v] = glyphFrame(s.normal);
    const Vec3 c = s.receiverPosition() + 0.02 * g * s.normal;
    const double h = 0.75 * g;
    if (s.receives()) B.quad(b, c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v, kReceiverColour, 1.0);
    if (!s.emits()) continue;
    const Vec3 e = s.emitterPosition() + 0.04 * g * s.normal;
    const int seg = 40;
    for (int k = 0; k < seg; ++k) {
      const double a0 = 2 * kPi * k / seg, a1 = 2 * kPi * (k + 1) / seg;
      B.triangle(b, e, e + 0.45 * g * (std::cos(a0) * u + std::sin(a0) * v), e + 0.45 * g * (std::cos(a1) * u + std::sin(a1) * v),
                 kEmitterColour, 1.0);
    }
  }
  out.onTop.push_back(out.opaque.size());
  out.opaque.push_back(std::move(b));
}

// The object, smooth where the mesh has vertex normals, gold or coloured by its values.
void addObject(const Painter& p, const scenes::TriangleMesh& m, const Overlays& ov, Batches& out) {
  Batch b;
  const bool smooth = m.normals.size() == m.vertices.size();
  const auto* oc = ov.objectColours ? &*ov.objectColours : nullptr;
  auto colourOf = [&](std::size_t t) {
    if (!oc) return kObjectColour;
    const double v = t < oc->perTriangle.size() ? oc->perTriangle[t] : std::nan("");
    if (!(v > 0) || !(oc->hi > oc->lo) || !(oc->lo > 0)) return Colour{0.55, 0.55, 0.55};
    return colormap(Colormap::Inferno, std::log(v / oc->lo) / std::log(oc->hi / oc->lo));
  };
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    const Colour c = colourOf(t);
    if (smooth) {
      for (int k = 0; k < 3; ++k) p.B.vertex(b, m.vertices[tri[std::size_t(k)]], m.normals[tri[std::size_t(k)]], c, 1.0);
    } else {
      p.B.triangle(b, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]], c, 1.0);
    }
  }
  out.opaque.push_back(std::move(b));
}

// A fixed object (a distractor, a stand): drawn in its own neutral colour, never coloured by
// the tracked object's values.
void addFixedObject(const Painter& p, const scenes::TriangleMesh& m, Batches& out) {
  Batch b;
  const bool smooth = m.normals.size() == m.vertices.size();
  for (const auto& tri : m.triangles) {
    if (smooth) {
      for (int k = 0; k < 3; ++k) p.B.vertex(b, m.vertices[tri[std::size_t(k)]], m.normals[tri[std::size_t(k)]], kFixedObjectColour, 1.0);
    } else {
      p.B.triangle(b, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]], kFixedObjectColour, 1.0);
    }
  }
  out.opaque.push_back(std::move(b));
}

// Markers: the true position and each estimate, joined by its error segment; the glint
// points.
void addMarkers(const Painter& p, const Overlays& ov, Batches& out) {
  Batch b, l;
  l.lines = true, l.lit = false, l.lineWidth = 2.5f;
  if (ov.truth) p.B.marker(b, *ov.truth, 0.35 * p.g, {0.05, 0.05, 0.05});
  for (std::size_t k = 0; k < ov.estimates.size(); ++k) {
    const Colour c = methodStyle(ov.estimates[k].method).colour;
    p.B.marker(b, ov.estimates[k].position, 0.28 * p.g, c);
    if (ov.truth) p.B.segment(l, *ov.truth, ov.estimates[k].position, c);
  }
  for (const auto& gp : ov.glints) p.B.marker(b, gp.position, std::min(0.4 * p.g, 0.08 * p.objectRadius), kGlintColour);
  if (!b.v.empty()) out.opaque.push_back(std::move(b));
  if (!l.v.empty()) out.lines.push_back(std::move(l));
}

// The sweep volume (a grid's box) and the world axes.
void addBoxAndAxes(const Painter& p, const SnapshotOptions& o, Batches& out) {
  const auto& ps = p.scene.positions;
  if (o.sweepBox && ps.isGrid() && ps.size() > 1) {
    Batch l;
    l.lines = true, l.lit = false, l.lineWidth = 1.0f;
    const Vec3 lo = ps.gridMin_m(), hi = ps.gridMax_m();
    for (int e = 0; e < 12; ++e) {
      const int axis = e / 4, k = e % 4;
      Vec3 a = lo, b = lo;
      const int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
      a[o1] = b[o1] = (k & 1) ? hi[o1] : lo[o1];
      a[o2] = b[o2] = (k & 2) ? hi[o2] : lo[o2];
      b[axis] = hi[axis];
      p.B.segment(l, a, b, {0.45, 0.45, 0.45});
    }
    out.lines.push_back(std::move(l));
  }
  if (o.axes) {
    Batch l;
    l.lines = true, l.lit = false, l.lineWidth = 2.0f;
    for (int a = 0; a < 3; ++a) p.B.segment(l, p.rect.origin, p.rect.origin + p.axisLen * Vec3::Unit(a), {0.1, 0.1, 0.1});
    out.lines.push_back(std::move(l));
  }
}

// Ray paths, coloured by carried power (log scale over the paths shown), and the
// intersection curves.
void addRaysAndCurves(const Painter& p, const Overlays& ov, Batches& out) {
  if (!ov.rays.empty()) {
    Batch l;
    l.lines = true, l.lit = false, l.lineWidth = 1.0f;
    double lo = 1e300, hi = -1e300;
    for (const auto& r : ov.rays)
      if (r.power > 0) lo = std::min(lo, std::log(r.power)), hi = std::max(hi, std::log(r.power));
    for (const auto& r : ov.rays) {
      const double t = r.power > 0 && hi > lo ? (std::log(r.power) - lo) / (hi - lo) : r.power > 0 ? 1.0 : 0.0;
      const Colour c = colormap(Colormap::Inferno, 0.1 + 0.8 * t);
      for (std::size_t k = 1; k < r.points.size(); ++k) p.B.segment(l, r.points[k - 1], r.points[k], c);
    }
    out.lines.push_back(std::move(l));
  }
  if (!ov.curves.empty()) {
    Batch l;
    l.lines = true, l.lit = false, l.lineWidth = 2.5f;
    for (const auto& c : ov.curves)
      for (std::size_t k = 1; k < c.size(); ++k) p.B.segment(l, c[k - 1], c[k], {0.75, 0.05, 0.75});
    out.lines.push_back(std::move(l));
  }
}

// Lobes as translucent outlines of r(theta) = L I(theta) / I0 up to the cutoff: meridians
// every 30 degrees of azimuth and parallels at a quarter, half, three quarters and all of
// the cutoff angle, and the cutoff cone's generators and rim when the cutoff is below 90
// degrees. Nothing is drawn within kLobeClear glyph sizes of the emitter, so the outlines
// never cover its glyph.
constexpr double kLobeClear = 1.1;
void addLobes(const Painter& p, Batches& out) {
  const double L = lobeLength(p.scene), clear = kLobeClear * p.g;
  Batch l;
  l.lines = true, l.lit = false, l.lineWidth = 1.25f;
  const Colour col{0.85, 0.20, 0.15};
  const double alpha = 0.6;
  for (const auto& sensor : p.scene.sensors) {
    if (!sensor.emits()) continue;
    const optics::EmitterModel& em = sensor.emitter;
    const optics::Frame f(sensor.normal);
    const Vec3 e = sensor.emitterPosition();
    const double tc = em.cutoff_rad();
    auto at = [&](double th, double ph) {
      const Vec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      return Vec3(e + L * em.intensityLocal(d) / em.intensity_W_sr() * f.toWorld(d));
    };
    auto seg = [&](const Vec3& a, const Vec3& b) {
      if ((a - e).norm() >= clear && (b - e).norm() >= clear) p.B.segment(l, a, b, col, alpha);
    };
    const int nt = 48, np = 96;
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < nt; ++i) seg(at(tc * i / nt, 2 * kPi * j / 12), at(tc * (i + 1) / nt, 2 * kPi * j / 12));
    for (int k = 1; k <= 4; ++k)
      for (int j = 0; j < np; ++j) seg(at(tc * k / 4, 2 * kPi * j / np), at(tc * k / 4, 2 * kPi * (j + 1) / np));
    if (tc < kPi / 2 - 1e-9) {
      const int gens = 16;
      auto dir = [&](double ph) { return f.toWorld(Vec3(std::sin(tc) * std::cos(ph), std::sin(tc) * std::sin(ph), std::cos(tc))); };
      for (int j = 0; j < gens; ++j) {
        const double ph0 = 2 * kPi * j / gens, ph1 = 2 * kPi * (j + 1) / gens;
        seg(e + clear * dir(ph0), e + L * dir(ph0));
        seg(e + L * dir(ph0), e + L * dir(ph1));
      }
    }
  }
  if (!l.v.empty()) out.translucent.push_back(std::move(l));
}

// The iso-intensity spheroid of the chosen pair (a translucent surface).
void addSpheroid(const Painter& p, const Overlays::Spheroid& sp, Batches& out) {
  const Vec3 c = 0.5 * (sp.focus1 + sp.focus2);
  const double fc = 0.5 * (sp.focus2 - sp.focus1).norm(), a = 0.5 * sp.rangeSum;
  if (!(a > fc)) return;
  const double b = std::sqrt(a * a - fc * fc);
  const Vec3 ax = fc > 0 ? Vec3((sp.focus2 - sp.focus1) / (2 * fc)) : Vec3(Vec3::UnitX());
  const optics::Frame f(ax);
  Batch s;
  const int nt = 48, np = 64;
  auto at = [&](int i, int j) {
    const double th = kPi * i / nt, ph = 2 * kPi * j / np;
    return Vec3(c + f.toWorld(Vec3(b * std::sin(th) * std::cos(ph), b * std::sin(th) * std::sin(ph), a * std::cos(th))));
  };
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) p.B.quad(s, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1), {0.15, 0.65, 0.85}, 0.22);
  out.translucent.push_back(std::move(s));
}

// The GL pass (the plugin, gl_pass.h), then the SSAA box filter down to the image size.
Image drawBatches(const Batches& batches, const Projection& P, const Camera& cam, const SceneExtent& extent, const Vec3& n,
                  const SnapshotOptions& o) {
  gl::Pass pass;
  pass.supersample = o.supersample, pass.width = o.width * o.supersample, pass.height = o.height * o.supersample;
  for (int k = 0; k < 3; ++k) pass.background[k] = float(o.background[k]);
  Eigen::Matrix4d shift = Eigen::Matrix4d::Identity();
  shift.block<3, 1>(0, 3) = extent.centre;
  Eigen::Map<Eigen::Matrix4f>(pass.mvp) = (P.proj * P.view * shift).cast<float>();
  const Vec3 eyeRel = cam.eye - extent.centre;
  const Vec3 toEye = (cam.eye - cam.target).normalized();
  const Vec3 key = (0.8 * n + 0.5 * toEye + 0.3 * n.cross(toEye)).normalized();
  for (int k = 0; k < 3; ++k) pass.eye[k] = float(eyeRel[k]), pass.key[k] = float(key[k]);
  pass.opaque = &batches.opaque, pass.lines = &batches.lines, pass.translucent = &batches.translucent, pass.onTop = &batches.onTop;

  const gl::Plugin& gl = gl::plugin();
  // Default-initialised (no memset of up to 1 GB): glClear writes every pixel.
  const std::unique_ptr<std::uint8_t[]> buffer(new std::uint8_t[std::size_t(pass.width) * std::size_t(pass.height) * 4]);
  std::string error;
  if (!gl.draw(pass, buffer.get(), error)) throw std::runtime_error(error);
  // OpenGL's rows run bottom-up: flip while box-filtering (SSAA); blending leaves alpha < 1.
  return downsample(buffer.get(), pass.width, pass.height, o.supersample, true, true);
}

// Sensor names, axis names and the scale, the sweep box's name and the legend.
void drawSceneLabels(Image& img, const Painter& p, const Projection& P, const SnapshotOptions& o, const Overlays& ov) {
  std::vector<Label> labels;
  const double font = std::max(11.0, o.height / 55.0), g = p.g;
  const Colour ink{0.05, 0.05, 0.05};
  for (const auto& s : p.scene.sensors) {
    const auto a = P.pixel(s.position_m);
    const auto q = P.pixel(s.position_m + 0.8 * g * glyphFrame(s.normal)[0]);
    if (!a) continue;
    const double off = q ? std::max(8.0, (*q - *a).norm() * 1.3) : 10.0;
    labels.push_back({s.name, a->x() + off, a->y() - off, font, ink});
  }
  if (o.axes) {
    const Vec3& c = p.rect.origin;
    for (int a = 0; a < 3; ++a)
      if (const auto q = P.pixel(c + 1.08 * p.axisLen * Vec3::Unit(a)))
        labels.push_back({std::string(1, char('x' + a)), q->x() - 0.3 * font, q->y() + 0.35 * font, font, ink});
    const double unitM = scenes::toMetres(1.0, p.scene.units);
    char len[64];
    std::snprintf(len, sizeof len, "%g %s", p.axisLen / unitM, scenes::unitName(p.scene.units));
    if (const auto q = P.pixel(c + 0.5 * p.axisLen * Vec3::UnitX() - 0.12 * p.axisLen * Vec3::UnitY()))
      labels.push_back({len, q->x(), q->y() + font, font, ink});
  }
  if (o.sweepBox && p.scene.positions.isGrid() && p.scene.positions.size() > 1)
    if (const auto q = P.pixel(p.scene.positions.gridMax_m())) labels.push_back({"sweep positions", q->x() + 4, q->y() - 4, font, {0.3, 0.3, 0.3}});
  std::vector<std::pair<std::string, Colour>> legend;
  if (ov.truth) legend.push_back({"truth", ink});
  for (const auto& e : ov.estimates) legend.push_back({e.method, methodStyle(e.method).colour});
  if (!ov.glints.empty()) legend.push_back({ov.glints.size() == 1 ? "glint point (" + ov.glints[0].pair + ")" : "glint points (per pair)", kGlintColour});
  if (ov.spheroid) legend.push_back({"iso-intensity spheroid", {0.15, 0.65, 0.85}});
  if (!ov.curves.empty()) legend.push_back({"intersection curves", {0.75, 0.05, 0.75}});
  if (!ov.rays.empty()) legend.push_back({"ray paths (colour: power, bar)", colormap(Colormap::Inferno, 0.6)});
  drawLabels(img, labels, legend, font);
}

}  // namespace

Image renderSnapshot(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry, const Vec3& objectPosition,
                     const SnapshotOptions& o, const Overlays& ov) {
  if (o.width < 1 || o.height < 1 || o.supersample < 1) throw std::invalid_argument("render: bad image size");
  if (o.width * o.supersample > 16384 || o.height * o.supersample > 16384)
    throw std::invalid_argument("render: width/height x supersample must be at most 16384");

  const SceneExtent extent = sceneExtent(scene, geometry, objectPosition);
  const Camera cam = o.camera ? *o.camera : defaultCamera(scene, geometry, objectPosition, double(o.width) / o.height);
  const Projection P = projectionOf(cam, extent, o.width, o.height);
  const Builder B(extent.centre);
  const scenes::PlaneRect rect = scenes::sensorPlaneRect(scene);
  const scenes::TriangleMesh placed = geometry.placed(objectPosition);
  const double objectRadius = placed.vertices.empty() ? glyphSize(scene) : 0.5 * (placed.bboxMax() - placed.bboxMin()).norm();
  const Painter painter{scene, B, rect, glyphSize(scene), axisLength(scene, rect), objectRadius};

  Batches batches;
  addBoardAndGlyphs(painter, batches);
  addObject(painter, placed, ov, batches);
  for (const auto& f : geometry.fixed) addFixedObject(painter, f.mesh, batches);
  addMarkers(painter, ov, batches);
  addBoxAndAxes(painter, o, batches);
  addRaysAndCurves(painter, ov, batches);
  if (o.lobes) addLobes(painter, batches);
  if (ov.spheroid) addSpheroid(painter, *ov.spheroid, batches);
  Image img = drawBatches(batches, P, cam, extent, rect.normal, o);

  if (o.labels) drawSceneLabels(img, painter, P, o, ov);
  // Colour bars for what colour encodes: the object's values at the right edge, the rays'
  // carried power (the colours of the paths above) beside it.
  const double barFont = std::max(11.0, o.height / 55.0);
  if (ov.objectColours) drawColourBar(img, {ov.objectColours->lo, ov.objectColours->hi, 0, 1, ov.objectColours->label}, barFont);
  if (!ov.rays.empty()) {
    double lo = 1e300, hi = 0;
    for (const auto& r : ov.rays)
      if (r.power > 0) lo = std::min(lo, r.power), hi = std::max(hi, r.power);
    if (hi > lo) drawColourBar(img, {lo, hi, 0.1, 0.9, "ray power (W), log scale"}, barFont, ov.objectColours ? 7.5 * barFont : 0);
  }
  return img;
}

std::string glInfo() { return gl::plugin().info(); }

}  // namespace glint::render
