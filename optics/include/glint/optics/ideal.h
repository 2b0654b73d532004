#pragma once
// The ideal forward models of ../shared/papers/000 (Section III).
//
//   eq. 1 (sum):     P = g (|p - e| + |p - r|)^-2
//   eq. 2 (product): P = g (|p - e| |p - r|)^-2
//
// p: the object's reference point, e: emitter position, r: receiver position, all in metres
// (offsets included). g is the common gain in W m^2 (sum) so that P is in W; for the product
// model g carries W m^4. With g = 1, P^(-1/2) is the range sum in metres (000, Table II).
#include "glint/optics/vec.h"

namespace glint::optics {

inline double rangeSum(const Vec3& p, const Vec3& e, const Vec3& r) { return (p - e).norm() + (p - r).norm(); }
inline double rangeProduct(const Vec3& p, const Vec3& e, const Vec3& r) {
  return (p - e).norm() * (p - r).norm();
}
inline double idealSumPower(const Vec3& p, const Vec3& e, const Vec3& r, double gain) {
  const double s = rangeSum(p, e, r);
  return gain / (s * s);
}
inline double idealProductPower(const Vec3& p, const Vec3& e, const Vec3& r, double gain) {
  const double q = rangeProduct(p, e, r);
  return gain / (q * q);
}

}  // namespace glint::optics
