// The designer's checks of several objects: fixed objects below the sensor plane, and the
// tracked object meeting a fixed one at a sweep position (build.h).
#include <algorithm>
#include <cmath>
#include <limits>

#include "glint/scenes/build.h"
#include "glint/scenes/surface.h"

namespace glint::scenes {

namespace {

constexpr double kCutTolerance = 1e-9;  // metres

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  void add(const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  bool meets(const Box& o) const { return (lo.array() <= o.hi.array()).all() && (o.lo.array() <= hi.array()).all(); }
};

// Does the closed segment pq cross triangle abc (Moller-Trumbore, parallel segments excluded)?
bool segmentCrosses(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 d = q - p, e1 = b - a, e2 = c - a;
  const Vec3 h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) <= 1e-300) return false;
  const double f = 1.0 / det;
  const Vec3 s = p - a;
  const double u = f * s.dot(h);
  if (u < 0 || u > 1) return false;
  const Vec3 qv = s.cross(e1);
  const double v = f * d.dot(qv);
  if (v < 0 || u + v > 1) return false;
  const double t = f * e2.dot(qv);
  return t >= 0 && t <= 1;
}

// One object as the checks see it: an analytic sphere, or a placed mesh with its box.
struct Body {
  bool sphere = false;
  Vec3 centre = Vec3::Zero();
  double radius = 0;  // the sphere's, or the mesh's bounding sphere about `centre`
  const TriangleMesh* mesh = nullptr;
  Box box;
};

Body meshBody(const TriangleMesh& m) {
  Body b;
  b.mesh = &m;
  for (const auto& v : m.vertices) b.box.add(v);
  b.centre = 0.5 * (b.box.lo + b.box.hi);
  for (const auto& v : m.vertices) b.radius = std::max(b.radius, (v - b.centre).norm());
  return b;
}

Box triangleBox(const TriangleMesh& m, std::size_t t) {
  Box b;
  for (int k = 0; k < 3; ++k) b.add(m.vertices[m.triangles[t][std::size_t(k)]]);
  return b;
}

// The sphere (c, r) and the mesh's surface meet: some point of the mesh is nearer than r and
// some (a vertex: the farthest point of a triangle is a vertex) farther.
bool sphereMeetsMesh(const Vec3& c, double r, const TriangleMesh& m) {
  double far = 0;
  for (const auto& v : m.vertices) far = std::max(far, (v - c).norm());
  if (!(far > r + kCutTolerance)) return false;
  Box reach;
  reach.add(c - Vec3::Constant(r)), reach.add(c + Vec3::Constant(r));
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    if (!triangleBox(m, t).meets(reach)) continue;
    const auto& tri = m.triangles[t];
    if ((closestPointOnTriangle(c, m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]]) - c).norm() < r - kCutTolerance) return true;
  }
  return false;
}

// Some edge of mesh a crosses a triangle of mesh b, inside `common` (the boxes' overlap).
bool edgesCross(const TriangleMesh& a, const TriangleMesh& b, const Box& common) {
  std::vector<std::size_t> tb;
  for (std::size_t t = 0; t < b.triangles.size(); ++t)
    if (triangleBox(b, t).meets(common)) tb.push_back(t);
  if (tb.empty()) return false;
  for (std::size_t s = 0; s < a.triangles.size(); ++s) {
    const Box sb = triangleBox(a, s);
    if (!sb.meets(common)) continue;
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = a.vertices[a.triangles[s][std::size_t(k)]];
      const Vec3& q = a.vertices[a.triangles[s][std::size_t((k + 1) % 3)]];
      for (const std::size_t t : tb) {
        const auto& tri = b.triangles[t];
        if (!triangleBox(b, t).meets(sb)) continue;
        if (segmentCrosses(p, q, b.vertices[tri[0]], b.vertices[tri[1]], b.vertices[tri[2]])) return true;
      }
    }
  }
  return false;
}

