// The Embree wrappers: exact double-precision hits on the analytic sphere and on triangles,
// occlusion, and errors turned into exceptions.
#include <gtest/gtest.h>

#include <cstring>

#include "embree.h"  // the module's own wrapper (raytrace/src)
#include "glint/optics/rng.h"
#include "glint/optics/sampling.h"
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

TEST(Embree, TheLoneSphereIsMetWithoutEmbreeAsWithIt) {
  // intersectSphere (no Embree query made) against intersect (Embree's float ray, refined in
  // double): the same hits on rays from outside, from the surface outwards and inwards, and
  // at grazing incidence the answer of the exact geometry, written here independently: a ray
  // whose distance from the centre is R (1 - 1e-9) hits, one at R (1 + 1e-9) misses.
  Device dev;
  Scene s(dev);
  const Vec3 c(0.05, 0.04, 0.03);
  const double R = 0.02;
  const unsigned id = s.addSphere(c, R);
  s.commit();
  std::vector<RecordedQuery> log;
  s.recordQueries(&log);
  optics::Rng rng(7, 0, 0, 0);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 o = i % 2 ? Vec3(rng.uniform() * 0.1, rng.uniform() * 0.1, 0.0)
                         : Vec3(c + (R + 1e-7) * optics::sampleUniformCone(rng.uniform(), rng.uniform(), -1.0));
    const Vec3 d = optics::sampleUniformCone(rng.uniform(), rng.uniform(), -1.0);
    const double tmin = i % 2 ? 0.0 : 1e-7;
    const auto a = s.intersectSphere(id, o, d, tmin, 1.0), b = s.intersect(o, d, tmin, 1.0);
    ASSERT_EQ(bool(a), bool(b)) << i;
    if (!a) continue;
    ++hits;
    EXPECT_EQ(a->geomID, b->geomID);
    EXPECT_EQ(a->primID, b->primID);
    EXPECT_NEAR(a->t, b->t, 1e-12) << i;
    EXPECT_NEAR((a->point - b->point).norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR((a->point - c).norm(), R, 1e-16);
    EXPECT_NEAR(a->normal.dot((a->point - c) / R), 1.0, 1e-14);
  }
  EXPECT_GT(hits, 4000);
  // Both are recorded as the same rtcIntersect1 query, with the same answer.
  ASSERT_EQ(log.size(), 40000u);
  for (std::size_t i = 0; i < log.size(); i += 2) {
    const RTCRay &a = log[i].ray, &b = log[i + 1].ray;
    EXPECT_EQ(std::memcmp(&a, &b, sizeof(RTCRay)), 0) << i;
    EXPECT_EQ(log[i].hit, log[i + 1].hit) << i;
    EXPECT_FALSE(log[i].occlusion);
  }
  for (const double side : {-1.0, 1.0}) {
    const Vec3 o = c + Vec3(-0.5, R * (1 + side * 1e-9), 0.0), d = Vec3::UnitX();
    EXPECT_EQ(bool(s.intersectSphere(id, o, d, 0.0, 1.0)), side < 0) << side;
  }
  EXPECT_EQ(log.size(), 40002u);
  s.recordQueries(nullptr);
  // The replay makes them on Embree's own float sphere: the same answers but for rays within
  // float rounding of the tangent (the two grazing rays above, 1e-9 R from it).
  std::size_t mismatches = 0;
  double seconds = -1;
  const std::size_t replayed = s.replay(log, mismatches, seconds);
  EXPECT_LE(mismatches, 2u + 2u);
  EXPECT_NEAR(double(replayed), 2.0 * hits + 1, 4.0);
  EXPECT_GE(seconds, 0.0);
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
