// Surface queries of the gap study: the nearest surface point and the glint point (the
// surface point of least range sum), against closed forms and brute force.
#include <gtest/gtest.h>

#include <cmath>

#include "glint/optics/rng.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"
#include "glint/scenes/shapes.h"
#include "glint/scenes/surface.h"
#include "test_util.h"

using namespace glint;
using namespace glint::scenes;

namespace {
double rangeSum(const Vec3& x, const Vec3& e, const Vec3& r) { return (x - e).norm() + (x - r).norm(); }

ObjectGeometry sphereGeometry(double R) {
  ObjectGeometry g;
  g.shape = Sphere{R};
  g.mesh = icosphere(R, 5);
  return g;
}
}  // namespace

TEST(Surface, SphereGlintObeysTheReflectionLaw) {
  optics::Rng rng(test::testSeed(), 0, 0, 0);
  const ObjectGeometry g = sphereGeometry(0.005);
  for (int t = 0; t < 200; ++t) {
    const Vec3 c(0.02 + 0.06 * rng.uniform(), 0.02 + 0.06 * rng.uniform(), 0.02 + 0.05 * rng.uniform());
    const Vec3 e(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0), r(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0);
    const SurfaceQuery q(g, c);
    const Vec3 x = q.glintPoint(e, r);
    EXPECT_NEAR((x - c).norm(), 0.005, 1e-15);
    // The normal bisects the directions to e and r (Fermat: a stationary range sum).
    const Vec3 nrm = (x - c).normalized(), ue = (e - x).normalized(), ur = (r - x).normalized();
    EXPECT_NEAR(nrm.dot(ue), nrm.dot(ur), 1e-7) << t;
    EXPECT_LT(nrm.cross(ue + ur).norm(), 1e-7 * (ue + ur).norm()) << t;
    // No surface point has a smaller range sum (random points, and the icosphere's vertices).
    for (int k = 0; k < 200; ++k) {
      Vec3 d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
      EXPECT_GE(rangeSum(c + 0.005 * d.normalized(), e, r), rangeSum(x, e, r) - 1e-15);
    }
  }
}

TEST(Surface, MeshGlintMatchesTheAnalyticSphere) {
  // The same query on a fine icosphere: within the tessellation's sagitta.
  ObjectGeometry mesh = sphereGeometry(0.005);
  mesh.shape = MeshShape{};
  const ObjectGeometry an = sphereGeometry(0.005);
  const Vec3 c(0.05, 0.04, 0.03);
  const SurfaceQuery qa(an, c), qm(mesh, c);
  const Vec3 e(0.03, 0.02, 0), r(0.09, 0.05, 0);
  EXPECT_LT((qa.glintPoint(e, r) - qm.glintPoint(e, r)).norm(), 2e-4);
  EXPECT_NEAR(rangeSum(qa.glintPoint(e, r), e, r), rangeSum(qm.glintPoint(e, r), e, r), 2e-6);
  const Vec3 p(0.06, 0.05, 0.02);
  EXPECT_NEAR((qm.closestPoint(p) - p).norm(), (p - c).norm() - 0.005, 2e-6);
  EXPECT_LT((qa.closestPoint(p) - (c + 0.005 * (p - c).normalized())).norm(), 1e-15);
}

