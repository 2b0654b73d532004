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

// sin x and cos x for |x| <= pi/4 (a little beyond is as good): the Taylor polynomials through
// x^17 and x^18, whose first omitted terms are below 1e-19, so the values are within about an
// ulp of the correctly rounded ones, with no argument reduction and no call.
struct SinCos {
  double sin, cos;
};
[[gnu::always_inline]] inline SinCos sinCosQuarterPi(double x) {
  // Estrin's scheme (pairs, then powers z^2, z^4 of z = x^2): a short chain of dependent steps.
  const double z = x * x, z2 = z * z, z4 = z2 * z2;
  const double s = (-1.0 / 6.0 + z * (1.0 / 120.0)) + z2 * (-1.0 / 5040.0 + z * (1.0 / 362880.0)) +
                   z4 * ((-1.0 / 39916800.0 + z * (1.0 / 6227020800.0)) +
                         z2 * (-1.0 / 1307674368000.0 + z * (1.0 / 355687428096000.0)));
  const double q = (1.0 / 24.0 - z * (1.0 / 720.0)) + z2 * (1.0 / 40320.0 - z * (1.0 / 3628800.0)) +
                   z4 * ((1.0 / 479001600.0 - z * (1.0 / 87178291200.0)) +
                         z2 * (1.0 / 20922789888000.0 - z * (1.0 / 6402373705728000.0)));
  // cos x = (1 - z/2) + z^2 q, the rounding of 1 - z/2 carried into the small part (fdlibm's
  // __kernel_cos does the same).
  const double hz = 0.5 * z, w = 1.0 - hz;
  return {x + x * (z * s), w + (((1.0 - w) - hz) + z2 * q)};
}

// sin and cos of 2 pi u for 0 <= u < 2^29: the nearest quarter turn q is taken out exactly
// (4u - q is exact), the rest, |4u - q| <= 1/2, is at most pi/4 (sinCosQuarterPi).
[[gnu::always_inline]] inline SinCos sinCosTurns(double u) {
  const double x = 4.0 * u;
  const int q = int(x + 0.5);
  const SinCos a = sinCosQuarterPi((x - double(q)) * (kPi / 2.0));
  switch (q & 3) {
    case 0: return a;
    case 1: return {a.cos, -a.sin};
    case 2: return {-a.sin, -a.cos};
    default: return {-a.cos, a.sin};
  }
}

// Concentric map of the unit square onto the unit disc (Shirley & Chiu 1997);
// uniform density 1/pi on the disc.
[[gnu::always_inline]] inline Vec2 sampleUniformDiscConcentric(double u1, double u2) {
  const double a = 2.0 * u1 - 1.0, b = 2.0 * u2 - 1.0;
  if (a == 0.0 && b == 0.0) return Vec2(0, 0);
  if (std::abs(a) > std::abs(b)) {
    const SinCos t = sinCosQuarterPi((kPi / 4.0) * (b / a));  // phi = (pi/4)(b/a)
    return Vec2(a * t.cos, a * t.sin);
  }
  const SinCos t = sinCosQuarterPi((kPi / 4.0) * (a / b));  // phi = pi/2 - (pi/4)(a/b)
  return Vec2(b * t.sin, b * t.cos);
}

// Direction with the given cosine to +z and azimuth phi.
inline Vec3 sphericalDirection(double cosTheta, double phi) {
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  return Vec3(sinTheta * std::cos(phi), sinTheta * std::sin(phi), cosTheta);
}
// The same with azimuth 2 pi u, 0 <= u <= 1 (sinCosTurns: no call to sin or cos).
[[gnu::always_inline]] inline Vec3 sphericalDirectionTurns(double cosTheta, double u) {
  const double sinTheta = std::sqrt(std::max(0.0, 1.0 - cosTheta * cosTheta));
  const SinCos a = sinCosTurns(u);
  return Vec3(sinTheta * a.cos, sinTheta * a.sin, cosTheta);
}

// Cosine-weighted hemisphere about +z, pdf = cos(theta)/pi.
inline Vec3 sampleCosineHemisphere(double u1, double u2) {
  const Vec2 d = sampleUniformDiscConcentric(u1, u2);
  const double z = std::sqrt(std::max(0.0, 1.0 - d.squaredNorm()));
  return Vec3(d.x(), d.y(), z);
}

// Uniform over the cone of directions within angle acos(cosMax) of +z,
// pdf = 1 / (2 pi (1 - cosMax)).
[[gnu::always_inline]] inline Vec3 sampleUniformCone(double u1, double u2, double cosMax) {
  const double cosTheta = 1.0 - u1 * (1.0 - cosMax);
  return sphericalDirectionTurns(cosTheta, u2);
}
inline double uniformConePdf(double cosMax) { return 1.0 / (2.0 * kPi * (1.0 - cosMax)); }

// Power-cosine lobe cos^k(alpha) about +z over the hemisphere, pdf = (k+1)/(2 pi) cos^k.
inline Vec3 samplePowerCosine(double u1, double u2, double k) {
  const double cosTheta = k == 1.0 ? std::sqrt(u1) : std::pow(u1, 1.0 / (k + 1.0));
  return sphericalDirectionTurns(cosTheta, u2);
}
inline double powerCosinePdf(double cosTheta, double k) {
  return cosTheta > 0.0 ? (k + 1.0) / (2.0 * kPi) * cosPower(cosTheta, k) : 0.0;
}

}  // namespace glint::optics
