// gammaQ and the chi-square survival function against their closed forms for 1 to 4 degrees
// of freedom (both of gammaQ's branches: x below and above a + 1) and tabled quantiles.
#include <gtest/gtest.h>

#include <cmath>

#include "glint/optics/special.h"

using glint::optics::chiSquareSurvival;
using glint::optics::gammaQ;

TEST(Special, ChiSquareSurvivalMatchesItsClosedForms) {
  const double pi = 3.14159265358979323846;
  for (double x : {1e-6, 0.01, 0.3, 1.0, 1.9, 2.1, 3.0, 5.5, 10.0, 30.0, 80.0, 200.0}) {
    const double e = std::exp(-x / 2), erfc = std::erfc(std::sqrt(x / 2));
    const double want[] = {erfc, e, erfc + std::sqrt(2 * x / pi) * e, e * (1 + x / 2)};
    for (int k = 1; k <= 4; ++k) {
      const double got = chiSquareSurvival(x, k), w = want[k - 1];
      EXPECT_NEAR(got, w, 1e-13 * std::max(w, 1e-300) + 1e-15) << "dof " << k << " x " << x;
      if (w > 1e-290) {
        EXPECT_NEAR(got / w, 1.0, 1e-12) << "dof " << k << " x " << x;
      }
    }
  }
  EXPECT_EQ(gammaQ(2.5, 0.0), 1.0);
  EXPECT_EQ(gammaQ(2.5, -1.0), 1.0);
}

TEST(Special, ChiSquareUpperQuantilesOfTheTables) {
  // The 0.1 % and 5 % points (Abramowitz and Stegun, Table 26.8), to the tables' three decimals
  // (times the density there: 3e-5 at 5 %, 3e-7 at 0.1 %).
  EXPECT_NEAR(chiSquareSurvival(10.828, 1), 1e-3, 1e-6);
  EXPECT_NEAR(chiSquareSurvival(16.266, 3), 1e-3, 1e-6);
  EXPECT_NEAR(chiSquareSurvival(29.588, 10), 1e-3, 1e-6);
  EXPECT_NEAR(chiSquareSurvival(149.449, 100), 1e-3, 1e-6);
  EXPECT_NEAR(chiSquareSurvival(3.841, 1), 0.05, 3e-5);
  EXPECT_NEAR(chiSquareSurvival(18.307, 10), 0.05, 3e-5);
}
