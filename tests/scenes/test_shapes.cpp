// Sphere tessellation and the disc.
#include <gtest/gtest.h>

#include "glint/scenes/build.h"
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