bool bodiesMeet(const Body& x, const Body& y) {
  if ((x.centre - y.centre).norm() >= x.radius + y.radius) return false;
  if (x.sphere && y.sphere) return (x.centre - y.centre).norm() > std::abs(x.radius - y.radius);
  if (x.sphere) return sphereMeetsMesh(x.centre, x.radius, *y.mesh);
  if (y.sphere) return sphereMeetsMesh(y.centre, y.radius, *x.mesh);
  if (!x.box.meets(y.box)) return false;
  Box common;
  common.lo = x.box.lo.cwiseMax(y.box.lo), common.hi = x.box.hi.cwiseMin(y.box.hi);
  return edgesCross(*x.mesh, *y.mesh, common) || edgesCross(*y.mesh, *x.mesh, common);
}

Body fixedBody(const ObjectGeometry::Fixed& f) {
  Body b;
  b.sphere = isAnalyticSphere(f.geometry->shape);
  b.centre = f.boundCentre, b.radius = f.boundRadius;
  if (!b.sphere) {
    b.mesh = &f.mesh;
    for (const auto& v : f.mesh.vertices) b.box.add(v);
  }
  return b;
}

}  // namespace

std::vector<FixedPlaneCut> fixedPlaneCuts(const SceneDesc& scene, const ObjectGeometry& g) {
  const PlaneRect rect = sensorPlaneRect(scene);
  std::vector<FixedPlaneCut> out;
  for (std::size_t f = 0; f < g.fixed.size(); ++f) {
    const auto& fx = g.fixed[f];
    double low = std::numeric_limits<double>::infinity();
    if (isAnalyticSphere(fx.geometry->shape)) low = (fx.position - rect.origin).dot(rect.normal) - fx.geometry->radius_m();
    else
      for (const Vec3& v : fx.mesh.vertices) low = std::min(low, (v - rect.origin).dot(rect.normal));
    if (low < -kCutTolerance) out.push_back({f, -low});
  }
  return out;
}

std::vector<ObjectCut> objectCuts(const SceneDesc& scene, const ObjectGeometry& g) {
  std::vector<ObjectCut> out;
  if (g.fixed.empty()) return out;
  std::vector<Body> fixed;
  for (const auto& f : g.fixed) fixed.push_back(fixedBody(f));
  // The tracked object's bounding sphere about its reference point: placed only where it
  // reaches a fixed object's.
  const bool sphere = isAnalyticSphere(g.shape);
  const TriangleMesh local = sphere ? TriangleMesh{} : g.placed(Vec3::Zero());
  const Body localBody = sphere ? Body{} : meshBody(local);
  for (const auto& [name, ps] : scene.distinctSweeps()) {
    std::vector<ObjectCut> cuts(fixed.size());
    for (std::size_t i = 0; i < ps->size(); ++i) {
      const Vec3 p = ps->at(i);
      TriangleMesh placed;
      Body tracked;
      tracked.sphere = sphere;
      tracked.centre = sphere ? p : Vec3(p + localBody.centre);
      tracked.radius = sphere ? g.radius_m() : localBody.radius;
      for (std::size_t f = 0; f < fixed.size(); ++f) {
        if ((tracked.centre - fixed[f].centre).norm() >= tracked.radius + fixed[f].radius) continue;
        if (!sphere && !tracked.mesh) {
          placed = g.placed(p);
          tracked = meshBody(placed);
        }
        if (!bodiesMeet(tracked, fixed[f])) continue;
        ObjectCut& c = cuts[f];
        if (c.count++ == 0) c.index = i, c.position = p;
      }
    }
    for (std::size_t f = 0; f < fixed.size(); ++f) {
      if (!cuts[f].count) continue;
      cuts[f].sweep = name, cuts[f].fixed = f;
      out.push_back(cuts[f]);
    }
  }
  return out;
}

}  // namespace glint::scenes
