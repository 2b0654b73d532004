#pragma once
// Levenberg-Marquardt for the localisers' nonlinear least squares: minimise |r(x)|^2 over a
// parameter vector x whose first three components are a position (metres). One loop, used
// by maximum likelihood (ml.cpp), the calibrated localiser (calibrated.cpp) and the plane
// hypothesis of Hanebeck's error set (hanebeck_set.cpp).
//
// Each iteration solves (J^T J + lambda D) dx = -J^T r with Marquardt's diagonal scaling:
//   Damping::Additive:       D_kk = max((J^T J)_kk, 1e-300), i.e. A_kk += lambda D_kk
//   Damping::Multiplicative: A_kk *= 1 + lambda (no floor: a zero column stays singular)
// A step is taken when it lowers the cost; then lambda /= 10 (not below lambdaMin), else
// lambda *= 10 and the next damping is tried (at most maxTries per iteration). No lowering
// step among them means a (numerical) minimum: converged.
// Convergence after a step (any test that is enabled):
//   |dp| <= stepTol                     dp: the position part of the step actually taken
//   (c - c') / c <= relTol              c, c': the cost before and after
//   c' <= costTol
//   c - c' < decreaseTol max(1, c')
// and before an iteration: |J^T r|_inf <= gradTol; every stallWindow iterations, progress
// below stallRelTol of the cost over the window.
// Box (the calibrated table's volume): each step's position part is clamped into [lo, hi],
// and a coordinate on a face whose descent direction points out of the box is held there
// (active set: its row and column of J^T J become the identity's, its gradient 0).
//
// Problem: void eval(const Eigen::Vector4d& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) const,
// J with `dim` columns; x holds the parameters in its first `dim` components. Dim is the
// compile-time size of the normal equations (Eigen::Dynamic or dim itself).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "glint/optics/vec.h"

namespace glint::localizer {

struct LmOptions {
  int maxIterations = 500;
  int maxTries = 30;
  double lambda0 = 1e-3, lambdaMin = 1e-15;
  enum class Damping { Additive, Multiplicative } damping = Damping::Additive;
  double stepTol = -1, relTol = -1, costTol = -1, decreaseTol = -1, gradTol = -1;
  int stallWindow = 0;
  double stallRelTol = 0;
  struct Box {
    Vec3 lo, hi;
    double faceTol = 0;  // a coordinate within faceTol of a face is on it
  };
  std::optional<Box> box;
};

struct LmResult {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  double cost = std::numeric_limits<double>::infinity();
  bool converged = false;
};

template <int Dim, class Problem>
LmResult levenbergMarquardt(const Problem& problem, Eigen::Vector4d x, int dim, const LmOptions& o) {
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  using Vec = Eigen::Matrix<double, Dim, 1>;
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  problem.eval(x, r, J);
  double cost = r.squaredNorm(), lambda = o.lambda0, costMark = cost;
  for (int it = 0; it < o.maxIterations; ++it) {
    if (o.stallWindow > 0 && it > 0 && it % o.stallWindow == 0) {
      if (costMark - cost <= o.stallRelTol * std::max(costMark, 1e-300)) return {x, cost, true};
      costMark = cost;
    }
    Mat JtJ = J.transpose() * J;
    Vec g = J.transpose() * r;
    if (o.gradTol >= 0 && g.template lpNorm<Eigen::Infinity>() <= o.gradTol) return {x, cost, true};
    if (o.box) {
      for (int ax = 0; ax < 3; ++ax) {
        const bool atLo = x(ax) <= o.box->lo[ax] + o.box->faceTol && g(ax) > 0;
        const bool atHi = x(ax) >= o.box->hi[ax] - o.box->faceTol && g(ax) < 0;
        if (atLo || atHi || o.box->hi[ax] <= o.box->lo[ax]) {
          JtJ.row(ax).setZero();
          JtJ.col(ax).setZero();
          JtJ(ax, ax) = 1;
          g(ax) = 0;
        }
      }
    }
    bool improved = false;
    for (int tries = 0; tries < o.maxTries; ++tries) {
      Mat A = JtJ;
      for (int k = 0; k < dim; ++k) {
        if (o.damping == LmOptions::Damping::Additive) A(k, k) += lambda * std::max(JtJ(k, k), 1e-300);
        else A(k, k) *= 1 + lambda;
      }
      const Vec step = A.ldlt().solve(-g);
      if (!step.allFinite()) {
        lambda *= 10;
        continue;
      }
      Eigen::Vector4d xn = x;
      xn.head(dim) += step;
      if (o.box) xn.head<3>() = Vec3(xn.head<3>()).cwiseMax(o.box->lo).cwiseMin(o.box->hi);
      Eigen::VectorXd rn;
      Eigen::MatrixXd Jn;
      problem.eval(xn, rn, Jn);
      const double cn = rn.allFinite() ? rn.squaredNorm() : std::numeric_limits<double>::infinity();
      if (!(cn < cost)) {
        lambda *= 10;
        continue;
      }
      const double dp = o.box ? (xn.head<3>() - x.head<3>()).norm() : step.template head<3>().norm();
      const double rel = (cost - cn) / std::max(cost, 1e-300), decrease = cost - cn;
      x = xn, r = rn, J = Jn, cost = cn;
      lambda = std::max(lambda / 10, o.lambdaMin);
      improved = true;
      if (dp <= o.stepTol || rel <= o.relTol || cost <= o.costTol || decrease < o.decreaseTol * std::max(1.0, cost))
        return {x, cost, true};
      break;
    }
    if (!improved) return {x, cost, true};
  }
  return {x, cost, false};
}

}  // namespace glint::localizer
