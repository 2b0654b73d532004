// 000 Definition 1, Table I, eq. 9 / 13 / 14, Lemma 11 and Lemma 12.
#include <gtest/gtest.h>

#include "common.h"
#include "glint/localizer/triangle.h"

using namespace glint;
using namespace glint::localizer;

namespace {
Triangle tri(const Array& a, int i, int j, int k) {
  auto t = Triangle::make(a.emitters[std::size_t(i)].head<2>(), a.emitters[std::size_t(j)].head<2>(),
                          a.emitters[std::size_t(k)].head<2>(), {i, j, k});
  EXPECT_TRUE(t.has_value());
  return *t;
}
double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

TEST(Triangle, TableI) {
  // 000 Table I, closed forms as printed (theta, gamma, d1, d2) for the four triangles.
  const Array a = test::mouse4();
  const double s73 = std::sqrt(73.0), s65 = std::sqrt(65.0);
  struct Row { int i, j, k; double theta, gamma, d1, d2; } rows[] = {
      {0, 1, 2, std::acos(3 / s73) - kPi, 39 / (2 * s73), 73.0 / 39, 31.0 / 39},
      // Table I prints d2 = 3/4 for F2F3F4; Definition 1 gives 24/23 (G(theta) p = (24, 23)/sqrt 65
      // with p = F3 - F4 = (4, 1), theta = -arccos(7/sqrt 65)). The computation is kept; see
      // the PrintedTableIRow2 check below.
      {1, 2, 3, -std::acos(7 / s65), 23 / (2 * s65), 65.0 / 23, 24.0 / 23},
      {2, 3, 0, std::acos(3 / s73), 29 / (2 * s73), 73.0 / 29, 53.0 / 29},
      {3, 0, 1, kPi - std::acos(7 / s65), 45 / (2 * s65), 13.0 / 9, 2.0 / 3}};
  for (const auto& r : rows) {
    const Triangle t = tri(a, r.i, r.j, r.k);
    std::cout << t.toString() << "\n";
    EXPECT_NEAR(t.theta, r.theta, 1e-12) << t.toString();
    EXPECT_NEAR(t.gamma, r.gamma, 1e-12);
    EXPECT_NEAR(t.d1, r.d1, 1e-12);
    EXPECT_NEAR(t.d2, r.d2, 1e-12);
    EXPECT_GE(t.d1, t.d2);
    EXPECT_GE(t.d2, 0.0);
    // The printed condition (s x q)^T e_z > 0 of Definition 1 has the opposite sign for the
    // counter-clockwise PQS the text asks for: with s = Q - P, q = P - S it is -2 x area.
    const Vec2 P = a.emitters[std::size_t(t.pqs[0])].head<2>(), Q = a.emitters[std::size_t(t.pqs[1])].head<2>(),
               S = a.emitters[std::size_t(t.pqs[2])].head<2>();
    EXPECT_GT(cross2(Q - P, S - P), 0.0) << "P, Q, S counter-clockwise";
    EXPECT_LT(cross2(Q - P, P - S), 0.0) << "the printed (s x q) > 0 does not hold for Table I";
  }
  // Table I's decimals: theta, gamma, d1, d2 of F1F2F3 and F4F1F2.
  EXPECT_NEAR(tri(a, 0, 1, 2).theta, -1.9296, 5e-5);
  EXPECT_NEAR(tri(a, 3, 0, 1).theta, 2.6224, 5e-5);
  EXPECT_NEAR(tri(a, 1, 2, 3).d1, 65.0 / 23, 1e-12);  // printed 2.82608 (truncated, 2.826087)
  // Where the computation disagrees with the printed table: F2F3F4's d2.
  EXPECT_GT(std::abs(tri(a, 1, 2, 3).d2 - 0.75), 0.29) << "Table I's printed d2 = 3/4 for F2F3F4";
}

TEST(Triangle, F5PrimeAndEq9) {
  // F3F4F1 with Table II's measurements w = (F3F4, F1F4, F1F3) and r = 1/(2 gamma) gives
  // F5' = (1.52, -0.690, 1.77) (000 Section V.D), and the world point F5 = (5, 4, 3) via eq. 14.
  const Array a = test::mouse4();
  const Triangle t = tri(a, 2, 3, 0);
  ASSERT_EQ(t.pqs[0], 2);  // P = F3
  ASSERT_EQ(t.pqs[1], 3);  // Q = F4
  ASSERT_EQ(t.pqs[2], 0);  // S = F1
  const Vec3 F5(5, 4, 3);
  const Vec3 f5p = t.toRestricted(F5);
  EXPECT_NEAR(f5p.x(), 1.52, 5e-3);
  EXPECT_NEAR(f5p.y(), -0.690, 5e-4);
  EXPECT_NEAR(f5p.z(), 1.77, 5e-3);
  auto rs = [&](int i, int j) { return (F5 - a.emitters[std::size_t(i)]).norm() + (F5 - a.emitters[std::size_t(j)]).norm(); };
  const Eigen::Vector3d w(rs(2, 3), rs(0, 3), rs(0, 2));
  EXPECT_NEAR(w[0], 13.340, 5e-4);
  EXPECT_NEAR(w[1], 10.681, 5e-4);
  EXPECT_NEAR(w[2], 10.905, 5e-4);
  const IntersectionCurve c = spheroidCurve(t, w);
  const double r = 1 / (2 * t.gamma);
  EXPECT_NEAR(r, 0.295, 5e-4);
  const Vec3 x = c.pointClamped(r * r);
  EXPECT_NEAR((x - f5p).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.toWorld(x) - F5).norm(), 0.0, 1e-12);
  // Printed eq. 9: z = sqrt(A r^4 + B r^2 + C) / d1, so the printed A, B, C are ours times d1^2.
  const Eigen::Vector3d printed = printedEq9Coefficients(t, w);
  EXPECT_TRUE(test::relNear(printed[0], c.A * t.d1 * t.d1, 1e-12));
  EXPECT_TRUE(test::relNear(printed[1], c.B * t.d1 * t.d1, 1e-12));
  EXPECT_TRUE(test::relNear(printed[2], c.C * t.d1 * t.d1, 1e-12));
}

