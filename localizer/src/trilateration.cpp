// Linearised range trilateration, ../shared/papers/002 eqs. 0.3-0.11, on the self pairs.
//
// Under the sum model a sensor's own reading gives its range: the range sum of a self pair
// is 2 d_i, so d_i = c w_ii / 2 with c = sqrt(g). In the array's plane frame (sensors at
// z = 0) eq. 0.3 reads |p_xy - s_i|^2 + z^2 = d_i^2. Subtracting the last row (eq. 0.5)
// removes |p|^2 and leaves, for i = 1..n-1,
//     2 (x_i - x_n) x + 2 (y_i - y_n) y + (w_ii^2 - w_nn^2) / 4 * u = |s_i|^2 - |s_n|^2,
// linear in (x, y, u = c^2) when the gain is unknown (the u term moves to the right-hand
// side when it is known). The pseudoinverse (eq. 0.10-0.11, via a rank-revealing QR) gives
// the least-squares solution; z >= 0 follows from the mean of d_i^2 - |p_xy - s_i|^2.
#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "glint/localizer/frame.h"
#include "glint/localizer/methods.h"

namespace glint::localizer {

namespace {

// A thread's arrays for the solve, kept from one call to the next: a batch of positions
// allocates nothing after its first (the arithmetic is that of fresh arrays).
struct Work {
  std::vector<Vec2> s;
  std::vector<double> ww;
  Eigen::MatrixXd A;
  Eigen::VectorXd b, scale, x;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr;
};

}  // namespace

Estimate locateTrilateration(const Array& a, const Measurements& m, const Options& o) {
  const PlaneFrame frame = PlaneFrame::of(a);
  if (!frame.planar) return Estimate::fail(Status::Degenerate, "the array is not planar");
  if (frame.collinear) return Estimate::fail(Status::Degenerate, "the sensors are collinear");
  // w = P^(-1/2) of each usable self pair (PairW::directed's diagonal).
  thread_local Work w;
  std::vector<Vec2>& s = w.s;
  std::vector<double>& ww = w.ww;
  s.clear(), ww.clear();
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!m.usable(i, i)) continue;
    const double wi = 1.0 / std::sqrt(m.power(Eigen::Index(i), Eigen::Index(i)));
    if (!std::isfinite(wi)) continue;
    s.push_back(frame.toLocal(a.sensor(i)).head<2>());
    ww.push_back(wi);
  }
  const bool known = o.gain.has_value();
  const std::size_t need = known ? 3 : 4;
  if (s.size() < need) {
    return Estimate::fail(Status::Insufficient, "trilateration needs " + std::to_string(need) + " usable self-pair readings");
  }
  const std::size_t n = s.size(), last = n - 1;
  const int cols = known ? 2 : 3;
  Eigen::MatrixXd& A = w.A;
  Eigen::VectorXd& b = w.b;
  A.resize(Eigen::Index(n - 1), cols);
  b.resize(Eigen::Index(n - 1));
  const double uKnown = known ? *o.gain : 0.0;
  for (std::size_t i = 0; i < last; ++i) {
    const auto r = Eigen::Index(i);
    A(r, 0) = 2 * (s[i].x() - s[last].x());
    A(r, 1) = 2 * (s[i].y() - s[last].y());
    const double k = (ww[i] * ww[i] - ww[last] * ww[last]) / 4;
    b(r) = s[i].squaredNorm() - s[last].squaredNorm();
    if (known) b(r) -= k * uKnown;
    else A(r, 2) = k;
  }
  // Columns equilibrated first: the gain column scales with 1/P, so the rank test must not
  // depend on the unit of the powers.
  Eigen::VectorXd& scale = w.scale;
  scale = A.colwise().norm().cwiseMax(1e-300).cwiseInverse().transpose();
  A = A * scale.asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr = w.qr;
  qr.compute(A);
  qr.setThreshold(1e-10);
  if (qr.rank() < cols) return Estimate::fail(Status::Degenerate, "the trilateration system is rank deficient");
  Eigen::VectorXd& x = w.x;
  x = scale.asDiagonal() * qr.solve(b);
  const double u = known ? uKnown : x(2);
  if (!(u > 0)) return Estimate::fail(Status::Inadmissible, "the estimated gain is not positive");
  const Vec2 pxy(x(0), x(1));
  double z2 = 0;
  for (std::size_t i = 0; i < n; ++i) z2 += u * ww[i] * ww[i] / 4 - (pxy - s[i]).squaredNorm();
  z2 /= static_cast<double>(n);
  const double scale2 = a.diameter() * a.diameter();
  if (z2 < -1e-9 * scale2) return Estimate::fail(Status::Inadmissible, "the ranges do not meet above the plane (z^2 < 0)");
  const Vec3 local(pxy.x(), pxy.y(), std::sqrt(std::max(0.0, z2)));
  Estimate e;
  e.status = Status::Ok;
  e.position = frame.toWorld(local);
  e.scale = u;
  double rss = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = (local - Vec3(s[i].x(), s[i].y(), 0)).norm() - std::sqrt(u) * ww[i] / 2;
    rss += d * d;
  }
  e.residual = std::sqrt(rss / static_cast<double>(n));
  // Extreme readings or gains (a denormal known gain, found by fuzz_localizers) can overflow.
  if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
  return e;
}

}  // namespace glint::localizer