TEST(Surface, TriangleRangeSumIsTheImageSourcePoint) {
  // A large horizontal triangle at z = 1: the minimiser is where the segment from r to the
  // mirrored e crosses the plane, x = (e + r)/2 for e, r at equal height.
  const Vec3 a(-10, -10, 1), b(10, -10, 1), c(0, 10, 1);
  const Vec3 e(0.3, 0.1, 0), r(-0.5, 0.4, 0);
  const Vec3 x = rangeSumMinimumOnTriangle(e, r, a, b, c);
  EXPECT_LT((x - Vec3(-0.1, 0.25, 1)).norm(), 1e-14);
  // Unequal heights: on the line from e' to r, and the range sum is |e' - r|.
  const Vec3 e2(0.3, 0.1, 0.5);
  const Vec3 y = rangeSumMinimumOnTriangle(e2, r, a, b, c);
  const Vec3 img(0.3, 0.1, 1.5);
  EXPECT_NEAR(rangeSum(y, e2, r), (img - r).norm(), 1e-14);
  // A small triangle off to the side: the minimum lies on its boundary, and brute force over
  // a fine barycentric grid finds nothing lower.
  const Vec3 A(2, 2, 1), B(2.5, 2, 1), C(2, 2.5, 1.2);
  const Vec3 z = rangeSumMinimumOnTriangle(e, r, A, B, C);
  double best = 1e300;
  for (int i = 0; i <= 400; ++i)
    for (int j = 0; i + j <= 400; ++j) {
      const double u = i / 400.0, v = j / 400.0;
      best = std::min(best, rangeSum(A + u * (B - A) + v * (C - A), e, r));
    }
  EXPECT_LE(rangeSum(z, e, r), best + 1e-12);
  EXPECT_GE(rangeSum(z, e, r), best - 1e-4);
  // closestPointOnTriangle: interior, edge and vertex regions.
  EXPECT_LT((closestPointOnTriangle(Vec3(0, 0, 3), a, b, c) - Vec3(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT((closestPointOnTriangle(Vec3(0, -20, 1), a, b, c) - Vec3(0, -10, 1)).norm(), 1e-15);
  EXPECT_LT((closestPointOnTriangle(Vec3(-30, -30, 1), a, b, c) - a).norm(), 1e-15);
}

TEST(Surface, PolyhedronGlintIsOnTheSurface) {
  const SceneDesc d = parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/trapezoidal-icositetrahedron.toml");
  const ObjectGeometry g = buildObject(d, 0);
  const Vec3 c(0.05, 0.04, 0.03);
  const SurfaceQuery q(g, c);
  const TriangleMesh m = g.placed(c);
  const Vec3 e(0.03, 0.02, 0), r(0.09, 0.05, 0);
  const Vec3 x = q.glintPoint(e, r);
  // On some face, and no vertex of the mesh does better.
  double dmin = 1e300;
  for (const auto& t : m.triangles)
    dmin = std::min(dmin, (closestPointOnTriangle(x, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]) - x).norm());
  EXPECT_LT(dmin, 1e-15);
  for (const Vec3& v : m.vertices) EXPECT_GE(rangeSum(v, e, r), rangeSum(x, e, r) - 1e-15);
}

// scenes::planeCuts: the positions at which the object reaches below the sensor plane. The
// ball of mouse4 (radius 0.5 cm, sensors in z = 0) by its analytic radius: touching the plane
// is clear, 1e-9 m below is the tolerance; a rotated polyhedron by its placed mesh's lowest
// vertex, found here from the placed mesh itself; each sweep is named and counted once.
TEST(Clearance, PlaneCutsNameTheDeepestPositionOfEachSweep) {
  const std::string mouse4 = std::string(GLINT_SOURCE_DIR) + "/scenes/mouse4.toml";
  SceneDesc d = parseSceneFile(mouse4, {"positions.list=[[5.0,4.0,0.4],[5.0,4.0,0.5],[5.0,4.0,3.0],[6.0,4.0,0.3]]"});
  ObjectGeometry g = buildObject(d, 0);
  auto cuts = planeCuts(d, g);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].sweep, "positions");
  EXPECT_EQ(cuts[0].count, 2u);  // 0.4 and 0.3 cm; 0.5 cm touches
  EXPECT_EQ(cuts[0].index, 3u);
  EXPECT_NEAR(cuts[0].depth_m, 0.002, 1e-15);
  EXPECT_TRUE(planeCuts(parseSceneFile(mouse4), buildObject(parseSceneFile(mouse4), 0)).empty());
  // A gap sweep of its own is checked and named; the positions' sweep is clear.
  d = parseSceneFile(mouse4, {"gap.grid={ min = [4.0, 4.0, 0.2], max = [6.0, 6.0, 3.0], steps = [3, 3, 2] }"});
  cuts = planeCuts(d, buildObject(d, 0));
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].sweep, "gap");
  EXPECT_EQ(cuts[0].count, 9u);  // the lower layer
  EXPECT_NEAR(cuts[0].depth_m, 0.003, 1e-15);
  // A rotated polyhedron: the depth is the placed mesh's lowest vertex below z = 0.
  d = parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/trapezoidal-icositetrahedron.toml",
                     {"object.rotation_deg=[20.0, 35.0, 10.0]"});
  g = buildObject(d, 0);
  const Vec3 p0 = d.positions.at(0);
  double lowest = 1e300;
  for (const Vec3& v : g.placed(p0).vertices) lowest = std::min(lowest, v.z());
  ASSERT_GT(lowest, 0.0);  // the shipped sweep is clear
  d = parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/trapezoidal-icositetrahedron.toml",
                     {"object.rotation_deg=[20.0, 35.0, 10.0]", "positions={ list = [[" + std::to_string(p0.x() * 100) + "," +
                                                                std::to_string(p0.y() * 100) + "," + std::to_string((p0.z() - lowest) * 100 - 0.1) + "]] }"});
  cuts = planeCuts(d, buildObject(d, 0));
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NEAR(cuts[0].depth_m, 0.001, 1e-8);  // the %f of the override rounds to 1e-6 cm
}

