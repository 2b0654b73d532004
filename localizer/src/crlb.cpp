#include "glint/localizer/crlb.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "glint/localizer/frame.h"
#include "glint/localizer/identifiability.h"
#include "glint/optics/ideal.h"

namespace glint::localizer {

namespace {

// The measured pairs' mean powers, their gradients in p, their sigmas and the range sums'
// gradients, one row per pair.
struct Rows {
  std::vector<double> power, sigma;
  Eigen::MatrixXd G, D;  // rows: dP / dp, d(range sum) / dp
  explicit Rows(Eigen::Index rows) : power(std::size_t(rows)), sigma(std::size_t(rows)), G(rows, 3), D(rows, 3) {}
};

Eigen::RowVector3d rangeSumGradient(const Vec3& p, const Vec3& pe, const Vec3& pr) {
  return ((p - pe).normalized() + (p - pr).normalized()).transpose();
}

// GDOP: the range sums' geometry alone, whatever the gain and the model.
void setGdop(Crlb& c, const Eigen::MatrixXd& D) {
  if (relativeSingularValue(D) >= kRankThreshold) c.gdop = std::sqrt((D.transpose() * D).inverse().trace());
  else c.gdop = std::numeric_limits<double>::quiet_NaN(), c.note = "GDOP: the range sums do not fix the position here";
}

// The bound from the rows. The sigmas are taken in units of 2^ks, the power of two nearest
// the largest (exact), so that 1 / sigma stays finite for any noise level (an abs noise of
// 1e-320 W made it infinite).
Crlb boundOf(const Array& a, const Rows& w, bool gainUnknown) {
  const int d = gainUnknown ? 4 : 3;
  const auto rows = Eigen::Index(w.power.size());
  Eigen::MatrixXd J(rows, d);  // rows: d(g f) / d(p, log g) / sigma
  const int ks = exponentOfLargest(w.sigma);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double s = std::ldexp(w.sigma[std::size_t(i)], -ks);
    J.block<1, 3>(i, 0) = w.G.row(i) / s;
    if (gainUnknown) J(i, 3) = w.power[std::size_t(i)] / s;  // d(g f)/d(log g)
  }
  // J / 2^k, 2^k the power of two nearest its largest entry: exact, and its column norms and
  // QR neither overflow nor underflow for any noise level (at rel = 1e-155 the squares of the
  // entries overflowed, and the Fisher matrix was called rank-deficient). With the sigmas'
  // scale, the covariance is 2^(2 ks - 2 k) times the inverse of (J / 2^k)^T (J / 2^k).
  const double big = J.allFinite() ? J.cwiseAbs().maxCoeff() : 0.0;
  const int k = big > 0 && std::isfinite(big) ? std::ilogb(big) : 0;
  J = J * std::ldexp(1.0, -k);
  Crlb c;
  setGdop(c, w.D);
  if (const double rs = relativeSingularValue(J); rs < kRankThreshold || !J.allFinite()) {
    const auto why = layoutSymmetry(a, gainUnknown);
    c.note = std::string("singular Fisher matrix: ") + (why ? *why : "the model's Jacobian is rank-deficient at this position");
    return c;
  }
  // F^-1 = (J^T J)^-1 = R^-1 R^-T from J = Q R: the square root's condition number, not F's.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(J);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(d).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Rinv = R.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(d, d));
  const Eigen::MatrixXd inv = Rinv * Rinv.transpose();
  c.cov = inv.topLeftCorner<3, 3>() * std::ldexp(1.0, 2 * (ks - k));
  c.sqrtTrace = std::ldexp(std::sqrt(std::max(0.0, inv.topLeftCorner<3, 3>().trace())), ks - k);
  c.ok = c.cov.allFinite() && std::isfinite(c.sqrtTrace);
  if (!c.ok)
    c.note = inv.allFinite() ? "the bound is beyond the range of a double (the noise is too large)" : "singular Fisher matrix: non-finite inverse";
  return c;
}

Crlb missing(const std::string& why) {
  Crlb c;
  c.gdop = std::numeric_limits<double>::quiet_NaN();
  c.note = why;
  return c;
}

}  // namespace

