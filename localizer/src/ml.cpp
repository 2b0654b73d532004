// Maximum likelihood on the powers (not on w): Gaussian readings P_er ~ N(g f_er(p), sigma_er^2)
// with f from 000 eq. 1 (sum) or eq. 2 (product). Levenberg-Marquardt over (p, log g) (log g
// only when the gain is unknown), residuals (P - g f) / sigma. sigma: the --noise model if
// given, else the reading's standard error, else 1 % of the reading (the point estimate
// does not depend on a common factor of sigma). Started from every closed-form estimate that
// is ok plus deterministic restarts around the best of them; the lowest cost wins. A planar
// array cannot tell p from its mirror image: the solution is reflected to the +z side.
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "glint/localizer/frame.h"
#include "glint/localizer/lm.h"
#include "glint/localizer/methods.h"
#include "glint/optics/ideal.h"
#include "glint/optics/special.h"

namespace glint::localizer {

namespace {

struct Obs {
  Vec3 e, r;
  double power, sigma;
};

struct Problem {
  std::vector<Obs> obs;
  ForwardModel model;
  bool gainUnknown;
  double knownGain;
  int dim() const { return gainUnknown ? 4 : 3; }
  double gainOf(const Eigen::Vector4d& x) const { return gainUnknown ? std::exp(x(3)) : knownGain; }

  // Residual vector and Jacobian at x = (p, log g).
  void eval(const Eigen::Vector4d& x, Eigen::VectorXd& res, Eigen::MatrixXd& J) const {
    const Vec3 p = x.head<3>();
    const double g = gainOf(x);
    res.resize(Eigen::Index(obs.size()));
    J.resize(Eigen::Index(obs.size()), dim());
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const Obs& o = obs[i];
      Vec3 df;
      const double f = optics::idealPowerGradient(model, p, o.e, o.r, df);
      const auto ri = Eigen::Index(i);
      res(ri) = (o.power - g * f) / o.sigma;
      J.block<1, 3>(ri, 0) = (-g / o.sigma) * df.transpose();
      if (gainUnknown) J(ri, 3) = -g * f / o.sigma;
    }
  }

  double cost(const Eigen::Vector4d& x) const {
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    eval(x, r, J);
    return r.squaredNorm();
  }

  // Closed-form best gain for a given p (linear least squares in g).
  double bestGain(const Vec3& p) const {
    double num = 0, den = 0;
    for (const auto& o : obs) {
      const double f = optics::idealPower(model, p, o.e, o.r, 1.0);
      num += o.power * f / (o.sigma * o.sigma);
      den += f * f / (o.sigma * o.sigma);
    }
    return den > 0 ? num / den : 1.0;
  }
};

}  // namespace

