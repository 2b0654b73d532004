#include "glint/scenes/polyhedra.h"

#include <algorithm>
#include <cmath>
#include <Eigen/Dense>

#include "glint/optics/error.h"

namespace glint::scenes {

namespace {

// Rhombicuboctahedron: all permutations of (+-1, +-1, +-(1 + sqrt 2)): 24 vertices.
std::vector<Vec3> rhombicuboctahedronVertices() {
  const double a = 1.0 + std::sqrt(2.0);
  std::vector<Vec3> v;
  for (int axis = 0; axis < 3; ++axis)
    for (int s0 : {-1, 1})
      for (int s1 : {-1, 1})
        for (int s2 : {-1, 1}) {
          Vec3 p(s0 * 1.0, s1 * 1.0, s2 * 1.0);
          p[axis] *= a;
          v.push_back(p);
        }
  return v;
}

// Snub cube: with the tribonacci constant t (t^3 = t^2 + t + 1), the even permutations of
// (+-1, +-1/t, +-t) with an even number of plus signs and the odd permutations with an odd
// number of plus signs: 24 vertices.
std::vector<Vec3> snubCubeVertices() {
  double t = 1.8;
  for (int i = 0; i < 50; ++i) t -= (t * t * t - t * t - t - 1.0) / (3 * t * t - 2 * t - 1.0);
  const double base[3] = {1.0, 1.0 / t, t};
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {1, 0, 2}, {0, 2, 1}, {2, 1, 0}};
  std::vector<Vec3> v;
  for (int p = 0; p < 6; ++p) {
    const bool even = p < 3;
    for (int s = 0; s < 8; ++s) {
      const int signs[3] = {(s & 1) ? 1 : -1, (s & 2) ? 1 : -1, (s & 4) ? 1 : -1};
      const int plus = (signs[0] > 0) + (signs[1] > 0) + (signs[2] > 0);
      if ((plus % 2 == 0) != even) continue;
      Vec3 q;
      for (int k = 0; k < 3; ++k) q[k] = signs[k] * base[perms[p][k]];
      v.push_back(q);
    }
  }
  return v;
}

// Polar dual of the convex hull of `primal` (all primal vertices at distance R): the solid
// {x : v_i . x <= R^2}. Its vertices are the points where three or more of these planes
// meet; face i collects the vertices on plane i.
PolyhedronGeometry polarDual(const std::vector<Vec3>& primal) {
  const double r2 = primal.front().squaredNorm();
  const double tol = 1e-9 * r2;
  std::vector<Vec3> verts;
  const std::size_t n = primal.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        Eigen::Matrix3d a;
        a.row(0) = primal[i];
        a.row(1) = primal[j];
        a.row(2) = primal[k];
        if (std::abs(a.determinant()) < 1e-9 * r2 * std::sqrt(r2)) continue;
        const Vec3 x = a.fullPivLu().solve(Vec3::Constant(r2));
        bool inside = true;
        for (const auto& v : primal)
          if (v.dot(x) > r2 + tol) {
            inside = false;
            break;
          }
        if (!inside) continue;
        bool dup = false;
        for (const auto& y : verts)
          if ((y - x).norm() < 1e-9 * std::sqrt(r2)) dup = true;
        if (!dup) verts.push_back(x);
      }
  double circum = 0.0;
  for (const auto& v : verts) circum = std::max(circum, v.norm());
  PolyhedronGeometry g;
  for (const auto& v : verts) g.vertices.push_back(v / circum);
  for (const auto& pv : primal) {
    std::vector<std::uint32_t> face;
    for (std::size_t q = 0; q < verts.size(); ++q)
      if (std::abs(pv.dot(verts[q]) - r2) < tol) face.push_back(static_cast<std::uint32_t>(q));
    // Order counter-clockwise about the outward normal pv.
    const Vec3 nrm = pv.normalized();
    Vec3 c = Vec3::Zero();
    for (auto q : face) c += g.vertices[q];
    c /= static_cast<double>(face.size());
    const Vec3 e1 = (g.vertices[face[0]] - c).normalized();
    const Vec3 e2 = nrm.cross(e1);
    std::sort(face.begin(), face.end(), [&](std::uint32_t a, std::uint32_t b) {
      const Vec3 da = g.vertices[a] - c, db = g.vertices[b] - c;
      return std::atan2(da.dot(e2), da.dot(e1)) < std::atan2(db.dot(e2), db.dot(e1));
    });
    g.faces.push_back(face);
    g.faceNormals.push_back(nrm);
  }
  return g;
}

}  // namespace

const PolyhedronGeometry& polyhedron(Polyhedron which) {
  static const PolyhedronGeometry trap = polarDual(rhombicuboctahedronVertices());
  static const PolyhedronGeometry pent = polarDual(snubCubeVertices());
  return which == Polyhedron::TrapezoidalIcositetrahedron ? trap : pent;
}

TriangleMesh polyhedronMesh(Polyhedron which, double circumradius) {
  const PolyhedronGeometry& g = polyhedron(which);
  TriangleMesh m;
  for (const auto& v : g.vertices) m.vertices.push_back(v * circumradius);
  for (const auto& f : g.faces)
    for (std::size_t k = 1; k + 1 < f.size(); ++k) m.triangles.push_back({f[0], f[k], f[k + 1]});
  return m;
}

double adjacentFaceNormalAngle(Polyhedron which) {
  const PolyhedronGeometry& g = polyhedron(which);
  // Two faces are adjacent when they share two vertices (an edge).
  for (std::size_t a = 0; a < g.faces.size(); ++a)
    for (std::size_t b = a + 1; b < g.faces.size(); ++b) {
      int shared = 0;
      for (auto i : g.faces[a])
        if (std::find(g.faces[b].begin(), g.faces[b].end(), i) != g.faces[b].end()) ++shared;
      if (shared == 2) return std::acos(std::clamp(g.faceNormals[a].dot(g.faceNormals[b]), -1.0, 1.0));
    }
  GLINT_CHECK(false, "polyhedron without adjacent faces");
  return 0.0;
}

}  // namespace glint::scenes
