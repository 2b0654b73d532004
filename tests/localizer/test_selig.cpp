// Selig (003): the 2-D determinant solution and the common perpendicular circle, and the
// pentaspherical generalised eigenproblem in 3-D and planar form.
#include <gtest/gtest.h>

#include "common.h"
#include "glint/localizer/selig.h"

using namespace glint;
using namespace glint::localizer;

TEST(Selig, DeterminantSolution2D) {
  const std::array<Vec2, 3> c = {Vec2(0, 0), Vec2(4, 0.5), Vec2(1, 3)};
  const Vec2 p(1.7, 1.1);
  std::array<double, 3> d;
  for (int i = 0; i < 3; ++i) d[std::size_t(i)] = (p - c[std::size_t(i)]).norm();
  const auto s = seligDeterminant2D(c, d);
  ASSERT_TRUE(s);
  EXPECT_LT((s->position - p).norm(), 1e-12);
  EXPECT_NEAR(s->rho2Direct, 0.0, 1e-12);
  // Inconsistent distances: the common perpendicular circle has a non-zero radius^2; the
  // determinant formula (with the sign of its last term corrected, selig.h) agrees with the
  // direct |p - c1|^2 - d1^2.
  for (double e : {0.05, -0.1, 0.3}) {
    auto dn = d;
    dn[1] += e;
    const auto t = seligDeterminant2D(c, dn);
    ASSERT_TRUE(t);
    EXPECT_GT(std::abs(t->rho2Direct), 1e-4);
    EXPECT_NEAR(t->rho2, t->rho2Direct, 1e-9 * std::max(1.0, std::abs(t->rho2Direct))) << "e = " << e;
    // The formula as printed (with -8 A det3) does not give the radius.
    EXPECT_GT(std::abs(t->rho2Printed - t->rho2Direct), 1.0) << "printed formula, e = " << e;
    // The solution circle is perpendicular to all three beacon circles.
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(t->rho2Direct + dn[std::size_t(i)] * dn[std::size_t(i)], (t->position - c[std::size_t(i)]).squaredNorm(), 1e-9);
  }
  EXPECT_FALSE(seligDeterminant2D({Vec2(0, 0), Vec2(1, 1), Vec2(2, 2)}, {1, 1, 1}));
}

TEST(Selig, PentasphericalNonPlanarArray) {
  // A 3-D array (not planar): the constrained generalised eigenproblem in full.
  const std::vector<Vec3> c = {{0, 0, 0}, {0.1, 0, 0.02}, {0, 0.1, -0.01}, {0.1, 0.1, 0.03}, {0.05, -0.04, 0.05}};
  const Vec3 p(0.04, 0.06, 0.08);
  const double u = 2.5;  // rho_i^2 = u beta_i
  std::vector<double> beta;
  for (const auto& ci : c) beta.push_back((p - ci).squaredNorm() / u);
  const auto unknown = seligPentaspherical(c, beta, std::nullopt, false);
  ASSERT_TRUE(unknown);
  EXPECT_LT((unknown->position - p).norm(), 1e-9);
  EXPECT_NEAR(unknown->u, u, 1e-8);
  const auto known = seligPentaspherical(c, beta, u, false);
  ASSERT_TRUE(known);
  EXPECT_LT((known->position - p).norm(), 1e-9);
}

TEST(Selig, NoisyPlanarEstimateStaysClose) {
  // With noise the planar form still lands near the truth (it is not the optimum; ml is).
  const Array a = test::colocated({{0.0, 0.0, 0}, {0.08, 0.01, 0}, {0.1, 0.07, 0}, {0.05, 0.11, 0}, {-0.01, 0.07, 0}});
  const Vec3 p(0.04, 0.05, 0.05);
  optics::Rng rng(test::testSeed(), 500, 0);
  double sse = 0;
  for (int t = 0; t < 200; ++t) {
    Measurements m = test::idealMeasurements(a, p, 1.0);
    for (Eigen::Index e = 0; e < 5; ++e)
      for (Eigen::Index r = 0; r < 5; ++r) m.power(e, r) *= 1 + 1e-3 * (2 * rng.uniform() - 1);
    const Estimate est = locateSelig(a, m, Options{});
    ASSERT_EQ(est.status, Status::Ok) << est.note;
    sse += (est.position - p).squaredNorm();
  }
  const double rms = std::sqrt(sse / 200);
  std::cout << "selig RMS error at 0.1 % uniform noise: " << rms << " m\n";
  EXPECT_LT(rms, 0.01);
}