Estimate locateMaximumLikelihood(const Array& a, const Measurements& m, const Options& o) {
  Problem pr;
  pr.model = o.model;
  pr.gainUnknown = !o.gain.has_value();
  pr.knownGain = o.gain.value_or(1.0);
  const auto n = Eigen::Index(a.size());
  bool sigmaAssumed = false;  // some sigma is the 1 % default (no chi^2 then)
  for (Eigen::Index e = 0; e < n; ++e)
    for (Eigen::Index r = 0; r < n; ++r) {
      if (!m.usable(std::size_t(e), std::size_t(r))) continue;
      const double p = m.power(e, r);
      double s = 0;
      if (o.noise) s = o.noise->sigma(p);
      else if (std::isfinite(m.stderr_(e, r)) && m.stderr_(e, r) > 0) s = m.stderr_(e, r);
      if (!(s > 0)) s = 0.01 * p, sigmaAssumed = true;
      pr.obs.push_back({a.emitters[std::size_t(e)], a.receivers[std::size_t(r)], p, s});
    }
  // The sigmas in units of 2^ks (exact): the residuals, the cost and the Fisher matrix stay
  // within the doubles at any noise level; the residual and the covariance are scaled back.
  std::vector<double> sigmas;
  for (const auto& ob : pr.obs) sigmas.push_back(ob.sigma);
  const int ks = exponentOfLargest(sigmas);
  for (auto& ob : pr.obs) ob.sigma = std::ldexp(ob.sigma, -ks);
  // As many readings as unknowns is enough (an exactly determined system: residual 0).
  if (int(pr.obs.size()) < pr.dim()) return Estimate::fail(Status::Insufficient, "too few usable pairs for ml");
  const PlaneFrame frame = PlaneFrame::of(a);
  const double diam = a.diameter();

  // Starting points: the closed forms that succeed, else a point above the array.
  std::vector<Vec3> starts;
  Options so = o;
  so.model = ForwardModel::Sum;
  for (auto* f : {&locateHanebeck, &locateTrilateration, &locateSpheroid, &locateSphere}) {
    const Estimate e = f(a, m, so);
    if (e.status == Status::Ok && e.position.allFinite()) starts.push_back(e.position);
  }
  // Under the product model (000 eq. 2) a self pair reads g / d^4, so sqrt(P) = sqrt(g) / d^2 is
  // a sum-model reading of range d: trilateration and the sphere method on sqrt(P) give exact
  // starts for co-located emitters and receivers.
  if (o.model == ForwardModel::Product) {
    Measurements root = m;
    root.power = m.power.cwiseSqrt();
    for (Eigen::Index e = 0; e < n; ++e)
      for (Eigen::Index r = 0; r < n; ++r)
        root.stderr_(e, r) = m.power(e, r) > 0 ? 0.5 * m.stderr_(e, r) / std::sqrt(m.power(e, r)) : 0.0;
    Options ro = so;
    ro.gain.reset();
    ro.noise.reset();
    for (auto* f : {&locateTrilateration, &locateSphere}) {
      const Estimate e = f(a, root, ro);
      if (e.status == Status::Ok && e.position.allFinite()) starts.push_back(e.position);
    }
  }
  if (starts.empty()) starts.push_back(frame.toWorld(Vec3(0, 0, diam)));
  auto start = [&](const Vec3& p) {
    Eigen::Vector4d x;
    x.head<3>() = p;
    x(3) = pr.gainUnknown ? std::log(std::max(pr.bestGain(p), 1e-300)) : 0.0;
    return x;
  };
  LmResult best{Eigen::Vector4d::Zero(), std::numeric_limits<double>::infinity(), false};
  auto consider = [&](const Vec3& p) {
    if (!p.allFinite()) return;
    LmOptions lo;
    lo.stepTol = 1e-15 * diam;
    lo.relTol = 1e-28;
    lo.costTol = 1e-300;
    lo.gradTol = 1e-300;
    LmResult r = levenbergMarquardt<Eigen::Dynamic>(pr, start(p), pr.dim(), lo);
    if (r.x.allFinite() && r.cost < best.cost) best = r;
  };
  for (const auto& s : starts) consider(s);
  // Restarts around the best so far, on the +z side of the plane.
  const Vec3 b0 = best.x.head<3>().allFinite() && std::isfinite(best.cost) ? Vec3(best.x.head<3>()) : starts.front();
  const Vec3 offsets[] = {{0.3, 0, 0.2}, {-0.3, 0, 0.2}, {0, 0.3, -0.1}, {0, -0.3, 0.4}};
  for (const auto& off : offsets) {
    Vec3 local = frame.toLocal(b0) + diam * off;
    local.z() = std::max(std::abs(local.z()), 0.1 * diam);
    consider(frame.toWorld(local));
  }
  if (!std::isfinite(best.cost)) return Estimate::fail(Status::Failed, "Levenberg-Marquardt found no finite solution");
  if (!best.converged) return Estimate::fail(Status::Failed, "Levenberg-Marquardt did not converge in 500 iterations");
  Vec3 local = frame.toLocal(best.x.head<3>());
  if (frame.planar) local.z() = std::abs(local.z());
  Estimate e;
  e.status = Status::Ok;
  e.position = frame.toWorld(local);
  e.scale = pr.gainOf(best.x);
  e.residual = std::ldexp(std::sqrt(best.cost / static_cast<double>(pr.obs.size())), -ks);
  if (const int dof = int(pr.obs.size()) - pr.dim(); dof > 0 && !sigmaAssumed)
    e.fitP = optics::chiSquareSurvival(std::ldexp(best.cost, -2 * ks), dof);
  // Covariance from the Fisher matrix J^T J of the normalised residuals (the gain, when
  // unknown, is marginalised by taking the position block of the inverse).
  {
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    pr.eval(best.x, r, J);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(J.transpose() * J);
    if (lu.isInvertible()) {
      const Eigen::Matrix3d cov = std::ldexp(1.0, ks) * lu.inverse().topLeftCorner<3, 3>() * std::ldexp(1.0, ks);
      if (cov.allFinite()) e.covariance = cov;
    }
  }
  if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
  return e;
}

}  // namespace glint::localizer
