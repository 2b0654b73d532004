#include "glint/localizer/hanebeck_set.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "glint/localizer/frame.h"
#include "glint/localizer/hanebeck_classic.h"
#include "glint/localizer/lm.h"
#include "glint/localizer/methods.h"

namespace glint::localizer {

namespace {

struct Reading {
  std::size_t e, r;
  double R, sigmaR;
};

}  // namespace

HanebeckSet hanebeckErrorSet(const Array& a, const Measurements& m, const Options& o, const Estimate& point,
                             double boundSigmas) {
  HanebeckSet out;
  // Without a point estimate the plane fit starts from maximum likelihood's.
  const bool havePoint = point.status == Status::Ok;
  const Estimate start = havePoint ? point : locateMaximumLikelihood(a, m, o);
  if (start.status != Status::Ok) {
    out.note = "no estimate to start from";
    return out;
  }
  const double c = std::sqrt(start.scale);
  const PairW pw = PairW::of(m, o.noise);
  std::vector<Reading> rd;
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r) {
      const double w = pw.directed(Eigen::Index(e), Eigen::Index(r));
      if (!std::isfinite(w)) continue;
      const double sp = pw.sigmaPower(Eigen::Index(e), Eigen::Index(r));
      const double p = m.power(Eigen::Index(e), Eigen::Index(r));
      if (!std::isfinite(sp) || !(sp > 0)) {
        out.note = "the readings have no standard error: give --noise";
        return out;
      }
      rd.push_back({e, r, c * w, c * 0.5 * sp * std::pow(p, -1.5)});
    }
  const auto n = Eigen::Index(rd.size());
  Eigen::VectorXd sInv(n);
  for (Eigen::Index i = 0; i < n; ++i) sInv(i) = 1.0 / (boundSigmas * boundSigmas * rd[std::size_t(i)].sigmaR * rd[std::size_t(i)].sigmaR);

  // d_point from the range-sum misfit at the estimate (-inf when the point model has none).
  double chi = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Reading& q = rd[std::size_t(i)];
    const double pred = (start.position - a.emitters[q.e]).norm() + (start.position - a.receivers[q.r]).norm();
    chi += (q.R - pred) * (q.R - pred) * sInv(i);
  }
  out.dPoint = havePoint ? 1.0 - chi : -std::numeric_limits<double>::infinity();

  // J_est by central differences on each range sum (through the power it came from).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, n);
  bool differentiable = havePoint;
  for (Eigen::Index i = 0; i < n && differentiable; ++i) {
    const Reading& q = rd[std::size_t(i)];
    const double h = 1e-4 * q.sigmaR + 1e-9 * q.R;
    Vec3 pm[2];
    for (int s = 0; s < 2; ++s) {
      Measurements mm = m;
      const double Rn = q.R + (s ? h : -h);
      mm.power(Eigen::Index(q.e), Eigen::Index(q.r)) = point.scale / (Rn * Rn);
      const Estimate e = locateHanebeck(a, mm, o);
      if (e.status != Status::Ok) {
        out.note = "the estimator is not differentiable here";
        differentiable = false;
        break;
      }
      pm[s] = e.position;
    }
    J.col(i) = (pm[1] - pm[0]) / (2 * h);
  }
  Eigen::VectorXd S(n);
  for (Eigen::Index i = 0; i < n; ++i) S(i) = 1.0 / sInv(i);
  out.Spsi = std::max(out.dPoint, 0.0) * J * S.asDiagonal() * J.transpose();

  // The plane hypothesis: fit n (two angles), d and log c by Levenberg-Marquardt.
  const PlaneFrame frame = PlaneFrame::of(a);
  Vec3 n0 = (start.position - frame.origin).normalized();
  Eigen::Vector4d x(std::atan2(n0.y(), n0.x()), std::acos(std::clamp(n0.z(), -1.0, 1.0)), n0.dot(start.position), std::log(c));
  auto residuals = [&](const Eigen::Vector4d& v) {
    const Vec3 nn(std::sin(v(1)) * std::cos(v(0)), std::sin(v(1)) * std::sin(v(0)), std::cos(v(1)));
    Eigen::VectorXd res(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Reading& q = rd[std::size_t(i)];
      const Vec3 img = a.emitters[q.e] - 2 * (nn.dot(a.emitters[q.e]) - v(2)) * nn;
      const double pred = (a.receivers[q.r] - img).norm();
      // The measured range sums scale with the fitted c: R = c_fit w.
      const double Rfit = std::exp(v(3)) * q.R / c;
      res(i) = (Rfit - pred) * std::sqrt(sInv(i));
    }
    return res;
  };
  // Central-difference Jacobian of the residuals in (two angles, d, log c).
  struct PlaneProblem {
    const decltype(residuals)& res;
    void eval(const Eigen::Vector4d& v, Eigen::VectorXd& r, Eigen::MatrixXd& J) const {
      r = res(v);
      J.resize(r.size(), 4);
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector4d vp = v, vm = v;
        const double h = 1e-7 * std::max(1.0, std::abs(v(k)));
        vp(k) += h;
        vm(k) -= h;
        J.col(k) = (res(vp) - res(vm)) / (2 * h);
      }
    }
  };
  LmOptions lo;
  lo.maxIterations = 200;
  lo.maxTries = 20;
  lo.lambdaMin = 1e-12;
  lo.damping = LmOptions::Damping::Multiplicative;
  lo.decreaseTol = 1e-14;
  const LmResult fit = levenbergMarquardt<4>(PlaneProblem{residuals}, x, 4, lo);
  out.dPlane = 1.0 - fit.cost;
  out.hypothesis = hanebeckHypothesis(out.dPoint, out.dPlane);
  out.ok = differentiable && out.Spsi.allFinite();
  if (!havePoint) out.note = "the point model has no estimate";
  return out;
}

}  // namespace glint::localizer
