// Identifiability (identifiability.h): the rank test, the exact symmetries of co-located,
// concyclic and collinear layouts shown by constructing a second position that reads alike,
// and every method's status on such data.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "common.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/identifiability.h"

using namespace glint;
using namespace glint::localizer;
using glint::test::colocated;
using glint::test::idealMeasurements;

namespace {

const Array kTri = colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}});
const Array kSquare = colocated({{-0.02, -0.02, 0}, {0.02, -0.02, 0}, {0.02, 0.02, 0}, {-0.02, 0.02, 0}});

// The point p' above the plane z = 0 with |p' - s_i| = d_i for three sensors s_i (three
// spheres, written out: subtract the first sphere from the others, solve the 2x2 system for
// x, y, then z from the first sphere). NaN when the spheres do not meet.
Vec3 trilaterate(const Array& a, const double d[3]) {
  const Vec3 s0 = a.emitters[0], s1 = a.emitters[1], s2 = a.emitters[2];
  Eigen::Matrix2d A;
  Eigen::Vector2d b;
  A << 2 * (s1.x() - s0.x()), 2 * (s1.y() - s0.y()), 2 * (s2.x() - s0.x()), 2 * (s2.y() - s0.y());
  b << d[0] * d[0] - d[1] * d[1] + s1.head<2>().squaredNorm() - s0.head<2>().squaredNorm(),
      d[0] * d[0] - d[2] * d[2] + s2.head<2>().squaredNorm() - s0.head<2>().squaredNorm();
  const Eigen::Vector2d xy = A.inverse() * b;
  const double z2 = d[0] * d[0] - (xy - s0.head<2>()).squaredNorm();
  return Vec3(xy.x(), xy.y(), z2 >= 0 ? std::sqrt(z2) : std::nan(""));
}

double maxRelDiff(const Measurements& a, const Measurements& b) {
  return ((a.power - b.power).array().abs() / a.power.array()).maxCoeff();
}

}  // namespace

TEST(Identifiability, RelativeSingularValueIgnoresColumnUnits) {
  Eigen::MatrixXd J(3, 2);
  J << 1, 0, 0, 1e-3, 0, 0;
  EXPECT_NEAR(relativeSingularValue(J), 1.0, 1e-15);  // equal after the columns are scaled
  J << 1, 1, 1, 1 + 1e-10, 1, 1;  // two nearly parallel columns
  EXPECT_LT(relativeSingularValue(J), kRankThreshold);
  J << 1, 0, 0, 0, 0, 0;
  EXPECT_EQ(relativeSingularValue(J), 0.0);  // a zero column
  EXPECT_EQ(relativeSingularValue(Eigen::MatrixXd(1, 2)), 0.0);
}

// Three co-located sensors read only d_i / sqrt(g): scaling every d_i by lambda and g by
// lambda^2 gives the same readings, and the scaled distances belong to a real position.
TEST(Identifiability, ThreeColocatedSensorsHaveACurveOfSolutions) {
  const Vec3 p(0.05, 0.04, 0.03);
  const Measurements m = idealMeasurements(kTri, p, 1.0);
  for (double lambda : {0.9, 1.1, 1.3}) {
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = lambda * (p - kTri.emitters[std::size_t(i)]).norm();
    const Vec3 q = trilaterate(kTri, d);
    ASSERT_TRUE(q.allFinite()) << lambda;
    EXPECT_GT((q - p).norm(), 1e-3);
    EXPECT_LT(maxRelDiff(m, idealMeasurements(kTri, q, lambda * lambda)), 1e-12) << lambda;
  }
  for (auto model : {ForwardModel::Sum, ForwardModel::Product}) {
    const LayoutIdentifiability li = layoutIdentifiability(kTri, model, true, {p});
    EXPECT_FALSE(li.identifiable);
    EXPECT_EQ(li.reason, "3 co-located sensors with unknown gain: a curve of solutions, 000 Section VIII");
    EXPECT_TRUE(layoutIdentifiability(kTri, model, false, {p}).identifiable);
  }
  // Numerically too, without the symmetry argument: the Jacobian at p has rank 3.
  const auto all = [](std::size_t, std::size_t) { return true; };
  EXPECT_LT(relativeSingularValue(idealLogJacobian(kTri, ForwardModel::Sum, p, true, all)), 1e-12);
  EXPECT_GT(relativeSingularValue(idealLogJacobian(kTri, ForwardModel::Sum, p, false, all)), 1e-3);
}

