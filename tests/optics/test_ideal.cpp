// The ideal models of 000 eq. 1 and eq. 2, and 000's Table II (range sums for F5).
#include <gtest/gtest.h>

#include "glint/optics/ideal.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

TEST(Ideal, SumAndProduct) {
  const Vec3 p(0.05, 0.04, 0.03), e(0.03, 0.02, 0.0), r(0.09, 0.05, 0.0);
  const double d1 = std::sqrt(17.0) / 100, d2 = std::sqrt(26.0) / 100;
  EXPECT_TRUE(test::relNear(idealSumPower(p, e, r, 2.0), 2.0 / ((d1 + d2) * (d1 + d2)), 1e-14));
  EXPECT_TRUE(test::relNear(idealProductPower(p, e, r, 2.0), 2.0 / (d1 * d1 * d2 * d2), 1e-14));
  // Iso-power sets of eq. 1 are spheroids with foci e and r: any point with the same range
  // sum gives the same power.
  const double s = rangeSum(p, e, r);
  const Vec3 c = 0.5 * (e + r), axis = (r - e).normalized();
  const double a = 0.5 * s, f = 0.5 * (r - e).norm(), b = std::sqrt(a * a - f * f);
  const Vec3 perp = axis.cross(Vec3::UnitZ()).normalized();
  EXPECT_TRUE(test::relNear(idealSumPower(c + a * axis, e, r, 1.0), idealSumPower(p, e, r, 1.0), 1e-12));
  EXPECT_TRUE(test::relNear(idealSumPower(c + b * perp, e, r, 1.0), idealSumPower(p, e, r, 1.0), 1e-12));
}

TEST(Ideal, PaperTableII) {
  // 000 Table II: range sums for F5 = (5, 4, 3) in cm, printed to 5 significant digits.
  const Vec3 F[4] = {{3, 2, 0}, {9, 5, 0}, {6, 10, 0}, {2, 9, 0}};
  const Vec3 F5(5, 4, 3);
  const struct { int a, b; double printed; } rows[] = {{0, 1, 9.2221}, {0, 2, 10.905}, {0, 3, 10.681},
                                                       {1, 2, 11.881}, {1, 3, 11.656}, {2, 3, 13.340}};
  for (const auto& row : rows) {
    const double s = rangeSum(F5, F[row.a], F[row.b]);
    EXPECT_NEAR(s, row.printed, 0.5e-4 * std::pow(10.0, std::floor(std::log10(row.printed)))) << row.a << row.b;
  }
}
