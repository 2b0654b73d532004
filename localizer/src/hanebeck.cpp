// Hanebeck & Schmidt's closed-form elliptic location (../shared/papers/001, eqs. 1-10),
// generalised to many emitters, adapted to a planar array, and extended to an unknown gain.
//
// 001 eq. 1 with the emitter at the origin: (R_i - r)^2 = |psi - C_i|^2, R_i the range sum
// to receiver i, r = |psi|. Expanded, it is linear in psi and r:
//     2 C_i . psi - 2 R_i r = |C_i|^2 - R_i^2                                  (eq. 2, e = 0)
// For emitter k, translate it to the origin: C = r_j - e_k, psi = p - e_k, r = r_k.
// Planar array (derivation of the adaptation): in the array's plane frame every C has
// z = 0, so the z column of H (eq. 3) vanishes and eqs. 4-7 (which use r^2 = psi^T psi)
// cannot fix z. Instead r_k stays a linear unknown and z is recovered afterwards from
// z^2 = r_k^2 - |p_xy - e_k|^2 (averaged over the emitters).
// Unknown gain: R = c w with w = P^(-1/2) and c = sqrt(g) unknown. With t_k = c r_k and
// u = c^2 the rows stay linear:
//     2 C_x x + 2 C_y y - 2 w t_k + w^2 u = |C|^2 + 2 C . e_k
// unknowns (x, y, t_1..t_K, u) — closed form. A known gain moves the u term to the right.
// Weighting (eq. 10): the row error is e = (|C|^2 - R^2 + 2 R r_k) - H psi, whose derivative
// in R is 2 (r_k - R); so W = diag(1 / (4 (R - r_k)^2 sigma_R^2)). (Eq. 10 as printed has
// (R_D + 2 r I); the recursive weights of eq. 22, w_k = (4 (r - R_k)^2 sigma_k^2)^-1, agree
// with the derivative, and so does this code.) With standard errors, a first unweighted
// solve gives r_k and c for the weights of a second, weighted solve.
#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "glint/localizer/frame.h"
#include "glint/localizer/methods.h"

namespace glint::localizer {

namespace {
struct Row {
  std::size_t emitter, receiver;
  Vec2 C, e;
  double w, sigmaW;  // sigmaW: in units of 2^kp (below)
};
}  // namespace

Estimate locateHanebeck(const Array& a, const Measurements& m, const Options& o) {
  const PlaneFrame frame = PlaneFrame::of(a);
  if (!frame.planar) return Estimate::fail(Status::Degenerate, "the array is not planar");
  if (frame.collinear) return Estimate::fail(Status::Degenerate, "the sensors are collinear");
  const PairW pw = PairW::of(m, o.noise);
  const std::size_t n = a.size();
  std::vector<Row> rows;
  std::vector<int> col(n, -1);
  int nEm = 0;
  // The weights are relative (normalised to the largest): the sigmas in units of 2^kp, and
  // below, the range sums' sigmas in units of 2^ks.
  const int kp = exponentOfLargest(std::span<const double>(pw.sigmaPower.data(), std::size_t(pw.sigmaPower.size())));
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j) {
      const double wv = pw.directed(Eigen::Index(k), Eigen::Index(j));
      if (!std::isfinite(wv)) continue;
      if (col[k] < 0) col[k] = nEm++;
      const Vec2 ek = frame.toLocal(a.emitters[k]).head<2>(), rj = frame.toLocal(a.receivers[j]).head<2>();
      const double sp = pw.sigmaPower(Eigen::Index(k), Eigen::Index(j));
      const double p = m.power(Eigen::Index(k), Eigen::Index(j));
      rows.push_back({k, j, rj - ek, ek, wv, std::isfinite(sp) ? 0.5 * std::ldexp(sp, -kp) * std::pow(p, -1.5) : std::nan("")});
    }
  const bool known = o.gain.has_value();
  if (!known && nEm < 4)
    return Estimate::fail(Status::Insufficient, "an unknown gain needs usable readings of four or more emitters (" + std::to_string(nEm) +
                                                    (nEm == 1 ? " has any)" : " have any)"));
  const int cols = 2 + nEm + (known ? 0 : 1);
  if (int(rows.size()) < cols) return Estimate::fail(Status::Insufficient, "too few usable pairs for hanebeck");
  const double uKnown = known ? *o.gain : 0.0;

