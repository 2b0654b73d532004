#include "glint/localizer/identifiability.h"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <optional>

#include "glint/localizer/frame.h"
#include "glint/optics/ideal.h"

namespace glint::localizer {

double relativeSingularValue(const Eigen::MatrixXd& J) {
  if (J.cols() == 0) return 1;
  if (J.rows() < J.cols() || !J.allFinite()) return 0;
  Eigen::MatrixXd S = J;
  for (Eigen::Index c = 0; c < S.cols(); ++c) {
    const double n = S.col(c).norm();
    if (!(n > 0) || !std::isfinite(n)) return 0;
    S.col(c) /= n;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(S);
  const auto& s = svd.singularValues();
  return s(0) > 0 ? s(s.size() - 1) / s(0) : 0;
}

Eigen::MatrixXd idealLogJacobian(const Array& a, ForwardModel model, const Vec3& p, bool gainUnknown, const PairMask& pairs) {
  const Eigen::Index k = gainUnknown ? 4 : 3;
  Eigen::MatrixXd J(Eigen::Index(a.size() * a.size()), k);
  Eigen::Index rows = 0;
  for (std::size_t e = 0; e < a.size(); ++e)
    for (std::size_t r = 0; r < a.size(); ++r) {
      if (!pairs(e, r)) continue;
      Vec3 df;
      const double f = optics::idealPowerGradient(model, p, a.emitters[e], a.receivers[r], df);
      J.row(rows).head<3>() = (df / f).transpose();
      if (k == 4) J(rows, 3) = 1.0;
      ++rows;
    }
  J.conservativeResize(rows, k);
  return J;
}

std::optional<std::string> layoutSymmetry(const Array& a, bool gainUnknown) {
  const std::size_t n = a.size(), np = a.pairCount();
  const std::size_t unknowns = gainUnknown ? 4 : 3;
  if (np < unknowns) return std::to_string(np) + (np == 1 ? " pair" : " pairs") + " for " + std::to_string(unknowns) + " unknowns";
  const double diam = a.diameter();
  if (!(diam > 0)) return std::string("every emitter and receiver at one point: a sphere of solutions");
  const PlaneFrame frame = PlaneFrame::of(a);
  if (frame.collinear) return std::string("collinear sensors: every position on a circle about their line reads alike");
  if (!gainUnknown) return std::nullopt;
  const double tol = 1e-9 * diam;
  if (!a.colocated(tol)) return std::nullopt;  // offsets or lone parts: the Jacobian decides
  std::vector<Vec3> points;  // the distinct sensor points, in the plane frame, in units of diam
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 s = frame.toLocal(a.emitters[i]) / diam;
    bool seen = false;
    for (const auto& q : points) seen = seen || (q - s).norm() <= 1e-9;
    if (!seen) points.push_back(s);
  }
  if (points.size() <= 3)
    return std::to_string(points.size()) + " co-located sensors with unknown gain: a curve of solutions, 000 Section VIII";
  // |p' - s|^2 = lambda^2 |p - s|^2 for every s has a curve of solutions when the rows
  // (1, |s|^2, s) are linearly dependent: the sensors lie on one circle (planar) or sphere.
  const Eigen::Index cols = frame.planar ? 4 : 5;
  Eigen::MatrixXd M(Eigen::Index(points.size()), cols);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3& s = points[i];
    const auto r = Eigen::Index(i);
    M(r, 0) = 1, M(r, 1) = s.squaredNorm(), M(r, 2) = s.x(), M(r, 3) = s.y();
    if (cols == 5) M(r, 4) = s.z();
  }
  if (relativeSingularValue(M) < kRankThreshold)
    return std::string(frame.planar ? "concyclic sensors with unknown gain: a curve of solutions (their triangles' circumcentres coincide), 000 Section IX.A"
                                    : "cospherical sensors with unknown gain: a curve of solutions");
  return std::nullopt;
}

std::string rankDeficiencyNote(const std::string& what, double rs) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", rs);
  return "the " + what + "'s Jacobian at the estimate has relative singular value " + buf + " (below " + kRankThresholdText + ")";
}

// A sufficient test for relativeSingularValue(J) >= kRankThreshold, much cheaper than the SVD:
// with the columns scaled to unit norm, G = S^T S - 1e-10 I has a Cholesky factor. The
// rounding error of G is below cols * rows * eps <= 1e-12 for rows <= 1024, so then
// sigma_min(S)^2 > 0.99e-10, and sigma_max(S)^2 <= trace G = cols <= 4: the relative
// singular value exceeds 4.9e-6, far above kRankThreshold (1e-8), where the SVD's own
// rounding cannot move it. False means only "ask the SVD".
bool clearlyFullRank(const Eigen::MatrixXd& J) {
  if (J.cols() == 0 || J.cols() > 4 || J.rows() < J.cols() || J.rows() > 1024 || !J.allFinite()) return false;
  Eigen::Matrix4d G = Eigen::Matrix4d::Identity();
  const Eigen::Index k = J.cols();
  Eigen::Vector4d norm = Eigen::Vector4d::Ones();
  for (Eigen::Index c = 0; c < k; ++c) {
    norm(c) = J.col(c).norm();
    if (!(norm(c) > 0) || !std::isfinite(norm(c))) return false;
  }
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) G(i, j) = G(j, i) = J.col(i).dot(J.col(j)) / (norm(i) * norm(j));
  G.diagonal().head(k).array() -= 1e-10;
  const Eigen::LLT<Eigen::Matrix4d> llt(G);
  return llt.info() == Eigen::Success && llt.matrixLLT().diagonal().allFinite() && (llt.matrixLLT().diagonal().array() > 0).all();
}

Estimate checkIdentifiable(Estimate e, const Array& a, const Measurements& m, const Options& o) {
  if (e.status != Status::Ok) return e;
  const bool gainUnknown = !o.gain.has_value();
  const Eigen::MatrixXd J =
      idealLogJacobian(a, o.model, e.position, gainUnknown, [&](std::size_t i, std::size_t j) { return m.usable(i, j); });
  if (clearlyFullRank(J)) return e;
  const double rs = relativeSingularValue(J);
  if (rs >= kRankThreshold) return e;
  const auto why = layoutSymmetry(a, gainUnknown);
  return Estimate::fail(Status::Unidentifiable, (why ? *why + "; " : std::string()) + rankDeficiencyNote("model", rs));
}

LayoutIdentifiability layoutIdentifiability(const Array& a, ForwardModel model, bool gainUnknown, const std::vector<Vec3>& positions) {
  LayoutIdentifiability li;
  if (auto why = layoutSymmetry(a, gainUnknown)) {
    li.identifiable = false;
    li.reason = *why;
    return li;
  }
  const auto all = [&a](std::size_t e, std::size_t r) { return a.measures(e, r); };
  std::optional<Vec3> first;
  for (const auto& p : positions) {
    const double rs = relativeSingularValue(idealLogJacobian(a, model, p, gainUnknown, all));
    ++li.checked;
    li.worstRelativeSingularValue = std::min(li.worstRelativeSingularValue, rs);
    if (rs < kRankThreshold) {
      ++li.rankDeficient;
      if (!first) first = p;
    }
  }
  if (li.rankDeficient > 0) {
    li.identifiable = false;
    char buf[160];
    std::snprintf(buf, sizeof buf, "the model's Jacobian is rank-deficient at %zu of %zu positions (first at %.6g, %.6g, %.6g m)",
                  li.rankDeficient, li.checked, first->x(), first->y(), first->z());
    li.reason = buf;
  }
  return li;
}

}  // namespace glint::localizer
