// Fresnel reflectance: normal incidence, Brewster's angle, total internal reflection, and
// Snell's law of the refracted direction.
#include <gtest/gtest.h>

#include "glint/optics/fresnel.h"
#include "test_util.h"

using namespace glint;
using namespace glint::optics;

TEST(Fresnel, KnownValues) {
  EXPECT_NEAR(fresnelDielectric(1.0, 1.0, 1.5), 0.04, 1e-15);  // ((n-1)/(n+1))^2
  EXPECT_NEAR(fresnelDielectric(1.0, 1.5, 1.0), 0.04, 1e-15);
  EXPECT_EQ(fresnelDielectric(0.5, 1.0, 1.0), 0.0);
  // Brewster: tan(theta_B) = n, r_p = 0, so R = r_s^2 / 2.
  const double tb = std::atan(1.5), ci = std::cos(tb), ct = std::cos(kPi / 2 - tb);
  const double rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
  EXPECT_NEAR(fresnelDielectric(ci, 1.0, 1.5), 0.5 * rs * rs, 1e-15);
  // Total internal reflection beyond the critical angle asin(1/1.5) = 41.81 deg.
  EXPECT_EQ(fresnelDielectric(std::cos(degToRad(42.0)), 1.5, 1.0), 1.0);
  EXPECT_LT(fresnelDielectric(std::cos(degToRad(41.5)), 1.5, 1.0), 1.0);
  EXPECT_NEAR(fresnelDielectric(0.0, 1.0, 1.5), 1.0, 1e-12);  // grazing
}

TEST(Fresnel, SnellsLaw) {
  const Vec3 n(0, 0, 1);
  for (double deg : {0.0, 10.0, 35.0, 60.0, 89.0}) {
    const Vec3 d(std::sin(degToRad(deg)), 0, -std::cos(degToRad(deg)));  // downwards onto the surface
    const auto t = refractDirection(d, n, 1.0, 1.5);
    ASSERT_TRUE(t);
    EXPECT_NEAR(t->norm(), 1.0, 1e-14);
    EXPECT_NEAR(std::sqrt(1 - t->z() * t->z()) * 1.5, std::sin(degToRad(deg)), 1e-13);
    EXPECT_LT(t->z(), 0.0);
    // And back out again: the original direction.
    const auto back = refractDirection(*t, n, 1.5, 1.0);
    ASSERT_TRUE(back);
    EXPECT_NEAR((*back - d).norm(), 0.0, 1e-13);
  }
  EXPECT_FALSE(refractDirection(Vec3(std::sin(degToRad(45.0)), 0, -std::cos(degToRad(45.0))), n, 1.5, 1.0));
}
