// The Embree wrappers: exact double-precision hits on the analytic sphere and on triangles,
// occlusion, and errors turned into exceptions.
#include <gtest/gtest.h>

#include "embree.h"  // the module's own wrapper (raytrace/src)
#include "glint/scenes/shapes.h"
#include "test_util.h"

using namespace glint;
using namespace glint::raytrace;

TEST(Embree, SphereHitIsExact) {
  Device dev;
  Scene s(dev);
  const Vec3 c(0.05, 0.04, 0.03);
  const double R = 0.005;
  s.addSphere(c, R);
  s.commit();
  const Vec3 o(0.03, 0.02, 0.0);
  const Vec3 d = (c - o).normalized();
  const auto h = s.intersect(o, d, 0.0, 1.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, (c - o).norm() - R, 1e-15);
  EXPECT_NEAR((h->point - c).norm(), R, 1e-16);
  EXPECT_NEAR((h->normal + d).norm(), 0.0, 1e-12);
  EXPECT_TRUE(s.occluded(o, d, 0.0, 1.0));
  EXPECT_FALSE(s.occluded(o, d, 0.0, 0.5 * h->t));
  EXPECT_FALSE(s.intersect(o, -d, 0.0, 1.0));
}

TEST(Embree, TriangleHitInDouble) {
  Device dev;
  Scene s(dev);
  const scenes::TriangleMesh disc = scenes::discMesh(0.1, 64);  // z = 0, facing -z
  scenes::TriangleMesh m = disc;
  for (auto& v : m.vertices) v.z() += 0.07;
  s.addMesh(m);
  s.commit();
  const auto h = s.intersect(Vec3(0.01, 0.02, 0.0), Vec3(0, 0, 1), 0.0, 1.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 0.07, 1e-15);
  EXPECT_NEAR(h->normal.z(), -1.0, 1e-15);
}

TEST(Embree, ErrorsBecomeExceptions) {
  Device dev;
  // An invalid call on the device: an unknown geometry type is recorded by the callback.
  RTCGeometry g = rtcNewGeometry(dev.get(), RTCGeometryType(12345));
  if (g) rtcReleaseGeometry(g);
  EXPECT_THROW(dev.check("rtcNewGeometry"), std::runtime_error);
  EXPECT_NO_THROW(dev.check("again"));
}
