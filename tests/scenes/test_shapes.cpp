// Sphere tessellation and the disc.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"
#include "glint/scenes/shapes.h"
#include "test_util.h"

using namespace glint;
using namespace glint::scenes;

TEST(Shapes, IcosphereOnTheSphereAndOutward) {
  for (int level = 0; level <= 5; ++level) {
    const TriangleMesh m = icosphere(0.5, level);
    EXPECT_EQ(m.triangles.size(), 20u * (1u << (2 * level)));
    for (const auto& v : m.vertices) EXPECT_NEAR(v.norm(), 0.5, 1e-15);
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      EXPECT_GT(m.triangleNormal(t).dot(m.vertices[tri[0]] + m.vertices[tri[1]] + m.vertices[tri[2]]), 0.0);
    }
    // Euler: V - E + F = 2 with E = 3F/2.
    EXPECT_EQ(static_cast<long>(m.vertices.size()) - 3 * static_cast<long>(m.triangles.size()) / 2 +
                  static_cast<long>(m.triangles.size()),
              2);
  }
  // The inscribed polyhedron's area converges to 4 pi r^2 from below.
  const double a4 = icosphere(1.0, 4).area(), a5 = icosphere(1.0, 5).area();
  EXPECT_LT(a4, a5);
  EXPECT_LT(a5, 4 * kPi);
  EXPECT_GT(a5, 4 * kPi * 0.999);
}

TEST(Shapes, DiscFacesMinusZ) {
  const TriangleMesh m = discMesh(0.3, 64);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) EXPECT_NEAR(m.triangleNormal(t).z(), -1.0, 1e-15);
  EXPECT_NEAR(m.area(), 0.5 * 64 * 0.09 * std::sin(2 * kPi / 64), 1e-14);
}

TEST(Shapes, IntrinsicXYZRotation) {
  // Intrinsic X then Y then Z is R = Rx Ry Rz: rotating (1,0,0) by z=90 first (innermost)
  // gives (0,1,0), then y=0, then x=90 takes (0,1,0) to (0,0,1).
  const Eigen::Matrix3d r = rotationFromIntrinsicXYZ(Vec3(90, 0, 90));
  EXPECT_NEAR((r * Vec3(1, 0, 0) - Vec3(0, 0, 1)).norm(), 0.0, 1e-15);
  const Eigen::Matrix3d ry = rotationFromIntrinsicXYZ(Vec3(0, 90, 0));
  EXPECT_NEAR((ry * Vec3(0, 0, 1) - Vec3(1, 0, 0)).norm(), 0.0, 1e-15);
}

// The overlap checks of several objects (build.h, objectCuts / fixedPlaneCuts) against
// independent answers: the distance between analytic spheres, the depth of a sphere's cap
// through a large plate whose edges stay outside the sphere, and a box through a plate.
namespace {

std::string twoObjects(const std::string& tracked, const std::string& fixed, const std::string& positions) {
  return R"(units = "cm"
[[sensors]]
name = "F1"
position = [3.0, 2.0, 0.0]
[[sensors]]
name = "F2"
position = [9.0, 5.0, 0.0]
[[sensors]]
name = "F3"
position = [6.0, 10.0, 0.0]
[[objects]]
)" + tracked + "\n[[objects]]\n" + fixed + "\n[positions]\n" + positions + "\n";
}

std::string plateFile() {
  // A 20 x 20 cm square at z = 0 (mesh units cm), centred on its origin; a file of this
  // process (ctest runs the tests that read it side by side, each in its own process).
  const std::string path = ::testing::TempDir() + "overlap-plate-" + std::to_string(::getpid()) + ".obj";
  std::ofstream(path) << "v -10 -10 0\nv 10 -10 0\nv 10 10 0\nv -10 10 0\nf 1 2 3\nf 1 3 4\n";
  return path;
}

}  // namespace

TEST(Overlap, SpheresByTheirRadiiAndAListCountsEveryPosition) {
  // Fixed ball of radius 1 at (6, 5, 4); the tracked ball of radius 0.5 with its centre 1.6,
  // 1.4, 0.8, 0.4 cm from it: apart, meeting, meeting, wholly inside (the surfaces do not
  // meet: |R1 - R2| = 0.5 > 0.4); then far away.
  const std::string text = twoObjects("shape = \"sphere\"\nradius = 0.5", "shape = \"sphere\"\nradius = 1.0\nposition = [6.0, 5.0, 4.0]",
                                      "list = [[4.4, 5.0, 4.0], [4.6, 5.0, 4.0], [5.2, 5.0, 4.0], [5.6, 5.0, 4.0], [3.0, 5.0, 9.0]]");
  const SceneDesc d = parseSceneString(text, "t.toml");
  const ObjectGeometry g = buildObject(d, 0);
  const auto cuts = objectCuts(d, g);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].sweep, "positions");
  EXPECT_EQ(cuts[0].count, 2u);
  EXPECT_EQ(cuts[0].index, 1u);
  EXPECT_TRUE(fixedPlaneCuts(d, g).empty());
}