TEST(Identifiability, ThreeColocatedSensorsNoMethodSaysOk) {
  for (auto model : {ForwardModel::Sum, ForwardModel::Product})
    for (const Vec3& p : std::vector<Vec3>{{0.05, 0.04, 0.03}, {0.06, 0.06, 0.05}, {0.02, 0.08, 0.02}}) {
      const Measurements m = idealMeasurements(kTri, p, 1.0, model);
      Options o;
      o.model = model;
      for (const auto& method : methods()) {
        const Estimate e = method.locate(kTri, m, o);
        EXPECT_TRUE(e.status == Status::Unidentifiable || e.status == Status::Insufficient || e.status == Status::Unsupported)
            << method.name << " " << statusName(e.status) << " at " << p.transpose();
        if (method.name == "ml") {
          EXPECT_EQ(e.status, Status::Unidentifiable) << e.note;
        }
      }
      o.gain = 1.0;
      const Estimate e = findMethod("ml")->locate(kTri, m, o);
      ASSERT_EQ(e.status, Status::Ok) << e.note;
      EXPECT_LT((e.position - p).norm(), 1e-9);
    }
}

// A square: the sensors are concyclic, |p' - s_i| = lambda |p - s_i| is solved by
// p'_xy = lambda^2 p_xy, |p'|^2 + R^2 = lambda^2 (|p|^2 + R^2) (centre at the origin).
TEST(Identifiability, ConcyclicSensorsHaveACurveOfSolutions) {
  const Vec3 p(0.005, 0.01, 0.04);
  const double R2 = 2 * 0.02 * 0.02;
  const Measurements m = idealMeasurements(kSquare, p, 1.0);
  for (double lambda : {0.95, 1.05}) {
    const double l2 = lambda * lambda;
    const Eigen::Vector2d xy = l2 * p.head<2>();
    const double z2 = l2 * (p.squaredNorm() + R2) - R2 - xy.squaredNorm();
    ASSERT_GT(z2, 0);
    const Vec3 q(xy.x(), xy.y(), std::sqrt(z2));
    EXPECT_LT(maxRelDiff(m, idealMeasurements(kSquare, q, l2)), 1e-12);
  }
  const LayoutIdentifiability li = layoutIdentifiability(kSquare, ForwardModel::Sum, true, {p});
  EXPECT_FALSE(li.identifiable);
  EXPECT_NE(li.reason.find("concyclic sensors with unknown gain"), std::string::npos) << li.reason;
  EXPECT_TRUE(layoutIdentifiability(kSquare, ForwardModel::Sum, false, {p}).identifiable);
  Options o;
  for (const auto& method : methods()) EXPECT_NE(method.locate(kSquare, m, o).status, Status::Ok) << method.name;
}

TEST(Identifiability, CollinearSensorsAreNeverIdentifiable) {
  const Array line = colocated({{0, 0, 0}, {0.02, 0, 0}, {0.05, 0, 0}, {0.09, 0, 0}});
  for (bool unknown : {true, false}) {
    const LayoutIdentifiability li = layoutIdentifiability(line, ForwardModel::Sum, unknown, {Vec3(0.03, 0.01, 0.04)});
    EXPECT_FALSE(li.identifiable);
    EXPECT_NE(li.reason.find("collinear"), std::string::npos);
  }
  EXPECT_FALSE(layoutIdentifiability(colocated({{0, 0, 0}}), ForwardModel::Sum, true, {}).identifiable);
}

