// The one Levenberg-Marquardt (localizer/lm.h) against independent answers: the normal
// equations of a linear problem, an exactly fitting exponential, the clamp of a separable
// quadratic's minimum into a box.
#include <gtest/gtest.h>

#include <Eigen/QR>

#include "glint/localizer/lm.h"

using namespace glint::localizer;

namespace {

struct Linear {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  void eval(const Eigen::Vector4d& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) const {
    J = A;
    r = A * x.head(A.cols()) - b;
  }
};

// y_i = a exp(k t_i) + c, parameters (a, k, c).
struct Exponential {
  Eigen::VectorXd t, y;
  void eval(const Eigen::Vector4d& x, Eigen::VectorXd& r, Eigen::MatrixXd& J) const {
    r.resize(t.size());
    J.resize(t.size(), 3);
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      const double e = std::exp(x(1) * t(i));
      r(i) = x(0) * e + x(2) - y(i);
      J(i, 0) = e, J(i, 1) = x(0) * t(i) * e, J(i, 2) = 1;
    }
  }
};

}  // namespace

TEST(LevenbergMarquardt, LinearProblemsLandOnTheNormalEquations) {
  Linear p;
  p.A.resize(7, 4);
  p.b.resize(7);
  for (int i = 0; i < 7; ++i) {
    for (int k = 0; k < 4; ++k) p.A(i, k) = std::cos(1.3 * i + 0.7 * k * k) + (i == k ? 2.0 : 0.0);
    p.b(i) = std::sin(0.9 * i) + 0.1 * i;
  }
  const Eigen::Vector4d ref = p.A.colPivHouseholderQr().solve(p.b);
  for (auto damping : {LmOptions::Damping::Additive, LmOptions::Damping::Multiplicative}) {
    LmOptions o;
    o.damping = damping;
    o.relTol = 1e-15;
    const LmResult r = levenbergMarquardt<Eigen::Dynamic>(p, Eigen::Vector4d::Zero(), 4, o);
    EXPECT_TRUE(r.converged);
    EXPECT_LT((r.x - ref).norm(), 1e-9 * ref.norm());
    const LmResult f = levenbergMarquardt<4>(p, Eigen::Vector4d::Zero(), 4, o);
    EXPECT_LT((f.x - ref).norm(), 1e-9 * ref.norm());
  }
}

TEST(LevenbergMarquardt, AnExactNonlinearFitIsRecovered) {
  Exponential p;
  p.t = Eigen::VectorXd::LinSpaced(12, 0.0, 2.0);
  p.y = (2.5 * (-1.7 * p.t.array()).exp() + 0.3).matrix();
  LmOptions o;
  o.stepTol = 1e-14;
  o.costTol = 1e-28;
  const LmResult r = levenbergMarquardt<Eigen::Dynamic>(p, Eigen::Vector4d(1.0, -0.5, 0.0, 0.0), 3, o);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x(0), 2.5, 1e-8);
  EXPECT_NEAR(r.x(1), -1.7, 1e-8);
  EXPECT_NEAR(r.x(2), 0.3, 1e-8);
  EXPECT_LT(r.cost, 1e-20);
}

TEST(LevenbergMarquardt, TheBoxHoldsACoordinateOnItsFace) {
  // |x - c|^2 with c outside the box in x and y: the constrained minimum is the clamp of c.
  Linear p;
  p.A = Eigen::MatrixXd::Identity(3, 3);
  p.b = Eigen::Vector3d(2.0, -3.0, 0.25);
  LmOptions o;
  o.box = LmOptions::Box{glint::Vec3(-1, -1, -1), glint::Vec3(1, 1, 1), 1e-12};
  o.stepTol = 1e-14;
  o.maxIterations = 100;
  const LmResult r = levenbergMarquardt<Eigen::Dynamic>(p, Eigen::Vector4d(0.1, 0.2, 0.3, 0), 3, o);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x(0), 1.0, 1e-12);
  EXPECT_NEAR(r.x(1), -1.0, 1e-12);
  // The free coordinate stops where its share of the cost (held faces: 5) is below double
  // resolution: |dz| ~ sqrt(eps * 5).
  EXPECT_NEAR(r.x(2), 0.25, 1e-7);
}
