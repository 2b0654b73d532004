// The error set Omega and the point/plane hypothesis for glint's Hanebeck estimator.
#include <gtest/gtest.h>

#include "common.h"
#include "glint/localizer/hanebeck_set.h"

using namespace glint;
using namespace glint::localizer;

namespace {
const Array kArray = test::colocated({{0.0, 0.0, 0}, {0.08, 0.01, 0}, {0.1, 0.07, 0}, {0.05, 0.11, 0}, {-0.01, 0.07, 0}});

// A mirror plane n.x = d: every emitter seen through its image.
Measurements planeMeasurements(const Vec3& n, double d, double gain) {
  Measurements m(kArray.size());
  for (std::size_t e = 0; e < kArray.size(); ++e)
    for (std::size_t r = 0; r < kArray.size(); ++r) {
      const Vec3 img = kArray.emitters[e] - 2 * (n.dot(kArray.emitters[e]) - d) * n;
      const double s = (kArray.receivers[r] - img).norm();
      m.power(Eigen::Index(e), Eigen::Index(r)) = gain / (s * s);
    }
  return m;
}
}  // namespace

TEST(HanebeckSet, PointDataIsAPointAndPlaneDataAPlane) {
  Options o;
  o.noise = NoiseModel{1e-3, 0};
  const Measurements mp = test::idealMeasurements(kArray, Vec3(0.04, 0.05, 0.06), 2.0);
  const Estimate ep = locateHanebeck(kArray, mp, o);
  ASSERT_EQ(ep.status, Status::Ok);
  const HanebeckSet sp = hanebeckErrorSet(kArray, mp, o, ep);
  ASSERT_TRUE(sp.ok) << sp.note;
  std::cout << "point data: d_point " << sp.dPoint << ", d_plane " << sp.dPlane << "\n";
  EXPECT_NEAR(sp.dPoint, 1.0, 1e-9);
  EXPECT_EQ(sp.hypothesis, "point");
  const Measurements mq = planeMeasurements(Vec3(0.1, -0.05, 1).normalized(), 0.05, 2.0);
  const Estimate eq = locateHanebeck(kArray, mq, o);  // may well be inadmissible: a plane is no point
  const HanebeckSet sq = hanebeckErrorSet(kArray, mq, o, eq);
  std::cout << "plane data: d_point " << sq.dPoint << ", d_plane " << sq.dPlane << "\n";
  EXPECT_NEAR(sq.dPlane, 1.0, 1e-6);
  EXPECT_EQ(sq.hypothesis, "plane");
}

TEST(HanebeckSet, OmegaHoldsBoundedErrors) {
  // Errors bounded by the ellipsoid (3 sigma, uniform in it): the estimates fall inside the
  // Omega of the noise-free readings.
  const Vec3 p(0.04, 0.05, 0.06);
  const double rel = 1e-3;
  Options o;
  o.noise = NoiseModel{rel, 0};
  const Measurements clean = test::idealMeasurements(kArray, p, 1.0);
  const Estimate e0 = locateHanebeck(kArray, clean, o);
  const HanebeckSet s0 = hanebeckErrorSet(kArray, clean, o, e0, 3.0);
  ASSERT_TRUE(s0.ok);
  const Eigen::Matrix3d inv = s0.Spsi.inverse();
  optics::Rng rng(test::testSeed(), 600, 0);
  const int nPairs = 25;
  int inside = 0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    // Uniform in the 25-dimensional ball of radius 3 (in units of sigma_R).
    Eigen::VectorXd x(nPairs);
    for (int i = 0; i < nPairs; ++i) {
      const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
      x(i) = std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
    }
    x *= 3.0 * std::pow(rng.uniform(), 1.0 / nPairs) / x.norm();
    Measurements m = clean;
    for (int i = 0; i < nPairs; ++i) {
      // sigma_R / R = sigma_P / (2 P) = rel / 2
      const double f = 1 + 0.5 * rel * x(i);
      m.power(i / 5, i % 5) /= f * f;
    }
    const Estimate e = locateHanebeck(kArray, m, o);
    ASSERT_EQ(e.status, Status::Ok);
    const Vec3 d = e.position - p;
    inside += d.dot(inv * d) <= 1.0;
  }
  std::cout << "inside Omega: " << 100.0 * inside / trials << " %\n";
  EXPECT_GE(inside, 0.95 * trials);
}
