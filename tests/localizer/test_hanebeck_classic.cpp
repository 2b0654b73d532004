// 001 as printed: point and plane reflectors, the error ellipsoid, the hypothesis test, the
// recursive form against the batch form, and the Section 4 Monte Carlo claims.
#include <gtest/gtest.h>

#include "common.h"
#include "glint/localizer/hanebeck_classic.h"

using namespace glint;
using namespace glint::localizer;

namespace {
Eigen::MatrixXd receivers() {
  Eigen::MatrixXd C(5, 2);
  C << -300, 300, -150, 200, 0, 300, 150, 200, 300, 300;
  return C;
}
Eigen::MatrixXd bound(double k) {
  Eigen::VectorXd d(5);
  d << 100, 5, 5, 500, 5;
  return Eigen::MatrixXd((k * d).asDiagonal());
}
Eigen::VectorXd pointSums(const Eigen::MatrixXd& C, const Eigen::Vector2d& psi) {
  Eigen::VectorXd R(C.rows());
  for (Eigen::Index i = 0; i < C.rows(); ++i) R(i) = psi.norm() + (psi - C.row(i).transpose()).norm();
  return R;
}
// Plane through the foot point psi with normal psi/|psi|: the receiver sees the image source at 2 psi.
Eigen::VectorXd planeSums(const Eigen::MatrixXd& C, const Eigen::Vector2d& psi) {
  Eigen::VectorXd R(C.rows());
  for (Eigen::Index i = 0; i < C.rows(); ++i) R(i) = (C.row(i).transpose() - 2 * psi).norm();
  return R;
}
double gaussian(optics::Rng& rng) {
  const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}
}  // namespace

TEST(HanebeckClassic, NoiseFreePointAndPlane) {
  const Eigen::MatrixXd C = receivers();
  const Eigen::Vector2d psi(500, 3000);
  for (bool weighted : {false, true}) {
    const auto p = hanebeckPoint(C, pointSums(C, psi), bound(10), weighted);
    ASSERT_TRUE(p.ok) << p.note;
    EXPECT_LT((Eigen::Vector2d(p.psi) - psi).norm(), 1e-7);
    EXPECT_NEAR(p.d, 1.0, 1e-9);
    const auto q = hanebeckPlane(C, planeSums(C, psi), bound(10), weighted);
    ASSERT_TRUE(q.ok) << q.note;
    EXPECT_LT((Eigen::Vector2d(q.psi) - psi).norm(), 1e-7);
    EXPECT_NEAR(q.d, 1.0, 1e-9);
  }
}

TEST(HanebeckClassic, HypothesisTellsPointFromPlane) {
  const Eigen::MatrixXd C = receivers();
  const Eigen::Vector2d psi(500, 1500);
  const Eigen::MatrixXd S = bound(0.5);
  const Eigen::VectorXd Rp = pointSums(C, psi), Rq = planeSums(C, psi);
  const auto pp = hanebeckPoint(C, Rp, S, true), pq = hanebeckPlane(C, Rp, S, true);
  const auto qp = hanebeckPoint(C, Rq, S, true), qq = hanebeckPlane(C, Rq, S, true);
  std::cout << "point data: d_point " << pp.d << " d_plane " << pq.d << "; plane data: d_point " << qp.d << " d_plane "
            << qq.d << "\n";
  EXPECT_EQ(hanebeckHypothesis(pp.d, pq.d), "point");
  EXPECT_EQ(hanebeckHypothesis(qp.d, qq.d), "plane");
  EXPECT_EQ(hanebeckHypothesis(-1, -1), "rejected");
  EXPECT_EQ(hanebeckHypothesis(0.5, 0.5), "undecided");
}

TEST(HanebeckClassic, RecursiveEqualsBatch) {
  const Eigen::MatrixXd C = receivers();
  optics::Rng rng(test::testSeed(), 400, 0);
  for (int t = 0; t < 50; ++t) {
    const Eigen::Vector2d psi(-800 + 1600 * rng.uniform(), 800 + 3000 * rng.uniform());
    const Eigen::MatrixXd S = bound(0.5 + 20 * rng.uniform());
    Eigen::VectorXd R = pointSums(C, psi);
    for (Eigen::Index i = 0; i < R.size(); ++i) R(i) += 0.3 * std::sqrt(S(i, i)) * gaussian(rng);
    const auto batch = hanebeckPoint(C, R, S, true);
    const auto rec = hanebeckPointRecursive(C, R, S);
    ASSERT_TRUE(batch.ok && rec.ok);
    EXPECT_LT((rec.psi - batch.psi).norm(), 1e-10 * batch.psi.norm()) << "trial " << t;
    EXPECT_NEAR(rec.d, batch.d, 1e-10);
    EXPECT_LT((rec.Spsi - batch.Spsi).norm(), 1e-8 * batch.Spsi.norm());
  }
}

TEST(HanebeckClassic, SectionFourWeightingHelpsAndOmegaBounds) {
  // 001 Section 4 (Figs. 2 and 3): weighting improves the accuracy, and Omega (for perfect
  // observations) holds the estimates even for large errors. 2000 trials per k here
  // (`glint paper hanebeck` runs the paper's 10,000).
  const Eigen::MatrixXd C = receivers();
  const Eigen::Vector2d psi(500, 3000);
  const Eigen::VectorXd R = pointSums(C, psi);
  for (double k : {0.5, 2.0, 10.0, 50.0}) {
    const Eigen::MatrixXd S = bound(k);
    const auto perfect = hanebeckPoint(C, R, S, true);
    const Eigen::Matrix2d SpsiInv = Eigen::Matrix2d(perfect.Spsi).inverse();
    optics::Rng rng(test::testSeed(), 401, static_cast<std::uint64_t>(k * 10));
    double sseU = 0, sseW = 0;
    int inside = 0;
    const int n = 2000;
    for (int t = 0; t < n; ++t) {
      Eigen::VectorXd x(5);
      for (int i = 0; i < 5; ++i) x(i) = gaussian(rng);
      x *= std::pow(rng.uniform(), 0.2) / x.norm();  // uniform in the unit 5-ball
      Eigen::VectorXd Rn = R;
      for (int i = 0; i < 5; ++i) Rn(i) += std::sqrt(S(i, i)) * x(i);
      const auto u = hanebeckPoint(C, Rn, S, false), w = hanebeckPoint(C, Rn, S, true);
      ASSERT_TRUE(u.ok && w.ok);
      sseU += (Eigen::Vector2d(u.psi) - psi).squaredNorm();
      const Eigen::Vector2d d = Eigen::Vector2d(w.psi) - psi;
      sseW += d.squaredNorm();
      inside += d.dot(SpsiInv * d) <= 1.0;
    }
    std::cout << "k=" << k << ": unweighted RMS " << std::sqrt(sseU / n) << ", weighted RMS " << std::sqrt(sseW / n)
              << ", inside Omega " << 100.0 * inside / n << " %\n";
    EXPECT_LT(sseW, 0.5 * sseU);
    EXPECT_GE(inside, 0.95 * n);
  }
}
