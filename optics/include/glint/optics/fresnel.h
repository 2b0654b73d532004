#pragma once
// Fresnel reflectance of a dielectric interface for unpolarised light, and refraction.
//   r_s = (n_i cos_i - n_t cos_t) / (n_i cos_i + n_t cos_t),
//   r_p = (n_t cos_i - n_i cos_t) / (n_t cos_i + n_i cos_t),   R = (r_s^2 + r_p^2) / 2,
// with Snell's law n_i sin_i = n_t sin_t; R = 1 beyond the critical angle (total internal
// reflection). Transmission T = 1 - R (no absorption).
#include <algorithm>
#include <cmath>
#include <optional>

#include "glint/optics/vec.h"

namespace glint::optics {

inline double fresnelDielectric(double cosI, double nI, double nT) {
  cosI = std::clamp(std::abs(cosI), 0.0, 1.0);
  const double sinT2 = (nI / nT) * (nI / nT) * (1.0 - cosI * cosI);
  if (sinT2 >= 1.0) return 1.0;
  const double cosT = std::sqrt(1.0 - sinT2);
  const double rs = (nI * cosI - nT * cosT) / (nI * cosI + nT * cosT);
  const double rp = (nT * cosI - nI * cosT) / (nT * cosI + nI * cosT);
  return 0.5 * (rs * rs + rp * rp);
}

// Refraction of the propagation direction d (unit, travelling towards the surface) through a
// surface with unit normal n (either side), from index nI into nT; nullopt on total internal
// reflection.
inline std::optional<Vec3> refractDirection(const Vec3& d, Vec3 n, double nI, double nT) {
  if (d.dot(n) > 0) n = -n;  // n opposes d
  const double eta = nI / nT, cosI = -d.dot(n);
  const double sinT2 = eta * eta * (1.0 - cosI * cosI);
  if (sinT2 >= 1.0) return std::nullopt;
  return Vec3(eta * d + (eta * cosI - std::sqrt(1.0 - sinT2)) * n);
}

}  // namespace glint::optics