TEST(Triangle, Lemma12SpheroidEqualsSphere) {
  // Consistent data: the spheroid curve (cross pairs) and the sphere curve (self pairs)
  // coincide for every r, and are admissible on the same interval.
  const Array a = test::mouse4();
  optics::Rng rng(test::testSeed(), 100, 0);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 p(1 + 9 * rng.uniform(), 1 + 9 * rng.uniform(), 0.5 + 6 * rng.uniform());
    const Triangle t = tri(a, trial % 4, (trial + 1) % 4, (trial + 2) % 4);
    auto d = [&](int i) { return (p - a.emitters[std::size_t(t.pqs[std::size_t(i)])]).norm(); };
    const Eigen::Vector3d v(2 * d(0), 2 * d(1), 2 * d(2));
    const Eigen::Vector3d w(d(0) + d(1), d(1) + d(2), d(0) + d(2));
    const auto cs = spheroidCurve(t, w), cv = sphereCurve(t, v);
    const auto is = cs.admissibleU(), iv = cv.admissibleU();
    ASSERT_TRUE(is && iv);
    EXPECT_TRUE(test::relNear(is->first, iv->first, 1e-9));
    EXPECT_TRUE(test::relNear(is->second, iv->second, 1e-9));
    for (double f : {0.0, 0.3, 0.5, 0.9, 1.0}) {
      // Compare x, y and z^2 (z = sqrt(z^2) amplifies rounding near the ends, where z = 0).
      const double u = is->first + f * (is->second - is->first);
      EXPECT_NEAR((cs.pointClamped(u) - cv.pointClamped(u)).head<2>().norm(), 0.0, 1e-9);
      EXPECT_NEAR(cs.z2(u), cv.z2(u), 1e-9);
    }
  }
}

TEST(Triangle, Lemma11HalfCircleThroughCircumcentreLine) {
  const Array a = test::mouse4();
  const Triangle t = tri(a, 2, 3, 0);
  const Eigen::Vector3d w(13.340, 10.681 - 1.5, 10.905);
  const IntersectionCurve c = spheroidCurve(t, w);
  const auto circ = c.circle();
  ASSERT_TRUE(circ);
  const auto iu = c.admissibleU();
  ASSERT_TRUE(iu);
  const Vec3 cc(c.x0, c.y0, 0);
  for (int k = 0; k <= 20; ++k) {
    const double u = iu->first + (iu->second - iu->first) * k / 20.0;
    const Vec3 x = c.pointClamped(u);
    EXPECT_NEAR((x - circ->centre).norm(), circ->radius, 1e-9);
    // Its projection is on the line through the circumcentre.
    const Vec3 dxy(x.x() - cc.x(), x.y() - cc.y(), 0);
    EXPECT_NEAR(dxy.cross(circ->axisInPlane).norm(), 0.0, 1e-9);
  }
  // At the ends of the admissible interval the curve meets the plane z = 0.
  EXPECT_NEAR(c.z2(iu->first), 0.0, 1e-9);
  EXPECT_NEAR(c.z2(iu->second), 0.0, 1e-9);
}

TEST(Triangle, CollinearIsRejected) {
  EXPECT_FALSE(Triangle::make(Vec2(0, 0), Vec2(1, 1), Vec2(3, 3), {0, 1, 2}).has_value());
}
