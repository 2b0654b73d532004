// Selig's localisation in tetracyclic / pentaspherical coordinates (003), with glint's
// extension to an unknown gain and its adaptation to planar arrays.
//
// Residual (003 Section 2.4): r_i = k°^T J c°_i = rho_i^2 - |p - c_i|^2 for a point k°. With
// the sphere radius^2 rho_i^2 = u beta_i (beta_i = w_ii^2 / 4 from the self-pair readings) and
// J c°_i = (sqrt2 c_i, -kappa_i, -1), kappa_i = |c_i|^2 - u beta_i,
//     r_i = K^T a_i,  a_i = (sqrt2 c_i, -|c_i|^2, -1, beta_i),  K = (k1..k5, k6 = u k4),
// linear in the augmented K, so Phi = K^T Q K with Q = (1/n) sum a_i a_i^T, and the
// constraint K^T J~ K = 0 (J~ = J ⊕ 0) keeps the problem a generalised eigenproblem
// (Q + lambda J~) K = 0. Every real, finite eigenvector is normalised to k4 = 1 (a point),
// and the one with the smallest Phi is the solution; the gain is u = k6.
// Planar array (all c_z = 0): k3 = sqrt2 z drops out of every residual, so the Lagrange
// condition on k3 reads lambda k3 = 0: with noise the constrained optimum would put the object
// in the plane. glint therefore solves the pencil on (k1, k2, k4, k5[, k6]) with the in-plane
// part of J and recovers z from the constraint: z^2 = k5 - x^2 - y^2 (k4 = 1). On exact data
// the true K is the null vector of Q (lambda = 0) in both forms.
#include <algorithm>
#include "glint/localizer/selig.h"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <vector>

#include "glint/localizer/frame.h"
#include "glint/localizer/methods.h"

namespace glint::localizer {

namespace {
double det3(const Eigen::Matrix3d& m) { return m.determinant(); }
}  // namespace

std::optional<SeligDeterminant> seligDeterminant2D(const std::array<Vec2, 3>& c, const std::array<double, 3>& d) {
  Eigen::Matrix3d area;
  for (int i = 0; i < 3; ++i) area.row(i) << 1, c[std::size_t(i)].x(), c[std::size_t(i)].y();
  const double A = 0.5 * det3(area);
  if (std::abs(A) < 1e-14 * (c[1] - c[0]).squaredNorm()) return std::nullopt;
  double kappa[3];
  for (int i = 0; i < 3; ++i) kappa[i] = c[std::size_t(i)].squaredNorm() - d[std::size_t(i)] * d[std::size_t(i)];
  Eigen::Matrix3d m1, m2, m3, mx;
  for (int i = 0; i < 3; ++i) {
    const Vec2& ci = c[std::size_t(i)];
    m1.row(i) << 1, ci.y(), kappa[i];
    mx.row(i) << 1, ci.x(), kappa[i];
    m2.row(i) << ci.x(), 1, kappa[i];
    m3.row(i) << ci.x(), ci.y(), kappa[i];
  }
  SeligDeterminant s;
  s.position = Vec2(-det3(m1) / (4 * A), det3(mx) / (4 * A));
  s.rho2 = (det3(m1) * det3(m1) + det3(m2) * det3(m2) + 8 * A * det3(m3)) / (16 * A * A);
  s.rho2Printed = (det3(m1) * det3(m1) + det3(m2) * det3(m2) - 8 * A * det3(m3)) / (16 * A * A);
  s.rho2Direct = (s.position - c[0]).squaredNorm() - d[0] * d[0];
  return s;
}

std::optional<SeligSolution> seligPentaspherical(const std::vector<Vec3>& centres, const std::vector<double>& beta,
                                                 std::optional<double> knownU, bool planar) {
  const std::size_t n = centres.size();
  // Coordinates kept: k1, k2, [k3], k4, k5, [k6].
  std::vector<int> keep = {0, 1};
  if (!planar) keep.push_back(2);
  keep.push_back(3);
  keep.push_back(4);
  if (!knownU) keep.push_back(5);
  const auto m = Eigen::Index(keep.size());
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(m, m), J = Eigen::MatrixXd::Zero(m, m);
  Eigen::MatrixXd rows(Eigen::Index(n), m);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& c = centres[i];
    Eigen::Matrix<double, 6, 1> a;
    const double cc = knownU ? c.squaredNorm() - *knownU * beta[i] : c.squaredNorm();
    a << std::sqrt(2.0) * c.x(), std::sqrt(2.0) * c.y(), std::sqrt(2.0) * c.z(), -cc, -1.0, beta[i];
    Eigen::VectorXd ak(m);
    for (Eigen::Index k = 0; k < m; ++k) ak(k) = a(keep[std::size_t(k)]);
    Q += ak * ak.transpose() / double(n);
    rows.row(Eigen::Index(i)) = ak.transpose();
  }
  auto idx = [&](int coord) {
    for (std::size_t k = 0; k < keep.size(); ++k)
      if (keep[k] == coord) return Eigen::Index(k);
    return Eigen::Index(-1);
  };
  for (int c : {0, 1, 2})
    if (idx(c) >= 0) J(idx(c), idx(c)) = 1;
  J(idx(3), idx(4)) = J(idx(4), idx(3)) = -1;

