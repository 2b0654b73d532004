// Layout geometry: circumcentres and 000 eq. 20, the intersection curves' tangents
// (Lemma 11), and the uncertainty measures of 004.
#include <gtest/gtest.h>

#include <cmath>

#include "common.h"
#include "glint/localizer/layout.h"
#include "glint/localizer/triangle.h"

using namespace glint;
using namespace glint::localizer;

TEST(Layout, SquareIsDegenerate) {
  const std::array<Vec2, 4> sq = {Vec2(0, 0), Vec2(4, 0), Vec2(4, 4), Vec2(0, 4)};
  const auto c = quadrilateralCentres(sq);
  ASSERT_TRUE(c.has_value());
  for (const auto& p : *c) EXPECT_LT((p - Vec2(2, 2)).norm(), 1e-14);
  EXPECT_LT(centreCoincidence({sq.begin(), sq.end()}), 1e-12);
  const Eq20 e = sensorsFromCentres(*c);
  EXPECT_LT(e.rank, 8);
  EXPECT_FALSE(e.sensors.has_value());
  // Any rectangle is cyclic too: its four centres coincide.
  const std::vector<Vec2> rect = {Vec2(0, 0), Vec2(6, 0), Vec2(6, 2), Vec2(0, 2)};
  EXPECT_LT(centreCoincidence(rect), 1e-12);
  // 000's Fig. 3 layout is close to one: a small but non-zero measure.
  const std::vector<Vec2> fig3 = {Vec2(3, 2), Vec2(9, 5), Vec2(6, 10), Vec2(2, 9)};
  const double m = centreCoincidence(fig3);
  std::cout << "centre coincidence: Fig. 3 layout " << m << "\n";
  EXPECT_GT(m, 0.0);
}

TEST(Layout, Eq20InvertsTheForwardMapOnRandomLayouts) {
  optics::Rng rng(test::testSeed(), 7, 0, 0);
  int tested = 0;
  for (int t = 0; t < 500; ++t) {
    std::array<Vec2, 4> s;
    // A quadrilateral around the origin: four points at increasing angles (simple polygon).
    double ang = 0;
    for (int n = 0; n < 4; ++n) {
      ang += 0.3 + 1.2 * rng.uniform();
      const double r = 1 + 4 * rng.uniform();
      s[std::size_t(n)] = Vec2(r * std::cos(ang), r * std::sin(ang));
    }
    if (ang > 2 * M_PI - 0.2) continue;
    const auto c = quadrilateralCentres(s);
    if (!c) continue;
    const Eq20 e = sensorsFromCentres(*c);
    if (e.rank < 8 || e.conditionNumber > 1e8) continue;
    ++tested;
    ASSERT_TRUE(e.sensors.has_value());
    for (int n = 0; n < 4; ++n) EXPECT_LT(((*e.sensors)[std::size_t(n)] - s[std::size_t(n)]).norm(), 1e-7 * (1 + e.conditionNumber * 1e-8)) << t;
    // The residual of eq. 20 at the true sensors is zero: rows 1-8 hold.
    Eigen::Matrix<double, 8, 1> x;
    for (int n = 0; n < 4; ++n) x(2 * n) = s[std::size_t(n)].x(), x(2 * n + 1) = s[std::size_t(n)].y();
    EXPECT_LT((e.M * x - e.b).norm(), 1e-10 * (1 + e.b.norm()));
  }
  std::cout << "eq. 20 round trips: " << tested << "\n";
  EXPECT_GT(tested, 200);
}

TEST(Layout, Eq20RankOfDegenerateCentres) {
  // 000 Section IX.B: "the two centre points coinciding and the four centres spanning a
  // rectangle (in both cases the rank is 6)".
  const Eq20 rect = sensorsFromCentres({Vec2(0, 0), Vec2(3, 0), Vec2(3, 1), Vec2(0, 1)});
  const Eq20 two = sensorsFromCentres({Vec2(0, 0), Vec2(0, 0), Vec2(3, 1), Vec2(-1, 2)});
  const Eq20 generic = sensorsFromCentres({Vec2(0, 0), Vec2(3, 0.2), Vec2(2.5, 1.7), Vec2(-0.3, 1)});
  std::cout << "eq. 20 rank: rectangle " << rect.rank << ", two coinciding " << two.rank << ", generic " << generic.rank << "\n";
  EXPECT_EQ(rect.rank, 6);
  EXPECT_EQ(two.rank, 6);
  EXPECT_EQ(generic.rank, 8);
}

TEST(Layout, CurveTangentsProjectThroughTheCircumcentre) {
  // Lemma 11: the projection of a triangle's intersection curve lies on a line through the
  // circumcentre, so the tangent's xy part is along p_xy - circumcentre.
  optics::Rng rng(test::testSeed(), 8, 0, 0);
  const Vec3 a(3, 2, 0), b(9, 5, 0), c(6, 10, 0);
  const Vec2 cc = *circumcentre(a.head<2>(), b.head<2>(), c.head<2>());
  for (int t = 0; t < 100; ++t) {
    const Vec3 p(10 * rng.uniform(), 10 * rng.uniform(), 0.5 + 5 * rng.uniform());
    const Vec3 tg = curveTangent(a, b, c, p);
    const Vec2 d = p.head<2>() - cc;
    const double cross = tg.x() * d.y() - tg.y() * d.x();
    EXPECT_LT(std::abs(cross), 1e-9 * d.norm()) << t;
    // Moving along the tangent keeps the range-sum ratios to second order.
    auto ratio = [&](const Vec3& q) {
      auto s = [&](const Vec3& u, const Vec3& v) { return (q - u).norm() + (q - v).norm(); };
      return Vec2(s(a, b) / s(b, c), s(a, b) / s(a, c));
    };
    const double h = 1e-4;
    EXPECT_LT((ratio(p + h * tg) - ratio(p)).norm(), 1e-6) << t;
  }
}

TEST(Layout, TdoaAreaMatchesEq6AndRangeSumErrors) {
  // 004 eq. 6: S = 1 / (4 sin a sin b sin(a + b)), a and b half the angles A x B and B x C.
  const Vec2 A(0, 0), B(10, 0), C(4, 8);
  optics::Rng rng(test::testSeed(), 9, 0, 0);
  for (int t = 0; t < 100; ++t) {
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec2 x = A + u * (B - A) + v * (C - A);
    auto angle = [&](const Vec2& p, const Vec2& q) { return std::acos((p - x).normalized().dot((q - x).normalized())); };
    const double al = angle(A, B) / 2, be = angle(B, C) / 2;
    EXPECT_NEAR(tdoaUncertaintyArea(A, B, C, x), 1 / (4 * std::sin(al) * std::sin(be) * std::sin(al + be)),
                1e-9 * tdoaUncertaintyArea(A, B, C, x));
  }
  // Range sums: |grad s| = 2 cos(theta / 2), so eps = 1 / (2 cos(theta / 2)) >= 1/2.
  const Vec3 e(0, 0, 0), r(1, 0, 0), p(0.5, 0, 1);
  const double theta = 2 * std::atan(0.5);
  const auto es = ebrahimianScholtz({e, r}, {e, r}, p);
  EXPECT_GT(es.product, 0);
  EXPECT_NEAR(1 / (2 * std::cos(theta / 2)), 1 / ((p - e).normalized() + (p - r).normalized()).norm(), 1e-15);
}