// 000's worked example is identifiable with the gain unknown: four sensors not on a circle.
TEST(Identifiability, TheWorkedExampleIsIdentifiableOverItsVolume) {
  const Array a = glint::test::mouse4();  // cm
  std::vector<Vec3> pts;
  for (double x = 3; x <= 8; x += 1)
    for (double y = 3; y <= 9; y += 1)
      for (double z = 2; z <= 6; z += 1) pts.emplace_back(x, y, z);
  for (auto model : {ForwardModel::Sum, ForwardModel::Product}) {
    const LayoutIdentifiability li = layoutIdentifiability(a, model, true, pts);
    EXPECT_TRUE(li.identifiable) << li.reason;
    EXPECT_EQ(li.checked, pts.size());
    EXPECT_GT(li.worstRelativeSingularValue, 1e-4);
    std::printf("%s: worst relative singular value %.3g\n", optics::idealModelName(model), li.worstRelativeSingularValue);
  }
  // In the array's plane a planar array cannot tell up from down: rank-deficient there.
  const LayoutIdentifiability flat = layoutIdentifiability(a, ForwardModel::Sum, true, {Vec3(5, 5, 0), Vec3(5, 5, 3)});
  EXPECT_FALSE(flat.identifiable);
  EXPECT_EQ(flat.rankDeficient, 1u);
  EXPECT_NE(flat.reason.find("1 of 2 positions"), std::string::npos) << flat.reason;
}

// Offset emitters and receivers break the co-located symmetry: three such sensors fix the
// position and the gain, and ml finds them from noise-free readings.
TEST(Identifiability, ThreeOffsetSensorsAreIdentifiable) {
  Array a = kTri;
  for (std::size_t i = 0; i < 3; ++i) a.emitters[i].x() -= 0.004, a.receivers[i].x() += 0.004;
  const Vec3 p(0.05, 0.04, 0.03);
  const LayoutIdentifiability li = layoutIdentifiability(a, ForwardModel::Sum, true, {p});
  EXPECT_TRUE(li.identifiable) << li.reason;
  const Estimate e = findMethod("ml")->locate(a, idealMeasurements(a, p, 2.5), Options{});
  ASSERT_EQ(e.status, Status::Ok) << e.note;
  EXPECT_LT((e.position - p).norm(), 1e-9);
  EXPECT_NEAR(e.scale, 2.5, 1e-8);
}

// The CRLB against a Fisher matrix built here from central differences of the readings
// P = g (|p-e| + |p-r|)^-2 or g (|p-e| |p-r|)^-2, written out independently of optics/.
TEST(Identifiability, CrlbMatchesAFiniteDifferenceFisherMatrix) {
  Array offset = kTri;
  for (std::size_t i = 0; i < 3; ++i) offset.emitters[i].x() -= 0.004, offset.receivers[i].x() += 0.004;
  const Array four = colocated({{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}});
  const Vec3 p(0.052, 0.047, 0.035);
  const double gain = 2.0;
  NoiseModel noise;
  noise.rel = 0.01;
  for (const Array* a : std::vector<const Array*>{&offset, &four})
    for (auto model : {ForwardModel::Sum, ForwardModel::Product})
      for (bool unknown : {true, false}) {
        auto reading = [&](const Eigen::Vector4d& x, std::size_t e, std::size_t r) {
          const Vec3 q = x.head<3>();
          const double de = (q - a->emitters[e]).norm(), dr = (q - a->receivers[r]).norm();
          const double s = model == ForwardModel::Sum ? de + dr : de * dr;
          return std::exp(x(3)) / (s * s);
        };
        const int d = unknown ? 4 : 3;
        Eigen::MatrixXd F = Eigen::MatrixXd::Zero(d, d);
        const Eigen::Vector4d x0(p.x(), p.y(), p.z(), std::log(gain));
        for (std::size_t e = 0; e < a->size(); ++e)
          for (std::size_t r = 0; r < a->size(); ++r) {
            Eigen::VectorXd j(d);
            for (int k = 0; k < d; ++k) {
              const double h = k < 3 ? 1e-7 : 1e-6;
              Eigen::Vector4d xp = x0, xm = x0;
              xp(k) += h, xm(k) -= h;
              j(k) = (reading(xp, e, r) - reading(xm, e, r)) / (2 * h);
            }
            const double sigma = 0.01 * reading(x0, e, r);
            F += j * j.transpose() / (sigma * sigma);
          }
        const Eigen::Matrix3d ref = F.inverse().topLeftCorner<3, 3>();
        const Crlb c = cramerRao(*a, p, model, gain, noise, unknown);
        ASSERT_TRUE(c.ok) << c.note;
        EXPECT_LT((c.cov - ref).norm(), 1e-6 * ref.norm()) << optics::idealModelName(model) << " unknown " << unknown;
        EXPECT_TRUE(std::isfinite(c.gdop));
      }
}

