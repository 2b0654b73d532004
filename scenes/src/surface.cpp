#include "glint/scenes/surface.h"

#include <cmath>
#include <limits>

namespace glint::scenes {

namespace {
double rangeSum(const Vec3& x, const Vec3& e, const Vec3& r) { return (x - e).norm() + (x - r).norm(); }

// Minimum of the convex f(t) = rangeSum(a + t (b - a)) on [0, 1] by golden-section search.
Vec3 minimumOnSegment(const Vec3& e, const Vec3& r, const Vec3& a, const Vec3& b) {
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = 0, hi = 1;
  double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
  double f1 = rangeSum(a + x1 * (b - a), e, r), f2 = rangeSum(a + x2 * (b - a), e, r);
  for (int it = 0; it < 80; ++it) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - phi * (hi - lo);
      f1 = rangeSum(a + x1 * (b - a), e, r);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + phi * (hi - lo);
      f2 = rangeSum(a + x2 * (b - a), e, r);
    }
  }
  const double t = 0.5 * (lo + hi);
  // The ends may be better than the bracket's middle (a minimum at an end point).
  Vec3 best = a + t * (b - a);
  for (const Vec3& c : {a, b})
    if (rangeSum(c, e, r) < rangeSum(best, e, r)) best = c;
  return best;
}
}  // namespace

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double den = 1.0 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

Vec3 rangeSumMinimumOnTriangle(const Vec3& e, const Vec3& r, const Vec3& a, const Vec3& b, const Vec3& c) {
  // The minimiser over the triangle's plane: where the segment from r to e' (e mirrored in the
  // plane, when both lie on one side) or from r to e (opposite sides) crosses the plane.
  const Vec3 n = (b - a).cross(c - a);
  const double nn = n.squaredNorm();
  if (nn > 0) {
    const Vec3 u = n / std::sqrt(nn);
    const double he = (e - a).dot(u), hr = (r - a).dot(u);
    const Vec3 e2 = he * hr > 0 ? Vec3(e - 2 * he * u) : e;
    const double h2 = (e2 - a).dot(u);
    if (h2 != hr) {
      const Vec3 x = r + (hr / (hr - h2)) * (e2 - r);
      // Inside the triangle (barycentric signs against the normal)?
      if ((b - a).cross(x - a).dot(n) >= 0 && (c - b).cross(x - b).dot(n) >= 0 && (a - c).cross(x - c).dot(n) >= 0)
        return x;
    }
  }
  // Otherwise the convex function's minimum over the triangle lies on its boundary.
  Vec3 best = minimumOnSegment(e, r, a, b);
  for (const Vec3& x : {minimumOnSegment(e, r, b, c), minimumOnSegment(e, r, c, a)})
    if (rangeSum(x, e, r) < rangeSum(best, e, r)) best = x;
  return best;
}

SurfaceQuery::SurfaceQuery(const ObjectGeometry& g, const Vec3& position) {
  if (isAnalyticSphere(g.shape)) {
    m_sphere = true;
    m_centre = position;
    m_radius = g.radius_m();
  } else {
    m_mesh = g.placed(position);
  }
}

Vec3 SurfaceQuery::closestPoint(const Vec3& q) const {
  if (m_sphere) {
    const Vec3 d = q - m_centre;
    const double n = d.norm();
    return m_centre + m_radius * (n > 0 ? Vec3(d / n) : Vec3(Vec3::UnitZ()));
  }
  Vec3 best = Vec3::Zero();
  double bestD = std::numeric_limits<double>::infinity();
  for (const auto& t : m_mesh.triangles) {
    const Vec3 x = closestPointOnTriangle(q, m_mesh.vertices[t[0]], m_mesh.vertices[t[1]], m_mesh.vertices[t[2]]);
    const double d = (x - q).squaredNorm();
    if (d < bestD) bestD = d, best = x;
  }
  return best;
}

std::optional<Vec3> sphereGlintPoint(const Vec3& c, double R, const Vec3& e, const Vec3& y) {
  const Vec3 ae = e - c, ay = y - c;
  if (ae.norm() <= R || ay.norm() <= R) return std::nullopt;
  // Work in the plane through c spanned by e and y (any plane through c, e when collinear).
  const Vec3 a = ae.normalized();
  Vec3 b = ay - ay.dot(a) * a;
  if (b.norm() < 1e-14 * ay.norm()) {
    // e, c, y collinear: the glint is on the line towards them (if both on the same side).
    if (ay.dot(a) <= 0) return std::nullopt;
    return c + R * a;
  }
  b.normalize();
  const double phiY = std::atan2(ay.dot(b), ay.dot(a));  // in (0, pi)
  auto F = [&](double phi) {
    const Vec3 n = std::cos(phi) * a + std::sin(phi) * b;
    const Vec3 g = c + R * n, t = -std::sin(phi) * a + std::cos(phi) * b;
    // The bisector of the directions to e and y has no tangential component at the glint.
    return (e - g).normalized().dot(t) + (y - g).normalized().dot(t);
  };
  double lo = 0, hi = phiY, flo = F(lo);
  for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
    const double mid = 0.5 * (lo + hi), fm = F(mid);
    if ((fm > 0) == (flo > 0)) lo = mid, flo = fm;
    else hi = mid;
  }
  const double phi = 0.5 * (lo + hi);
  const Vec3 n = std::cos(phi) * a + std::sin(phi) * b;
  const Vec3 g = c + R * n;
  if ((e - g).dot(n) <= 0 || (y - g).dot(n) <= 0) return std::nullopt;
  return g;
}

Vec3 SurfaceQuery::glintPoint(const Vec3& e, const Vec3& r) const {
  if (m_sphere) {
    if (const auto g = sphereGlintPoint(m_centre, m_radius, e, r)) return *g;
    // No specular point (a point in the sphere's shadow): the better end of the shorter
    // great-circle arc between the directions of e and r, where the range sum is unimodal.
    const Vec3 a = (e - m_centre).normalized(), b = (r - m_centre).normalized();
    const Vec3 xa = m_centre + m_radius * a, xb = m_centre + m_radius * b;
    return rangeSum(xa, e, r) <= rangeSum(xb, e, r) ? xa : xb;
  }
  Vec3 best = Vec3::Zero();
  double bestF = std::numeric_limits<double>::infinity();
  for (const auto& t : m_mesh.triangles) {
    const Vec3& A = m_mesh.vertices[t[0]];
    const Vec3& B = m_mesh.vertices[t[1]];
    const Vec3& C = m_mesh.vertices[t[2]];
    // A lower bound prunes most triangles: the range sum at any point of the triangle is at
    // least that of the closest vertex minus twice the triangle's longest edge.
    const double fa = rangeSum(A, e, r);
    const double edge = std::max({(B - A).norm(), (C - B).norm(), (A - C).norm()});
    if (fa - 2 * edge >= bestF) continue;
    const Vec3 x = rangeSumMinimumOnTriangle(e, r, A, B, C);
    const double f = rangeSum(x, e, r);
    if (f < bestF) bestF = f, best = x;
  }
  return best;
}

}  // namespace glint::scenes
