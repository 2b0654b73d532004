#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "glint/localizer/frame.h"
#include "glint/localizer/types.h"

namespace glint::localizer {

const char* statusName(Status s) {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::Inadmissible: return "inadmissible";
    case Status::Degenerate: return "degenerate";
    case Status::Insufficient: return "insufficient";
    case Status::Failed: return "failed";
    case Status::Unsupported: return "unsupported";
    case Status::Unidentifiable: return "unidentifiable";
  }
  return "failed";
}

int Array::indexOf(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

std::size_t Array::pairCount() const {
  std::size_t c = 0;
  for (std::size_t e = 0; e < size(); ++e)
    for (std::size_t r = 0; r < size(); ++r) c += measures(e, r);
  return c;
}

bool Array::colocated(double tol) const {
  for (std::size_t i = 0; i < size(); ++i)
    if ((!parts.empty() && parts[i] != Part::Both) || (emitters[i] - receivers[i]).norm() > tol) return false;
  return true;
}

namespace {

// The last array's geometry seen by this thread: the localisers ask for the plane frame and the
// diameter at every position of a batch, and the array rarely changes. The key is the
// coordinates themselves (a NaN never matches: such an array is computed every time).
struct GeometryCache {
  std::vector<Vec3> emitters, receivers;
  Vec3 facing = Vec3::Zero();
  bool hasDiameter = false, hasFrame = false;
  double diameter = 0;
  PlaneFrame frame;
  bool holds(const Array& a) {
    if (emitters == a.emitters && receivers == a.receivers && facing == a.facing) return true;
    emitters = a.emitters, receivers = a.receivers, facing = a.facing, hasDiameter = hasFrame = false;
    return false;
  }
};
GeometryCache& geometryCache() {
  thread_local GeometryCache c;
  return c;
}

double computeDiameter(const std::vector<Vec3>& emitters, const std::vector<Vec3>& receivers) {
  // sqrt is monotonic and correctly rounded: the largest norm is the root of the largest square.
  double d2 = 0;
  auto widest = [&d2](const std::vector<Vec3>& u, const std::vector<Vec3>& v) {
    for (const auto& a : u)
      for (const auto& b : v) d2 = std::max(d2, (a - b).squaredNorm());
  };
  widest(emitters, emitters), widest(emitters, receivers), widest(receivers, receivers);
  return std::sqrt(d2);
}

}  // namespace

double Array::diameter() const {
  GeometryCache& c = geometryCache();
  if (c.holds(*this) && c.hasDiameter) return c.diameter;
  c.diameter = computeDiameter(emitters, receivers), c.hasDiameter = true;
  return c.diameter;
}

bool Measurements::usable(std::size_t e, std::size_t r) const {
  const double p = power(static_cast<Eigen::Index>(e), static_cast<Eigen::Index>(r));
  return std::isfinite(p) && p > 0;
}

namespace {
PlaneFrame computeFrame(const Array& a) {
  PlaneFrame f;
  std::vector<Vec3> pts(a.emitters);
  pts.insert(pts.end(), a.receivers.begin(), a.receivers.end());
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  f.origin = c;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  // Eigenvalues ascending: the smallest is the plane normal.
  Vec3 n = es.eigenvectors().col(0);
  Vec3 u = es.eigenvectors().col(2);
  const double diam = a.diameter();
  const double side = n.dot(a.facing);
  if (std::abs(side) > 1e-9 * a.facing.norm()) {
    if (side < 0) n = -n;
  } else if (n.z() < -1e-12 || (std::abs(n.z()) <= 1e-12 && (n.x() < 0 || (n.x() == 0 && n.y() < 0)))) {
    n = -n;
  }
  // Prefer the world x axis projected into the plane as local x, for readable frames.
  Vec3 ex = Vec3::UnitX() - Vec3::UnitX().dot(n) * n;
  if (ex.norm() < 1e-6) ex = u;
  ex.normalize();
  const Vec3 ey = n.cross(ex);
  f.R.row(0) = ex;
  f.R.row(1) = ey;
  f.R.row(2) = n;
  double worst = 0;
  for (const auto& p : pts) worst = std::max(worst, std::abs((p - c).dot(n)));
  f.planar = worst <= 1e-9 * std::max(diam, 1e-300);
  f.collinear = es.eigenvalues()(1) <= 1e-18 * std::max(es.eigenvalues()(2), 1e-300);
  return f;
}
}  // namespace

PlaneFrame PlaneFrame::of(const Array& a) {
  GeometryCache& c = geometryCache();
  if (c.holds(a) && c.hasFrame) return c.frame;
  const PlaneFrame f = computeFrame(a);
  GeometryCache& again = geometryCache();  // computeFrame asked for the diameter: the same entry
  again.frame = f, again.hasFrame = true;
  return f;
}


int exponentOfLargest(std::span<const double> xs) {
  double big = 0;
  for (const double x : xs)
    if (std::isfinite(x) && x > big) big = x;
  return big > 0 ? std::ilogb(big) : 0;
}

PairW PairW::of(const Measurements& m, const std::optional<NoiseModel>& noise) {
  const auto n = m.power.rows();
  PairW w;
  w.directed = Eigen::MatrixXd::Constant(n, n, std::nan(""));
  w.combined = Eigen::MatrixXd::Constant(n, n, std::nan(""));
  w.sigmaPower = Eigen::MatrixXd::Constant(n, n, std::nan(""));
  for (Eigen::Index e = 0; e < n; ++e)
    for (Eigen::Index r = 0; r < n; ++r) {
      if (!m.usable(static_cast<std::size_t>(e), static_cast<std::size_t>(r))) continue;
      const double p = m.power(e, r);
      w.directed(e, r) = 1.0 / std::sqrt(p);
      double s = std::nan("");
      if (noise) s = noise->sigma(p);
      else if (std::isfinite(m.stderr_(e, r)) && m.stderr_(e, r) > 0) s = m.stderr_(e, r);
      w.sigmaPower(e, r) = s;
    }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i; j < n; ++j) {
      const bool a = std::isfinite(w.directed(i, j)), b = std::isfinite(w.directed(j, i));
      if (!a && !b) continue;
      double p;
      if (a && b && i != j) {
        const double si = w.sigmaPower(i, j), sj = w.sigmaPower(j, i);
        if (std::isfinite(si) && std::isfinite(sj) && si > 0 && sj > 0) {
          // Inverse-variance weights in units of the larger sigma: the larger weight is in
          // (1/4, 1]; a ratio of sigmas beyond the doubles leaves the better reading alone.
          const int k = std::ilogb(std::max(si, sj));
          const double wi = 1 / (std::ldexp(si, -k) * std::ldexp(si, -k));
          const double wj = 1 / (std::ldexp(sj, -k) * std::ldexp(sj, -k));
          if (!std::isfinite(wi)) p = m.power(i, j);
          else if (!std::isfinite(wj)) p = m.power(j, i);
          else p = (wi * m.power(i, j) + wj * m.power(j, i)) / (wi + wj);
        } else {
          p = 0.5 * (m.power(i, j) + m.power(j, i));
        }
      } else {
        p = a ? m.power(i, j) : m.power(j, i);
      }
      w.combined(i, j) = w.combined(j, i) = 1.0 / std::sqrt(p);
    }
  return w;
}

}  // namespace glint::localizer