TEST(Identifiability, CrlbGivesGdopAndSaysWhyTheBoundIsMissing) {
  NoiseModel noise;
  noise.rel = 0.01;
  const Crlb c = cramerRao(kTri, Vec3(0.05, 0.04, 0.03), ForwardModel::Sum, 1.0, noise, true);
  EXPECT_FALSE(c.ok);
  EXPECT_TRUE(std::isfinite(c.gdop) && c.gdop > 0);
  EXPECT_EQ(c.note, "singular Fisher matrix: 3 co-located sensors with unknown gain: a curve of solutions, 000 Section VIII");
  // GDOP does not depend on the gain: the same with it known, and the bound is given then.
  const Crlb k = cramerRao(kTri, Vec3(0.05, 0.04, 0.03), ForwardModel::Sum, 1.0, noise, false);
  EXPECT_TRUE(k.ok);
  EXPECT_EQ(k.gdop, c.gdop);
  EXPECT_TRUE(k.note.empty());
  // On a sensor the model is singular (eq. 1 of a co-located sensor is infinite there; eq. 2
  // at any emitter or receiver), and the note says so, not "rank-deficient".
  for (const ForwardModel m : {ForwardModel::Sum, ForwardModel::Product}) {
    const Crlb on = cramerRao(kTri, kTri.emitters[1], m, 1.0, noise, false);
    EXPECT_FALSE(on.ok);
    EXPECT_TRUE(std::isnan(on.gdop));
    EXPECT_EQ(on.note, "the position coincides with an emitter or a receiver: the model is singular there");
  }
}

// The Cholesky shortcut never says "full rank" where the SVD would not: on matrices made
// nearly rank-deficient by a chosen amount (a column replaced by a combination of the others
// plus eps * noise, eps from 1e-15 to 1), whenever clearlyFullRank holds the SVD's relative
// singular value is above 4.9e-6 (its contract, far above kRankThreshold); and it holds for
// every well-conditioned case (eps >= 1e-2), so the SVD is rarely needed.
TEST(Identifiability, TheCholeskyShortcutImpliesTheSvdVerdict) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::uniform_int_distribution<int> rowsOf(4, 64), colsOf(3, 4), decade(-15, 0);
  int shortcut = 0, wellConditioned = 0;
  for (int t = 0; t < 20000; ++t) {
    const int rows = rowsOf(rng), cols = colsOf(rng);
    Eigen::MatrixXd J(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) J(i, j) = g(rng);
    const double eps = std::pow(10.0, decade(rng));
    const int k = cols - 1;
    J.col(k) = 0.7 * J.col(0) - 1.3 * J.col(1);
    for (int i = 0; i < rows; ++i) J(i, k) += eps * g(rng);
    for (int j = 0; j < cols; ++j) J.col(j) *= std::pow(10.0, decade(rng) + 8);  // the columns' units
    const double rs = relativeSingularValue(J);
    if (clearlyFullRank(J)) {
      ++shortcut;
      EXPECT_GT(rs, 4.9e-6) << "eps " << eps << ", " << rows << " x " << cols;
    }
    if (eps >= 1e-2 && rs > 1e-3) {
      ++wellConditioned;
      EXPECT_TRUE(clearlyFullRank(J)) << "rs " << rs;
    }
  }
  EXPECT_GT(shortcut, 5000);
  EXPECT_GT(wellConditioned, 1000);
  // Non-finite, zero columns, too few rows: never the shortcut.
  Eigen::MatrixXd J = Eigen::MatrixXd::Random(8, 4);
  J(3, 2) = std::nan("");
  EXPECT_FALSE(clearlyFullRank(J));
  J = Eigen::MatrixXd::Random(8, 4);
  J.col(1).setZero();
  EXPECT_FALSE(clearlyFullRank(J));
  EXPECT_FALSE(clearlyFullRank(Eigen::MatrixXd::Random(3, 4)));
}
