// The icositetrahedra of 000 Fig. 12, built as polar duals: combinatorics, planarity,
// convexity, and the dihedral angles of the Catalan solids.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "glint/scenes/polyhedra.h"
#include "test_util.h"

using namespace glint;
using namespace glint::scenes;

namespace {
std::set<std::pair<std::uint32_t, std::uint32_t>> edges(const PolyhedronGeometry& g) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> e;
  for (const auto& f : g.faces)
    for (std::size_t i = 0; i < f.size(); ++i) e.insert(std::minmax(f[i], f[(i + 1) % f.size()]));
  return e;
}

void checkSolid(Polyhedron which, std::size_t nv, std::size_t faceSize, std::size_t ne,
                std::map<std::size_t, std::size_t> degreeCounts, double dihedralDeg) {
  const PolyhedronGeometry& g = polyhedron(which);
  EXPECT_EQ(g.vertices.size(), nv);
  ASSERT_EQ(g.faces.size(), 24u);
  for (const auto& f : g.faces) EXPECT_EQ(f.size(), faceSize);
  const auto e = edges(g);
  EXPECT_EQ(e.size(), ne);
  // Euler characteristic of a sphere.
  EXPECT_EQ(static_cast<long>(g.vertices.size()) - static_cast<long>(e.size()) + static_cast<long>(g.faces.size()), 2);
  // Circumradius 1.
  double rmax = 0;
  for (const auto& v : g.vertices) rmax = std::max(rmax, v.norm());
  EXPECT_NEAR(rmax, 1.0, 1e-14);
  // Every face planar, outward, and the solid convex (all vertices behind every face plane).
  for (std::size_t fi = 0; fi < g.faces.size(); ++fi) {
    const Vec3& n = g.faceNormals[fi];
    const double d = n.dot(g.vertices[g.faces[fi][0]]);
    EXPECT_GT(d, 0.0);
    for (auto vi : g.faces[fi]) EXPECT_NEAR(n.dot(g.vertices[vi]), d, 1e-13) << "face " << fi << " not planar";
    for (const auto& v : g.vertices) EXPECT_LE(n.dot(v), d + 1e-13) << "not convex at face " << fi;
    // Counter-clockwise seen from outside.
    const auto& f = g.faces[fi];
    const Vec3 c = (g.vertices[f[1]] - g.vertices[f[0]]).cross(g.vertices[f[2]] - g.vertices[f[0]]);
    EXPECT_GT(c.dot(n), 0.0);
  }
  // Vertex degrees.
  std::map<std::uint32_t, std::size_t> deg;
  for (const auto& ed : e) ++deg[ed.first], ++deg[ed.second];
  std::map<std::size_t, std::size_t> counts;
  for (const auto& [v, d] : deg) ++counts[d];
  EXPECT_EQ(counts, degreeCounts);
  // All dihedral angles equal (a Catalan solid), equal to the known value.
  for (std::size_t a = 0; a < g.faces.size(); ++a)
    for (std::size_t b = a + 1; b < g.faces.size(); ++b) {
      int shared = 0;
      for (auto i : g.faces[a])
        for (auto j : g.faces[b]) shared += (i == j);
      if (shared != 2) continue;
      const double dihedral = 180.0 - radToDeg(std::acos(g.faceNormals[a].dot(g.faceNormals[b])));
      EXPECT_NEAR(dihedral, dihedralDeg, 1e-4) << "faces " << a << ", " << b;
    }
  EXPECT_NEAR(radToDeg(adjacentFaceNormalAngle(which)), 180.0 - dihedralDeg, 1e-4);
}
}  // namespace

TEST(Polyhedra, TrapezoidalIcositetrahedron) {
  // Dual of the rhombicuboctahedron: 26 vertices (6 + 12 of degree 4, 8 of degree 3),
  // 24 kites, 48 edges; dihedral angle arccos(-(7 + 4 sqrt 2) / 17) = 138 deg 07' 05".
  const double dihedral = radToDeg(std::acos(-(7.0 + 4.0 * std::sqrt(2.0)) / 17.0));
  checkSolid(Polyhedron::TrapezoidalIcositetrahedron, 26, 4, 48, {{3, 8}, {4, 18}}, dihedral);
  EXPECT_NEAR(dihedral, 138.0 + 7.0 / 60 + 5.0 / 3600, 2e-4);
}

TEST(Polyhedra, PentagonalIcositetrahedron) {
  // Dual of the snub cube: 38 vertices (6 of degree 4, 32 of degree 3), 24 pentagons,
  // 60 edges; dihedral angle 136 deg 18' 33" = 136.3092 deg.
  checkSolid(Polyhedron::PentagonalIcositetrahedron, 38, 5, 60, {{3, 32}, {4, 6}}, 136.30918);
}

TEST(Polyhedra, KitesHaveTwoRadii) {
  // The deltoidal solid has vertices at two distances: the 6 on the axes and the 12 edge
  // vertices at circumradius 1... and the 8 cube-corner vertices nearer in.
  const auto& g = polyhedron(Polyhedron::TrapezoidalIcositetrahedron);
  std::set<long> radii;
  for (const auto& v : g.vertices) radii.insert(std::lround(v.norm() * 1e9));
  EXPECT_GE(radii.size(), 2u);
}

TEST(Polyhedra, MeshIsClosedAndOutward) {
  for (auto which : {Polyhedron::TrapezoidalIcositetrahedron, Polyhedron::PentagonalIcositetrahedron}) {
    const TriangleMesh m = polyhedronMesh(which, 0.02);
    EXPECT_EQ(m.triangles.size(), which == Polyhedron::TrapezoidalIcositetrahedron ? 48u : 72u);
    // Divergence theorem: volume = (1/3) sum of centroid . normal * area > 0 for an
    // outward-wound closed mesh; and each triangle faces away from the centre.
    double vol = 0.0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      const Vec3 c = (m.vertices[tri[0]] + m.vertices[tri[1]] + m.vertices[tri[2]]) / 3.0;
      EXPECT_GT(c.dot(m.triangleNormal(t)), 0.0);
      vol += m.vertices[tri[0]].dot(m.vertices[tri[1]].cross(m.vertices[tri[2]])) / 6.0;
    }
    EXPECT_GT(vol, 0.0);
    EXPECT_LT(vol, 4.0 / 3.0 * kPi * 0.02 * 0.02 * 0.02);
  }
}
