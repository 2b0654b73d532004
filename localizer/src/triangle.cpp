#include "glint/localizer/triangle.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace glint::localizer {

namespace {
double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

std::optional<Triangle> Triangle::make(const Vec2& a, const Vec2& b, const Vec2& c, std::array<int, 3> idx) {
  const Vec2 pts[3] = {a, b, c};
  const double l2[3] = {(b - c).squaredNorm(), (c - a).squaredNorm(), (a - b).squaredNorm()};  // side opposite k
  const double longest = std::max({l2[0], l2[1], l2[2]});
  if (!(std::abs(cross2(b - a, c - a)) > 1e-9 * longest)) return std::nullopt;
  // Q at the largest angle = opposite the longest side.
  int q = 0;
  for (int k = 1; k < 3; ++k)
    if (l2[k] > l2[q]) q = k;
  int p = (q + 1) % 3, s = (q + 2) % 3;
  // P, Q, S counter-clockwise.
  if (cross2(pts[q] - pts[p], pts[s] - pts[p]) < 0) std::swap(p, s);
  Triangle t;
  t.pqs = {idx[static_cast<std::size_t>(p)], idx[static_cast<std::size_t>(q)], idx[static_cast<std::size_t>(s)]};
  const Vec2 P = pts[p], Q = pts[q], S = pts[s];
  const Vec2 qv = P - S, pv = Q - S;
  t.theta = std::atan2(qv.y(), qv.x());
  const double ct = std::cos(t.theta), st = std::sin(t.theta);
  const Vec2 gp(ct * pv.x() + st * pv.y(), -st * pv.x() + ct * pv.y());
  t.gamma = 0.5 * gp.y();
  t.d1 = qv.norm() / (2 * t.gamma);
  t.d2 = gp.x() / (2 * t.gamma);
  t.S = S;
  const Vec3 cc = t.toWorld(Vec3(t.d1, 1.0 - t.d1 * t.d2 + t.d2 * t.d2, 0.0));
  t.circumcentre = Vec2(cc.x(), cc.y());
  return t;
}

Vec3 Triangle::toWorld(const Vec3& r) const {
  // world = gamma G(-theta) r + S; G(-theta) is the counter-clockwise rotation by theta.
  const double ct = std::cos(theta), st = std::sin(theta);
  return Vec3(gamma * (ct * r.x() - st * r.y()) + S.x(), gamma * (st * r.x() + ct * r.y()) + S.y(), gamma * r.z());
}

Vec3 Triangle::toRestricted(const Vec3& w) const {
  const double ct = std::cos(theta), st = std::sin(theta);
  const double x = w.x() - S.x(), y = w.y() - S.y();
  return Vec3((ct * x + st * y) / gamma, (-st * x + ct * y) / gamma, w.z() / gamma);
}

std::string Triangle::toString() const {
  std::ostringstream os;
  os << "Triangle{P=" << pqs[0] << ", Q=" << pqs[1] << ", S=" << pqs[2] << ", theta=" << theta << ", gamma=" << gamma
     << ", d1=" << d1 << ", d2=" << d2 << "}";
  return os.str();
}

namespace {
IntersectionCurve curveFromRadii(const Triangle& t, double aP, double aQ, double aS) {
  IntersectionCurve c{};
  c.nonNegative = aP >= 0 && aQ >= 0 && aS >= 0;
  c.x0 = t.d1;
  c.y0 = 1.0 - t.d1 * t.d2 + t.d2 * t.d2;
  c.x1 = (aS * aS - aP * aP) / (4 * t.d1);
  c.y1 = (aS * aS - aQ * aQ) / 4 - t.d2 * c.x1;
  c.A = -(c.x1 * c.x1 + c.y1 * c.y1);
  c.B = aS * aS - 2 * (c.x0 * c.x1 + c.y0 * c.y1);
  c.C = -(c.x0 * c.x0 + c.y0 * c.y0);
  return c;
}
}  // namespace

IntersectionCurve spheroidCurve(const Triangle& t, const Eigen::Vector3d& w) {
  return curveFromRadii(t, w[0] + w[2] - w[1], w[0] + w[1] - w[2], w[1] + w[2] - w[0]);
}

IntersectionCurve sphereCurve(const Triangle& t, const Eigen::Vector3d& v) { return curveFromRadii(t, v[0], v[1], v[2]); }

std::optional<std::pair<double, double>> IntersectionCurve::admissibleU() const {
  if (!nonNegative) return std::nullopt;
  const double scale = std::abs(A) + std::abs(B) + std::abs(C);
  if (std::abs(A) <= 1e-15 * scale) {
    // z^2 = B u + C, C < 0: admissible for u >= -C / B when B > 0.
    if (B <= 0) return std::nullopt;
    return std::make_pair(-C / B, std::numeric_limits<double>::infinity());
  }
  const double disc = B * B - 4 * A * C;
  if (disc < 0 || B <= 0) return std::nullopt;
  const double sq = std::sqrt(disc);
  // Roots of A u^2 + B u + C with A < 0, C < 0, B > 0 are both positive; the stable form.
  const double qq = -0.5 * (B + sq);
  const double r1 = qq / A, r2 = C / qq;
  return std::make_pair(std::min(r1, r2), std::max(r1, r2));
}

Vec3 IntersectionCurve::pointClamped(double u) const {
  const double zz = z2(u);
  return Vec3(x0 + x1 * u, y0 + y1 * u, zz > 0 ? std::sqrt(zz) : 0.0);
}

std::optional<IntersectionCurve::Circle> IntersectionCurve::circle() const {
  const double L2 = x1 * x1 + y1 * y1;
  if (!(L2 > 0)) return std::nullopt;
  const double t = B / (2 * L2);
  Circle c;
  c.centre = Vec3(x0 + x1 * t, y0 + y1 * t, 0.0);
  c.radius = std::sqrt(std::max(0.0, (B * B - 4 * A * C) / (-4 * A)));
  c.axisInPlane = Vec3(x1, y1, 0.0) / std::sqrt(L2);
  return c;
}

Eigen::Vector3d printedEq9Coefficients(const Triangle& t, const Eigen::Vector3d& w) {
  const double d1 = t.d1, d2 = t.d2, w1 = w[0], w2 = w[1], w3 = w[2];
  const double w12 = w1 - w2, w13 = w1 - w3, w23 = w2 - w3;
  const double a = -std::pow(d2 * w12 * w3 - d1 * w13 * w2, 2) - w12 * w12 * w3 * w3;
  const double b = 2 * d1 * d2 * w3 * w12 * (d1 * d2 - d2 * d2 - 1) +
                   d1 * d1 * (w23 * w23 + 2 * d2 * w2 * w13 * (d2 - d1) + w1 * w1);
  const double c = -d1 * d1 * (d2 * d2 + 1) * ((d1 - d2) * (d1 - d2) + 1);
  return Eigen::Vector3d(a, b, c);
}

}  // namespace glint::localizer
