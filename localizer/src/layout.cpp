#include "glint/localizer/layout.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace glint::localizer {

std::optional<Vec2> circumcentre(const Vec2& a, const Vec2& b, const Vec2& c) {
  const Vec2 ab = b - a, ac = c - a;
  const double d = 2 * (ab.x() * ac.y() - ab.y() * ac.x());
  const double l2 = std::max({ab.squaredNorm(), ac.squaredNorm(), (c - b).squaredNorm()});
  if (!(std::abs(d) > 1e-12 * l2)) return std::nullopt;
  const double b2 = ab.squaredNorm(), c2 = ac.squaredNorm();
  return a + Vec2(ac.y() * b2 - ab.y() * c2, ab.x() * c2 - ac.x() * b2) / d;
}

std::vector<TriangleCentre> allCircumcentres(const std::vector<Vec2>& s) {
  std::vector<TriangleCentre> out;
  const int n = int(s.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k)
        if (auto c = circumcentre(s[std::size_t(i)], s[std::size_t(j)], s[std::size_t(k)]))
          out.push_back({{i, j, k}, *c, (*c - s[std::size_t(i)]).norm()});
  return out;
}

std::optional<std::array<Vec2, 4>> quadrilateralCentres(const std::array<Vec2, 4>& s) {
  std::array<Vec2, 4> c;
  for (int n = 0; n < 4; ++n) {
    auto cc = circumcentre(s[std::size_t((n + 3) % 4)], s[std::size_t(n)], s[std::size_t((n + 1) % 4)]);
    if (!cc) return std::nullopt;
    c[std::size_t(n)] = *cc;
  }
  return c;
}

namespace {
// The matrix and right-hand side of eq. 20 for centres c.
void eq20System(const std::array<Vec2, 4>& c, Eigen::Matrix<double, 8, 8>& M, Eigen::Matrix<double, 8, 1>& b) {
  M.setZero();
  b.setZero();
  for (int n = 0; n < 4; ++n) {
    const int m = (n + 1) % 4;
    const Vec2 &cn = c[std::size_t(n)], &cm = c[std::size_t(m)];
    // eq. 18: (s_n - s_m) . (c_n - c_m) = 0
    M(n, 2 * n) += cn.x() - cm.x();
    M(n, 2 * n + 1) += cn.y() - cm.y();
    M(n, 2 * m) += cm.x() - cn.x();
    M(n, 2 * m + 1) += cm.y() - cn.y();
    // eq. 19: (ỹ_n - ỹ_m)(x_n + x_m) + (x̃_m - x̃_n)(y_n + y_m) = 2 (ỹ_n x̃_m - x̃_n ỹ_m)
    M(4 + n, 2 * n) += cn.y() - cm.y();
    M(4 + n, 2 * n + 1) += cm.x() - cn.x();
    M(4 + n, 2 * m) += cn.y() - cm.y();
    M(4 + n, 2 * m + 1) += cm.x() - cn.x();
    b(4 + n) = 2 * (cn.y() * cm.x() - cn.x() * cm.y());
  }
}
}  // namespace

Eq20 sensorsFromCentres(const std::array<Vec2, 4>& c) {
  Eq20 r;
  eq20System(c, r.M, r.b);
  // M holds only differences of centres: it is invariant under a shift of the centres and
  // linear under a scale, so the rank test uses the centres moved to their mean and scaled
  // to unit spread (independent of the unit and the origin).
  Vec2 mean = Vec2::Zero();
  for (const auto& p : c) mean += p;
  mean /= 4;
  const double sp = spread(std::vector<Vec2>(c.begin(), c.end()));
  std::array<Vec2, 4> u;
  for (int n = 0; n < 4; ++n) u[std::size_t(n)] = sp > 0 ? Vec2((c[std::size_t(n)] - mean) / sp) : Vec2(Vec2::Zero());
  Eigen::Matrix<double, 8, 8> Mu;
  Eigen::Matrix<double, 8, 1> bu;
  eq20System(u, Mu, bu);
  Eigen::JacobiSVD<Eigen::Matrix<double, 8, 8>> svd(Mu);
  const auto& sv = svd.singularValues();
  r.rank = 0;
  for (int k = 0; k < 8; ++k) r.rank += sv(k) > 1e-10 * std::max(sv(0), 1e-300);
  r.conditionNumber = sv(7) > 0 ? sv(0) / sv(7) : std::numeric_limits<double>::infinity();
  if (r.rank == 8) {
    const Eigen::Matrix<double, 8, 1> x = r.M.fullPivLu().solve(r.b);
    std::array<Vec2, 4> s;
    for (int n = 0; n < 4; ++n) s[std::size_t(n)] = Vec2(x(2 * n), x(2 * n + 1));
    r.sensors = s;
  }
  return r;
}