TEST(Overlap, AMeshWhollyInsideABallCutsNothing) {
  // The fixed 20 cm plate inside a tracked ball of radius 20 cm: the plate's farthest point is
  // 14.1 cm from the centre, so the ball's surface does not meet it; a ball of radius 12 cm
  // crosses it (nearest point 0 cm, farthest 14.1 cm).
  const std::string text = twoObjects("shape = \"sphere\"\nradius = 20.0",
                                      "shape = \"mesh\"\nmesh = \"" + plateFile() + "\"\nmesh_units = \"cm\"\nanchor = \"origin\"\nposition = [5.0, 5.0, 30.0]",
                                      "list = [[5.0, 5.0, 30.0]]");
  const SceneDesc d = parseSceneString(text, "t.toml");
  EXPECT_TRUE(objectCuts(d, buildObject(d, 0)).empty());
  const SceneDesc d12 = parseSceneString(text, "t.toml", {"objects[0].radius=12.0"});
  EXPECT_EQ(objectCuts(d12, buildObject(d12, 0)).size(), 1u);
}

TEST(Overlap, ASphereThroughALargePlateIsFoundAwayFromItsEdges) {
  // The tracked ball (radius 0.5 cm) above a fixed 20 cm plate lifted to z = 1 cm: a grid of
  // heights 1.3 .. 1.7 cm (step 0.1) meets the plate while the height is below 1.5 (the cap
  // crosses the plate's interior; no edge of the plate comes near the ball).
  const std::string text = twoObjects("shape = \"sphere\"\nradius = 0.5",
                                      "shape = \"mesh\"\nmesh = \"" + plateFile() + "\"\nmesh_units = \"cm\"\nanchor = \"origin\"\nposition = [5.0, 5.0, 1.0]",
                                      "grid = { min = [4.0, 4.0, 1.3], max = [6.0, 6.0, 1.7], steps = [3, 3, 5] }");
  const SceneDesc d = parseSceneString(text, "t.toml");
  const ObjectGeometry g = buildObject(d, 0);
  const auto cuts = objectCuts(d, g);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].count, 2u * 9u);  // heights 1.3 and 1.4, nine (x, y) each; 1.5 only touches
  EXPECT_EQ(cuts[0].index, 0u);
  // The plate at z = 1 cm is above the sensor plane; moved to z = -0.5 cm it cuts it.
  EXPECT_TRUE(fixedPlaneCuts(d, g).empty());
  const SceneDesc low = parseSceneString(text, "t.toml", {"objects[1].position=[5.0,5.0,-0.5]", "positions.grid.min=[4.0,4.0,3.0]",
                                                          "positions.grid.max=[6.0,6.0,4.0]"});
  const auto planeCuts = fixedPlaneCuts(low, buildObject(low, 0));
  ASSERT_EQ(planeCuts.size(), 1u);
  EXPECT_NEAR(planeCuts[0].depth_m, 0.005, 1e-12);
  EXPECT_TRUE(objectCuts(low, buildObject(low, 0)).empty());
}

