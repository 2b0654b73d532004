#pragma once
// Warping functions from [0,1)^2 to domains, with their densities (pbrt-v4 sampling.h).
#include <algorithm>
#include <cmath>

#include "glint/optics/vec.h"

namespace glint::optics {

// x^y for the cosine powers of emitters, receivers and lobes (x >= 0), with the exponents
// that nearly every scene uses done without pow: y = 1 gives x and y = 0 gives 1, exactly
// std::pow's values (IEEE 754: pow(x, 1) = x, pow(x, 0) = 1). Any other y: std::pow (not
// x * x for y = 2: glibc's pow differs from the correctly rounded square by an ulp at times,
// and outputs keep their bytes).
inline double cosPower(double x, double y) {
  if (y == 1.0) return x;
  if (y == 0.0) return 1.0;
  return std::pow(x, y);
}

// Concentric map of the unit square onto the unit disc (Shirley & Chiu 1997);
// uniform density 1/pi on the disc.
inline Vec2 sampleUniformDiscConcentric(double u1, double u2) {
  const double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
  if (a == 0.0 && b == 0.0) return Vec2(0, 0);
  double r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = (kPi / 4.0) * (b / a);
  } else {
    r = b;
    phi = kPi / 2.0 - (kPi / 4.0) * (a / b);
  }
  return Vec2(r * std::cos(phi), r * std::sin(phi));
}

// Direction with the given cosine to +z and azimuth phi.
inline Vec3 sphericalDirection(double cosTheta, double phi) {
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  return Vec3(sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta);
}

// Cosine-weighted hemisphere about +z, pdf = cos(theta)/pi.
inline Vec3 sampleCosineHemisphere(double u1, double u2) {
  const Vec2 d = sampleUniformDiscConcentric(u1, u2);
  const double z = std::sqrt(std::max(0.0, 1.0 - d.squaredNorm()));
  return Vec3(d.x(), d.y(), z);
}

// Uniform over the cone of directions within angle acos(cosMax) of +z,
// pdf = 1 / (2 pi (1 - cosMax)).
inline Vec3 sampleUniformCone(double u1, double u2, double cosMax) {
  const double cosTheta = 1.0 - u1 * (1.0 - cosMax);
  return sphericalDirection(cosTheta, 2.0 * kPi * u2);
}
inline double uniformConePdf(double cosMax) { return 1.0 / (2.0 * kPi * (1.0 - cosMax)); }

// Power-cosine lobe cos^k(alpha) about +z over the hemisphere, pdf = (k+1)/(2 pi) cos^k.
inline Vec3 samplePowerCosine(double u1, double u2, double k) {
  const double cosTheta = k == 1.0 ? std::sqrt(u1) : std::pow(u1, 1.0 / (k + 1.0));
  return sphericalDirection(cosTheta, 2.0 * kPi * u2);
}
inline double powerCosinePdf(double cosTheta, double k) {
  return cosTheta > 0.0 ? (k + 1.0) / (2.0 * kPi) * cosPower(cosTheta, k) : 0.0;
}

}  // namespace glint::optics