double spread(const std::vector<Vec2>& pts) {
  if (pts.empty()) return 0;
  Vec2 m = Vec2::Zero();
  for (const auto& p : pts) m += p;
  m /= double(pts.size());
  double s = 0;
  for (const auto& p : pts) s += (p - m).squaredNorm();
  return std::sqrt(s / double(pts.size()));
}

double centreCoincidence(const std::vector<Vec2>& sensors) {
  std::vector<Vec2> c;
  for (const auto& t : allCircumcentres(sensors)) c.push_back(t.centre);
  const double ss = spread(sensors);
  return ss > 0 && c.size() >= 2 ? spread(c) / ss : 0.0;
}

namespace {
Vec3 gradRangeSum(const Vec3& a, const Vec3& b, const Vec3& p) { return (p - a).normalized() + (p - b).normalized(); }
double rangeSum(const Vec3& a, const Vec3& b, const Vec3& p) { return (p - a).norm() + (p - b).norm(); }
}  // namespace

Vec3 curveTangent(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p) {
  const double sab = rangeSum(a, b, p), sbc = rangeSum(b, c, p), sac = rangeSum(a, c, p);
  const Vec3 gab = gradRangeSum(a, b, p) / sab, gbc = gradRangeSum(b, c, p) / sbc, gac = gradRangeSum(a, c, p) / sac;
  const Vec3 t = (gab - gbc).cross(gab - gac);
  const double n = t.norm();
  return n > 0 ? Vec3(t / n) : Vec3(Vec3::Zero());
}

double curveAngle(const Vec3& t1, const Vec3& t2) { return std::acos(std::clamp(std::abs(t1.dot(t2)), 0.0, 1.0)); }

EbrahimianScholtz ebrahimianScholtz(const std::vector<Vec3>& em, const std::vector<Vec3>& re, const Vec3& p) {
  // Distinct position surfaces: one per unordered pair (e_i r_j and e_j r_i are the same
  // surface for co-located sensors; both are kept when they differ).
  std::vector<Vec3> g;
  for (std::size_t i = 0; i < em.size(); ++i)
    for (std::size_t j = 0; j < re.size(); ++j) {
      if (j < i && em.size() == re.size() && (em[i] - re[i]).norm() == 0 && (em[j] - re[j]).norm() == 0) continue;
      g.push_back(gradRangeSum(em[i], re[j], p));
    }
  std::vector<double> eps;
  for (const auto& v : g) eps.push_back(1.0 / std::max(v.norm(), 1e-300));
  EbrahimianScholtz r;
  r.product = r.volume = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j)
      for (std::size_t k = j + 1; k < g.size(); ++k) {
        const double det = std::abs(g[i].normalized().dot(g[j].normalized().cross(g[k].normalized())));
        const double prod = eps[i] * eps[j] * eps[k];
        if (det > 1e-12 && prod / det < r.volume) r.volume = prod / det, r.product = prod;
      }
  return r;
}

double tdoaUncertaintyArea(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& x) {
  auto u = [&](const Vec2& s) -> Vec2 {
    const Vec2 d = x - s;
    const double n = d.norm();
    return n > 0 ? Vec2(d / n) : Vec2(Vec2::Zero());
  };
  const Vec2 g1 = u(a) - u(b), g2 = u(b) - u(c);
  const double cr = std::abs(g1.x() * g2.y() - g1.y() * g2.x());
  return cr > 0 ? 1.0 / cr : std::numeric_limits<double>::infinity();
}

}  // namespace glint::localizer