  // (Q + lambda J) K = 0  <=>  Q K = mu J K with mu = -lambda. Non-finite readings make Q
  // non-finite and the solver fail (found by fuzz_localizers): no solution then.
  if (!Q.allFinite()) return std::nullopt;
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges(Q, J);
  if (ges.info() != Eigen::Success) return std::nullopt;
  std::optional<SeligSolution> best;
  const auto& alphas = ges.alphas();
  const auto& betas = ges.betas();
  const Eigen::MatrixXcd V = ges.eigenvectors();
  const double qscale = Q.norm();
  auto consider = [&](const Eigen::VectorXd& K) {
    const double k4 = K(idx(3));
    if (!(std::abs(k4) > 1e-300)) return;
    const Eigen::VectorXd Kn = K / k4;
    const double phi = Kn.dot(Q * Kn);
    const double x = Kn(idx(0)) / std::sqrt(2.0), y = Kn(idx(1)) / std::sqrt(2.0);
    double z;
    if (planar) {
      const double z2 = Kn(idx(4)) - x * x - y * y;
      if (z2 < -1e-9 * std::max(1.0, std::abs(Kn(idx(4))))) return;
      z = std::sqrt(std::max(0.0, z2));
    } else {
      z = Kn(idx(2)) / std::sqrt(2.0);
    }
    const double u = knownU ? *knownU : Kn(idx(5));
    if (!(u > 0) || !std::isfinite(phi)) return;
    if (!best || phi < best->phi) best = SeligSolution{Vec3(x, y, z), u, phi};
  };
  for (Eigen::Index k = 0; k < m; ++k) {
    if (std::abs(betas(k)) < 1e-14 * std::max(1.0, std::abs(alphas(k).real()))) continue;  // infinite eigenvalue
    const auto ev = alphas(k) / betas(k);
    if (std::abs(ev.imag()) > 1e-9 * std::max(1.0, std::abs(ev.real())) * std::max(1.0, qscale)) continue;
    const Eigen::VectorXcd v = V.col(k);
    // Rotate the complex eigenvector to be real (it is, up to a phase, for a real eigenvalue).
    Eigen::Index big;
    v.cwiseAbs().maxCoeff(&big);
    const Eigen::VectorXd vr = (v * std::conj(v(big)) / std::abs(v(big))).real();
    consider(vr);
  }
  // The null vector of Q (lambda = 0) is an eigenvector of the pencil; take it directly too,
  // from the SVD of the rows (better conditioned than Q = A^T A / n), since the QZ iteration
  // can return it with a tiny imaginary part.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(rows, Eigen::ComputeFullV);
  consider(svd.matrixV().col(m - 1));
  return best;
}

Estimate locateSelig(const Array& a, const Measurements& m, const Options& o) {
  const PlaneFrame frame = PlaneFrame::of(a);
  if (frame.collinear) return Estimate::fail(Status::Degenerate, "the sensors are collinear");
  const PairW w = PairW::of(m, o.noise);
  std::vector<Vec3> centres;
  std::vector<double> beta;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double wi = w.directed(Eigen::Index(i), Eigen::Index(i));
    if (!std::isfinite(wi)) continue;
    Vec3 c = frame.toLocal(a.sensor(i));
    if (frame.planar) c.z() = 0;
    centres.push_back(c);
    beta.push_back(wi * wi / 4);
  }
  const bool known = o.gain.has_value();
  const std::size_t need = (known ? 3 : 4) + (frame.planar ? 0 : 1);
  if (centres.size() < need) return Estimate::fail(Status::Insufficient, "selig needs " + std::to_string(need) + " usable self-pair readings");
  // The pentaspherical coordinates mix lengths, squared lengths and ones: the centres are
  // taken in units of L, the power of two nearest their RMS distance from the frame's origin
  // (exact), so that the eigenproblem and its tolerances do not depend on the array's size
  // (range^2 = u beta then holds with u / L^2).
  double rms = 0;
  for (const Vec3& c : centres) rms += c.squaredNorm();
  rms = std::sqrt(rms / double(centres.size()));
  const double L = rms > 0 && std::isfinite(rms) ? std::exp2(std::round(std::log2(rms))) : 1.0;
  for (Vec3& c : centres) c /= L;
  // range^2 = u beta: beta is rescaled to order one (u by the inverse factor) so that the
  // eigenproblem does not depend on the unit of the powers.
  std::vector<double> sorted = beta;
  std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
  const double k = sorted[sorted.size() / 2] > 0 ? sorted[sorted.size() / 2] : 1.0;
  for (double& b : beta) b /= k;
  std::optional<double> gain;
  if (o.gain) gain = *o.gain * k / (L * L);
  const auto s = seligPentaspherical(centres, beta, gain, frame.planar);
  if (!s) return Estimate::fail(Status::Inadmissible, "no real generalised eigenvector gives a point with a positive gain");
  Estimate e;
  e.status = Status::Ok;
  e.position = frame.toWorld(L * s->position);
  e.scale = known ? *o.gain : s->u * (L * L) / k;  // the known gain as given (u carries it scaled)
  e.residual = std::sqrt(std::max(0.0, s->phi)) * (L * L);  // m^2: phi is in units of L^4
  if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
  return e;
}

}  // namespace glint::localizer