TEST(Overlap, MeshesByTheirEdgesAndAContainedObjectCutsNothing) {
  // A tracked icositetrahedron (circumradius 1 cm) through the fixed plate at z = 1 cm: it
  // meets the plate where its lowest vertex is below the plate and its highest above; its
  // vertices span [-r, r] in z (a vertex on each pole, rotation 0), so centres at heights
  // 0.5 .. 2.5 cm meet it below 2 and above 0 (exclusive); the count is checked against the
  // vertex heights, an answer independent of the edge tests.
  const std::string text = twoObjects("shape = \"trapezoidal-icositetrahedron\"\nradius = 1.0",
                                      "shape = \"mesh\"\nmesh = \"" + plateFile() + "\"\nmesh_units = \"cm\"\nanchor = \"origin\"\nposition = [5.0, 5.0, 1.0]",
                                      "list = [[5.0, 5.0, 2.5], [5.0, 5.0, 1.5], [5.0, 5.0, 1.9], [5.0, 5.0, 2.1], [5.0, 5.0, 0.5]]");
  const SceneDesc d = parseSceneString(text, "t.toml", {});
  const ObjectGeometry g = buildObject(d, 0);
  double lo = 1e9, hi = -1e9;
  for (const auto& v : g.mesh.vertices) lo = std::min(lo, v.z()), hi = std::max(hi, v.z());
  // The independent answer from the vertex heights: the positions whose span holds z = 1 cm.
  std::size_t want = 0;
  const SceneDesc& dd = d;
  for (std::size_t i = 0; i < dd.positions.size(); ++i) {
    const double z = dd.positions.at(i).z();
    want += (z + lo < 0.01 - 1e-9 && z + hi > 0.01 + 1e-9);
  }
  const auto cuts = objectCuts(d, g);
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_EQ(cuts[0].count, want);
  EXPECT_EQ(cuts[0].index, 1u);
  EXPECT_GE(want, 3u);
}

TEST(Shape, TheClosedSetOfShapesByName) {
  // Every name the scene format has maps to its alternative and back; what the ray tracer asks
  // of each (analytic, one-sided, convex) and the radius it keeps.
  std::size_t names = 0;
  for (const char* n : {"sphere", "disc", "trapezoidal-icositetrahedron", "pentagonal-icositetrahedron", "mesh"}) {
    const auto s = shapeNamed(n, 0.25);
    ASSERT_TRUE(s) << n;
    EXPECT_STREQ(shapeName(*s), n);
    EXPECT_NE(shapeNames().find(n), std::string::npos);
    EXPECT_DOUBLE_EQ(radiusOf(*s), isMesh(*s) ? 0.0 : 0.25) << n;
    EXPECT_EQ(isConvex(*s), !isMesh(*s)) << n;
    EXPECT_EQ(adjacentFaceAngle(*s).has_value(), std::holds_alternative<PolyhedronShape>(*s)) << n;
    ++names;
  }
  EXPECT_EQ(names, std::variant_size_v<Shape> + 1);  // the two icositetrahedra share PolyhedronShape
  EXPECT_FALSE(shapeNamed("cube", 1.0));
  EXPECT_TRUE(isAnalyticSphere(Sphere{1.0}) && !isAnalyticSphere(Disc{1.0}));
  EXPECT_TRUE(isOneSided(Disc{1.0}) && !isOneSided(Sphere{1.0}));
}

TEST(Shape, ReachAndBoundsAgainstTheTessellation) {
  // The analytic sphere reaches its radius in every direction (its icosphere, inscribed, no
  // further); a polyhedron reaches exactly as far as its farthest vertex along the direction,
  // checked against points sampled on its faces, none of which may go further.
  const Eigen::Matrix3d R = rotationFromIntrinsicXYZ(Vec3(20, -35, 50));
  const Shape ball = Sphere{0.3};
  const TriangleMesh ico = tessellate(ball, 3);
  const Shape poly = PolyhedronShape{Polyhedron::PentagonalIcositetrahedron, 0.3};
  const TriangleMesh faces = tessellate(poly);
  for (const Vec3& u : {Vec3(0, 0, 1), Vec3(1, 2, -2).normalized(), Vec3(-0.3, 0.1, 0.9).normalized()}) {
    EXPECT_DOUBLE_EQ(reachAlong(ball, ico, R, u), 0.3);
    for (const Vec3& v : ico.vertices) EXPECT_LE((R * v).dot(u), 0.3 + 1e-15);
    const double reach = reachAlong(poly, faces, R, u);
    double best = -1;
    for (const auto& t : faces.triangles)
      for (double a = 0; a <= 1; a += 0.125)
        for (double b = 0; a + b <= 1; b += 0.125) {
          const Vec3 x = faces.vertices[t[0]] + a * (faces.vertices[t[1]] - faces.vertices[t[0]]) + b * (faces.vertices[t[2]] - faces.vertices[t[0]]);
          best = std::max(best, (R * x).dot(u));
        }
    EXPECT_NEAR(reach, best, 1e-12);  // the corners are among the samples
  }
  EXPECT_DOUBLE_EQ(boundingRadius(ball, ico), 0.3);
  EXPECT_NEAR(boundingRadius(poly, faces), 0.3, 1e-12);  // the vertices lie on the circumsphere
}