  auto solve = [&](const Eigen::VectorXd& weights) -> std::optional<Eigen::VectorXd> {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(Eigen::Index(rows.size()), cols);
    Eigen::VectorXd b(Eigen::Index(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      const auto ri = Eigen::Index(i);
      const double sw = std::sqrt(weights(ri));
      A(ri, 0) = 2 * r.C.x() * sw;
      A(ri, 1) = 2 * r.C.y() * sw;
      A(ri, 2 + col[r.emitter]) = -2 * r.w * sw;
      b(ri) = (r.C.squaredNorm() + 2 * r.C.dot(r.e)) * sw;
      if (known) b(ri) -= r.w * r.w * uKnown * sw;
      else A(ri, cols - 1) = r.w * r.w * sw;
    }
    // Columns equilibrated first: the gain column scales with 1/P, so the rank test must not
    // depend on the unit of the powers.
    const Eigen::VectorXd scale = A.colwise().norm().cwiseMax(1e-300).cwiseInverse().transpose();
    A = A * scale.asDiagonal();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
    qr.setThreshold(1e-10);
    if (qr.rank() < cols) return std::nullopt;
    return Eigen::VectorXd(scale.asDiagonal() * qr.solve(b));
  };

  Eigen::VectorXd wts = Eigen::VectorXd::Ones(Eigen::Index(rows.size()));
  auto x = solve(wts);
  if (!x) return Estimate::fail(Status::Degenerate, "the hanebeck system is rank deficient");
  bool haveSigma = true;
  for (const auto& r : rows) haveSigma = haveSigma && std::isfinite(r.sigmaW) && r.sigmaW > 0;
  auto uOf = [&](const Eigen::VectorXd& v) { return known ? uKnown : v(cols - 1); };
  if (haveSigma && uOf(*x) > 0) {
    const double c = std::sqrt(uOf(*x));
    std::vector<double> sigmaW;
    for (const auto& r : rows) sigmaW.push_back(r.sigmaW);
    const int ks = exponentOfLargest(sigmaW);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      const double rk = (*x)(2 + col[r.emitter]) / c, R = c * r.w, sR = c * std::ldexp(r.sigmaW, -ks);
      const double d = std::max(std::abs(R - rk), 1e-12 * a.diameter());
      wts(Eigen::Index(i)) = 1.0 / (4 * d * d * sR * sR);
    }
    wts /= wts.maxCoeff();
    if (auto x2 = solve(wts)) x = x2;
  }
  const double u = uOf(*x);
  if (!(u > 0)) return Estimate::fail(Status::Inadmissible, "the estimated gain is not positive");
  const double c = std::sqrt(u);
  const Vec2 pxy((*x)(0), (*x)(1));
  double z2 = 0;
  int cnt = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (col[k] < 0) continue;
    const double rk = (*x)(2 + col[k]) / c;
    z2 += rk * rk - (pxy - frame.toLocal(a.emitters[k]).head<2>()).squaredNorm();
    ++cnt;
  }
  z2 /= cnt;
  if (z2 < -1e-9 * a.diameter() * a.diameter()) {
    return Estimate::fail(Status::Inadmissible, "the range sums do not meet above the plane (z^2 < 0)");
  }
  const Vec3 local(pxy.x(), pxy.y(), std::sqrt(std::max(0.0, z2)));
  Estimate e;
  e.status = Status::Ok;
  e.position = frame.toWorld(local);
  e.scale = u;
  double rss = 0;
  for (const auto& r : rows) {
    const double sHat = (e.position - a.emitters[r.emitter]).norm() + (e.position - a.receivers[r.receiver]).norm();
    rss += (sHat - c * r.w) * (sHat - c * r.w);
  }
  e.residual = std::sqrt(rss / static_cast<double>(rows.size()));
  // Extreme readings or gains (a denormal known gain, found by fuzz_localizers) can overflow.
  if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
  return e;
}

}  // namespace glint::localizer