Crlb cramerRao(const Array& a, const Vec3& p, ForwardModel model, double gain, const NoiseModel& noise, bool gainUnknown) {
  return cramerRao(a, p, model, gain, [&](std::size_t, double P) { return noise.sigma(P); }, gainUnknown);
}

Crlb cramerRao(const Array& a, const Vec3& p, ForwardModel model, double gain, const SigmaOfReading& sigma, bool gainUnknown) {
  const auto n = Eigen::Index(a.size());
  Rows w(Eigen::Index(a.pairCount()));  // the measured pairs only
  Eigen::Index row = 0;
  for (Eigen::Index e = 0; e < n; ++e)
    for (Eigen::Index r = 0; r < n; ++r) {
      if (!a.measures(std::size_t(e), std::size_t(r))) continue;
      const Vec3& pe = a.emitters[std::size_t(e)];
      const Vec3& pr = a.receivers[std::size_t(r)];
      Vec3 df;
      const double f = optics::idealPowerGradient(model, p, pe, pr, df);
      w.power[std::size_t(row)] = gain * f;
      w.sigma[std::size_t(row)] = sigma(std::size_t(r), gain * f);
      w.G.row(row) = (gain * df).transpose();
      w.D.row(row) = rangeSumGradient(p, pe, pr);
      ++row;
    }
  // On an emitter or a receiver the model is infinite (eq. 2, or eq. 1 for a co-located
  // sensor) or its gradient undefined (a cone point of |p - e|).
  if (!std::all_of(w.power.begin(), w.power.end(), [](double v) { return std::isfinite(v); }) || !w.G.allFinite())
    return missing("the position coincides with an emitter or a receiver: the model is singular there");
  return boundOf(a, w, gainUnknown);
}

Crlb cramerRaoCalibrated(const CalibratedModel& m, const Array& a, const Vec3& p, const SigmaOfReading& sigma, bool gainUnknown) {
  const std::size_t n = a.size();
  if ((m.clamp(p) - p).norm() > 1e-9 * (m.hi - m.lo).norm()) {
    Eigen::MatrixXd D(Eigen::Index(a.pairCount()), 3);  // the measured pairs' range sums: GDOP is the geometry's
    Eigen::Index row = 0;
    for (std::size_t e = 0; e < n; ++e)
      for (std::size_t r = 0; r < n; ++r)
        if (a.measures(e, r)) D.row(row++) = rangeSumGradient(p, a.emitters[e], a.receivers[r]);
    Crlb c;
    setGdop(c, D);
    c.note = "outside the calibrated box, where the model is not known";
    return c;
  }
  std::vector<std::size_t> pairs;
  for (std::size_t e = 0; e < n; ++e)
    for (std::size_t r = 0; r < n; ++r)
      if (a.measures(e, r) && m.usable(e * n + r)) pairs.push_back(e * n + r);
  if (pairs.size() < std::size_t(gainUnknown ? 4 : 3)) return missing("the calibrated model has too few usable pairs for a bound");
  Rows w(Eigen::Index(pairs.size()));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const std::size_t e = pairs[i] / n, r = pairs[i] % n;
    Vec3 grad;
    const double P = std::exp(m.logPower(pairs[i], p, &grad));
    w.power[i] = P;
    w.sigma[i] = sigma(r, P);
    w.G.row(Eigen::Index(i)) = (P * grad).transpose();
    w.D.row(Eigen::Index(i)) = rangeSumGradient(p, a.emitters[e], a.receivers[r]);
  }
  if (!std::all_of(w.power.begin(), w.power.end(), [](double v) { return std::isfinite(v) && v > 0; }) || !w.G.allFinite())
    return missing("the calibrated model is not a finite positive power here");
  return boundOf(a, w, gainUnknown);
}

}  // namespace glint::localizer
