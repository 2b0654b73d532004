#pragma once
// Hanebeck & Schmidt's estimator exactly as the paper sets it up (../shared/papers/001,
// Sections 2-3): one signal source at the origin, N receivers C_i spanning d dimensions
// (d = 2 or 3; the columns of H), range sums R_i with errors bounded by the ellipsoid
// Sigma^T S^-1 Sigma <= 1 (eq. 9).
//
// Point reflector (eqs. 2-7, 10-16): e = Delta + 2 r R - H psi, Delta_i = |C_i|^2 - R_i^2,
// H = 2 [C_i^T]; psi = alpha + 2 r beta with alpha = G Delta, beta = G R,
// G = (H^T W H)^-1 H^T W; r from (4 beta^T beta - 1) r^2 + 4 alpha^T beta r + alpha^T alpha = 0.
// Error propagation, derived here to first order (the derivation fixes two printed factors):
//     delta e = 2 {I - R gamma^T G} (r I - R_D) Sigma,   gamma = 2 (2 psi^T beta - r)^-1 psi (eq. 13),
// so D = 2 {I - R gamma^T G} (r I - R_D) and E = D S D^T (eq. 11 prints (R_D + 2 r I) for the
// factor (r I - R_D); eq. 10 likewise; the recursive weights of eq. 22,
// w_k = (4 (r - R_k)^2 sigma_k^2)^-1, agree with the derivation). The weighted estimator:
// W0 = (R_D S R_D)^-1 for alpha, beta and r; then W = {4 (r I - R_D) S (r I - R_D)}^-1 (eq. 10)
// and again r; then psi from e with E^-1, E from the estimates. Omega (eq. 14-16):
// S_psi = d_point (H^T E^-1 H)^-1, d_point = 1 - e^T E^-1 e.
//
// Plane reflector (eqs. 17-19): R_i^2 = |C_i - 2 psi|^2; e = Delta + 4 r^2 1 - H psi with
// H = 4 [C_i^T]; psi = alpha + 4 s beta (s = r^2, beta = G 1), s from
// 16 beta^T beta s^2 + (8 alpha^T beta - 1) s + alpha^T alpha = 0, and by the same first-order
// argument D = -2 {I + 8 (1 - 8 psi^T beta)^-1 1 psi^T G} R_D.
//
// Hypothesis test (Section 2.2): point if 0 < d_point <= 1, plane if 0 < d_plane <= 1;
// both: undecided; neither: rejected.
//
// Recursive form (eqs. 20-25): with eta = (1 - gamma^T beta)^-1 gamma and the transformed rows
// h*_k = 2 C_k + R_k eta, Delta*_k = Delta_k + R_k eta^T alpha, R*_k = R_k + R_k eta^T beta, the
// E^-1-weighted problem becomes a diagonal one with weights w_k, solved by weighted recursive
// least squares on alpha and beta. Eq. 22 prints the gain denominator h*^T P h* + w_k; the
// weighted RLS needs h*^T P h* + 1/w_k, which is what this code uses. The recursion starts
// exactly from the first d rows (not from P0 = eps I), so that it reproduces the batch result;
// d_point is accumulated from the transformed rows (eq. 24-25 with starred quantities), which
// equals the batch 1 - e^T E^-1 e.
#include <Eigen/Core>
#include <string>

namespace glint::localizer {

struct HanebeckClassicResult {
  bool ok = false;
  Eigen::VectorXd psi;   // d
  double r = 0;          // |psi|
  Eigen::MatrixXd Spsi;  // d x d, the ellipsoid Omega (eq. 15)
  double d = 0;          // d_point or d_plane (eq. 16)
  double rWeights = 0;   // the r that built the weights W of eq. 10 (the first-stage estimate)
  std::string note;
};

// C: N x d receiver positions; R: N range sums; S: N x N error bound (positive definite).
// weighted = false: W = I throughout (the "unweighted" estimate of Section 4).
HanebeckClassicResult hanebeckPoint(const Eigen::MatrixXd& C, const Eigen::VectorXd& R, const Eigen::MatrixXd& S,
                                    bool weighted);
HanebeckClassicResult hanebeckPlane(const Eigen::MatrixXd& C, const Eigen::VectorXd& R, const Eigen::MatrixXd& S,
                                    bool weighted);
// Recursive form of the weighted point estimator, S diagonal (sigma_k^2 = S_kk); the weights
// and the eta transformation use the batch estimate's r and psi as the paper's "true" values.
HanebeckClassicResult hanebeckPointRecursive(const Eigen::MatrixXd& C, const Eigen::VectorXd& R, const Eigen::MatrixXd& S);

// "point", "plane", "undecided" or "rejected".
std::string hanebeckHypothesis(double dPoint, double dPlane);

}  // namespace glint::localizer