// A grid sweep is checked without visiting its nodes (corners for the deepest, a closed form
// per row for the count): against every node, here, under a tilted sensor plane (the rows'
// heights change along x) and a flat one; and an 8e9-node grid that clears the plane is
// checked at once.
TEST(Clearance, AGridIsCheckedInClosedFormAsNodeByNode) {
  const std::string mouse4 = std::string(GLINT_SOURCE_DIR) + "/scenes/mouse4.toml";
  for (const char* normal : {"[0.0, 0.0, 1.0]", "[0.35, -0.2, 1.0]", "[-0.4, 0.1, 1.0]"}) {
    const SceneDesc d = parseSceneFile(mouse4, {std::string("sensors[0].normal=") + normal,
                                                "positions={ grid = { min = [1.0, 1.0, 0.1], max = [9.0, 8.0, 2.5], steps = [17, 9, 7] } }"});
    const ObjectGeometry g = buildObject(d, 0);
    const PlaneRect rect = sensorPlaneRect(d);
    std::size_t count = 0, deepest = 0;
    double depth = 0;
    for (std::size_t i = 0; i < d.positions.size(); ++i) {
      const double h = (d.positions.at(i) - rect.origin).dot(rect.normal) - g.radius_m();
      if (h >= -1e-9) continue;
      ++count;
      if (-h > depth) depth = -h, deepest = i;
    }
    ASSERT_GT(count, 0u) << normal;
    const auto cuts = planeCuts(d, g);  // the [gap] and [calibration] grids of mouse4 may cut a tilted plane too
    ASSERT_FALSE(cuts.empty()) << normal;
    ASSERT_EQ(cuts[0].sweep, "positions") << normal;
    EXPECT_EQ(cuts[0].count, count) << normal;
    EXPECT_EQ(cuts[0].index, deepest) << normal;
    EXPECT_NEAR(cuts[0].depth_m, depth, 1e-15) << normal;
  }
  const SceneDesc big = parseSceneFile(mouse4, {"positions={ grid = { min = [1.0, 1.0, 1.0], max = [2.0, 2.0, 2.0], steps = [2000, 2000, 2000] } }"});
  EXPECT_TRUE(planeCuts(big, buildObject(big, 0)).empty());
}
