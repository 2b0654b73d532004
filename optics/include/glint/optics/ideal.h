#pragma once
// The ideal forward models of ../shared/papers/000 (Section III), written once: the
// simulator (ideal-sum, ideal-product), the localisers, the CRLB and the gap study all call
// these.
//
//   eq. 1 (sum):     P = g (|p - e| + |p - r|)^-2
//   eq. 2 (product): P = g (|p - e| |p - r|)^-2
//
// p: the object's reference point, e: emitter position, r: receiver position, all in metres
// (offsets included). g is the common gain in W m^2 (sum) so that P is in W; for the product
// model g carries W m^4. With g = 1, P^(-1/2) is the range sum in metres (000, Table II).
#include <optional>
#include <string_view>

#include "glint/optics/vec.h"

namespace glint::optics {

// Which ideal law a study assumes or a simulation uses.
enum class IdealModel { Sum, Product };
// "sum" (eq. 1) and "product" (eq. 2).
const char* idealModelName(IdealModel m);
std::optional<IdealModel> parseIdealModel(std::string_view name);

inline double rangeSum(const Vec3& p, const Vec3& e, const Vec3& r) { return (p - e).norm() + (p - r).norm(); }
inline double rangeProduct(const Vec3& p, const Vec3& e, const Vec3& r) {
  return (p - e).norm() * (p - r).norm();
}

// g s^-2 (eq. 1) or g q^-2 (eq. 2), s the range sum and q the range product.
inline double idealPower(IdealModel model, const Vec3& p, const Vec3& e, const Vec3& r, double gain) {
  const double q = model == IdealModel::Sum ? rangeSum(p, e, r) : rangeProduct(p, e, r);
  return gain / (q * q);
}
inline double idealSumPower(const Vec3& p, const Vec3& e, const Vec3& r, double gain) {
  return idealPower(IdealModel::Sum, p, e, r, gain);
}
inline double idealProductPower(const Vec3& p, const Vec3& e, const Vec3& r, double gain) {
  return idealPower(IdealModel::Product, p, e, r, gain);
}

// The unit-gain model f(p) and its gradient in p (metres^-1 per metre):
//   sum:     f = s^-2,  grad f = -2 s^-3 (u_e + u_r)
//   product: f = q^-2,  grad f = -2 f ((p - e)/|p - e|^2 + (p - r)/|p - r|^2)
// with u_e, u_r the unit vectors from e and r towards p.
inline double idealPowerGradient(IdealModel model, const Vec3& p, const Vec3& e, const Vec3& r, Vec3& grad) {
  const Vec3 ve = p - e, vr = p - r;
  const double de = ve.norm(), dr = vr.norm();
  if (model == IdealModel::Sum) {
    const double s = de + dr;
    grad = -2.0 / (s * s * s) * (ve / de + vr / dr);
    return 1.0 / (s * s);
  }
  const double q = de * dr, f = 1.0 / (q * q);
  grad = -2.0 * f * (ve / (de * de) + vr / (dr * dr));
  return f;
}

}  // namespace glint::optics
