#pragma once
// The Cramer-Rao bound of the position for Gaussian noise on the powers.
//
// Readings P_er ~ N(g f_er(p), sigma_er^2) for every pair the array measures (Array::measures;
// for co-located sensors every ordered pair, self pairs included),
// f from 000 eq. 1 or eq. 2, sigma = rel * P or abs. The Fisher matrix of (p, log g) is
// F = J^T diag(sigma^-2) J; with an unknown gain the bound on p is the position block of
// F^-1, i.e. the inverse of the Schur complement F_pp - F_pg F_gg^-1 F_gp; with a known gain
// it is F_pp^-1. GDOP is the geometric dilution of precision of the range sums:
// sqrt(trace((G^T G)^-1)), G the Jacobian of the measured pairs' range sums with respect to p (unit
// noise on each range sum, dimensionless): it does not depend on the gain and is given
// whenever G is invertible, the CRLB whenever the Fisher matrix is (the rank test of
// identifiability.h on its square-root form J / sigma).
#include <functional>
#include <optional>
#include <string>

#include "glint/localizer/calibrated.h"
#include "glint/localizer/types.h"

namespace glint::localizer {

struct Crlb {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // m^2
  double sqrtTrace = 0.0;                          // m
  double gdop = 0.0;                               // NaN when G is singular
  bool ok = false;                                 // false when F is singular
  std::string note;                                // why the CRLB (or GDOP) is missing
};

Crlb cramerRao(const Array& a, const Vec3& p, ForwardModel model, double gain, const NoiseModel& noise, bool gainUnknown);

// A reading's standard error (W) at its mean power P (W), for the receiver of index r: a
// sensor's own reading model (shot and read noise grow with the light and the ambient, per
// receiver), where NoiseModel's rel and abs are one law for every pair.
using SigmaOfReading = std::function<double(std::size_t r, double power)>;
Crlb cramerRao(const Array& a, const Vec3& p, ForwardModel model, double gain, const SigmaOfReading& sigma, bool gainUnknown);

// The same bound against a calibrated model (calibrated.h) instead of eq. 1 or 2: the mean
// readings are the model's powers P_er = g exp(L_er(p)) over the pairs it can use and the
// array measures, at the calibration's level g = 1, so dP/dp = P grad L and dP/d(log g) = P.
// The model is known inside its box only: outside it (beyond 1e-9 of its diagonal) there is
// no bound (GDOP, the geometry's, is still given), and the note says so. GDOP is the range
// sums' over the pairs the model can use, as above.
Crlb cramerRaoCalibrated(const CalibratedModel& m, const Array& a, const Vec3& p, const SigmaOfReading& sigma, bool gainUnknown);

}  // namespace glint::localizer
