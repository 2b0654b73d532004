#pragma once
// The set-theoretic side of 001 (eqs. 14-19) for glint's many-emitter, planar, unknown-gain
// Hanebeck estimator (methods.h: locateHanebeck).
//
// Error bound: the range sums R_er = c w_er have errors bounded by the ellipsoid
// Sigma^T S^-1 Sigma <= 1 with S = K^2 diag(sigma_R^2), sigma_R = c sigma_w from each reading's
// standard error (or the noise model), K = `boundSigmas` (eq. 9).
// Omega (eq. 14-15): the estimator is linearised about the measurements (central differences
// of the whole closed form, so every step of it is included), p = p^ + J_est Sigma, and the
// image of the error ellipsoid is S_psi = d_point J_est S J_est^T.
// d_point (eq. 16): 1 - r^T S^-1 r with r = R - R^(p^) the range-sum misfit at the estimate.
// Plane reflector (eqs. 17-19 generalised): a mirror plane n.x = d gives range sums
// |r_j - M(e_k)|, M the reflection in the plane; n, d and c are fitted by Levenberg-Marquardt
// and d_plane = 1 - r_plane^T S^-1 r_plane. The hypothesis (Section 2.2): point if
// 0 < d_point <= 1, plane if 0 < d_plane <= 1, undecided if both, rejected if neither.
#include <string>

#include "glint/localizer/types.h"

namespace glint::localizer {

struct HanebeckSet {
  bool ok = false;  // Omega is available (the point estimate exists and is differentiable)
  Eigen::Matrix3d Spsi = Eigen::Matrix3d::Zero();  // m^2
  double dPoint = 0, dPlane = 0;
  std::string hypothesis = "rejected";
  std::string note;
};

// `point` is locateHanebeck's estimate for the same input; when it is not ok, d_point = -inf
// and the plane fit starts from maximum likelihood's estimate.
HanebeckSet hanebeckErrorSet(const Array& a, const Measurements& m, const Options& o, const Estimate& point,
                             double boundSigmas = 3.0);

}  // namespace glint::localizer
