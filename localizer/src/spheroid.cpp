// la Cour-Harbo's spheroid and sphere intersection methods (000, Sections V-VIII).
//
// Every non-degenerate triangle of sensors gives an intersection curve (eq. 14 / 15) of the
// unknown scale c = sqrt(g) (its r = c / (2 gamma_T)). With a known gain the curves are
// evaluated at that c. With an unknown gain (Section VIII leaves the method open) glint
// chooses the c at which the triangles' points agree best:
//     c* = argmin_c  sum_T |X_T(c) - mean_T X_T(c)|^2
// over the range of c where the largest number of triangles is admissible (Lemma 4), using
// every such triangle; the estimate is the mean of their points at c*. The minimisation is a
// scan in log c followed by golden-section refinement. This is robust in the sense that an
// inadmissible triangle is left out instead of failing the estimate.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "glint/localizer/frame.h"
#include "glint/localizer/methods.h"
#include "glint/localizer/triangle.h"

namespace glint::localizer {

namespace {

struct TriCurve {
  Triangle tri;
  IntersectionCurve curve;
  std::optional<std::pair<double, double>> cRange;  // admissible c = 2 gamma sqrt(u)
  Vec3 localAt(double c) const {  // plane-frame point at scale c
    const double r = c / (2 * tri.gamma);
    return tri.toWorld(curve.pointClamped(r * r));
  }
};

struct Spread {
  Vec3 mean;
  double sumSq;
};

Spread spreadAt(const std::vector<const TriCurve*>& set, double c) {
  Vec3 mean = Vec3::Zero();
  std::vector<Vec3> pts;
  pts.reserve(set.size());
  for (const auto* t : set) pts.push_back(t->localAt(c));
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double s = 0;
  for (const auto& p : pts) s += (p - mean).squaredNorm();
  return {mean, s};
}

// The curve of every triangle of sensors (plane coordinates s) whose three pairs are measured,
// with its admissible range of c; `anyTriangle` tells whether any triple was not collinear.
std::vector<TriCurve> triangleCurves(const std::vector<Vec2>& s, const PairW& w, bool selfPairs, bool& anyTriangle) {
  const std::size_t n = s.size();
  std::vector<TriCurve> curves;
  anyTriangle = false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        auto tri = Triangle::make(s[i], s[j], s[k], {int(i), int(j), int(k)});
        if (!tri) continue;
        anyTriangle = true;
        const auto P = tri->pqs[0], Q = tri->pqs[1], S = tri->pqs[2];
        Eigen::Vector3d v;
        if (selfPairs) v = Eigen::Vector3d(w.directed(P, P), w.directed(Q, Q), w.directed(S, S));
        else v = Eigen::Vector3d(w.combined(P, Q), w.combined(Q, S), w.combined(P, S));
        if (!v.allFinite()) continue;
        TriCurve tc{*tri, selfPairs ? sphereCurve(*tri, v) : spheroidCurve(*tri, v), std::nullopt};
        if (auto u = tc.curve.admissibleU()) {
          tc.cRange = std::make_pair(2 * tri->gamma * std::sqrt(u->first), 2 * tri->gamma * std::sqrt(u->second));
        }
        curves.push_back(tc);
      }
  return curves;
}

// The gain c (and its triangles) of least spread over the regions of equally many admissible
// triangles: a scan of 96 steps in ln c on each region, then golden section around its best
// point.
std::pair<double, std::vector<const TriCurve*>> leastSpreadGain(const std::vector<TriCurve>& curves,
                                                                const std::map<std::vector<int>, std::pair<double, double>>& regions) {
  double bestF = std::numeric_limits<double>::infinity(), bestC = 0;
  std::vector<const TriCurve*> bestSet;
  for (const auto& [idx, range] : regions) {
    std::vector<const TriCurve*> set;
    for (int k : idx) set.push_back(&curves[static_cast<std::size_t>(k)]);
    const double l0 = std::log(range.first), l1 = std::log(range.second);
    auto F = [&](double l) { return spreadAt(set, std::exp(l)).sumSq; };
    const int nScan = 96;
    int bi = 0;
    double bf = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= nScan; ++i) {
      const double f = F(l0 + (l1 - l0) * i / nScan);
      if (f < bf) bf = f, bi = i;
    }
    // Golden section on the bracket around the best scan point.
    double a0 = l0 + (l1 - l0) * std::max(0, bi - 1) / nScan, b0 = l0 + (l1 - l0) * std::min(nScan, bi + 1) / nScan;
    const double g = (std::sqrt(5.0) - 1) / 2;
    double x1 = b0 - g * (b0 - a0), x2 = a0 + g * (b0 - a0), f1 = F(x1), f2 = F(x2);
    for (int it = 0; it < 200 && (b0 - a0) > 1e-15 * std::max(1.0, std::abs(a0)); ++it) {
      if (f1 <= f2) {
        b0 = x2, x2 = x1, f2 = f1, x1 = b0 - g * (b0 - a0), f1 = F(x1);
      } else {
        a0 = x1, x1 = x2, f1 = f2, x2 = a0 + g * (b0 - a0), f2 = F(x2);
      }
    }
    const double lbest = f1 <= f2 ? x1 : x2;
    const double fb = std::min({f1, f2, bf});
    if (fb < bestF) {
      bestF = fb;
      bestC = std::exp(fb == bf && bf < std::min(f1, f2) ? l0 + (l1 - l0) * bi / nScan : lbest);
      bestSet = set;
    }
  }
  return {bestC, bestSet};
}

Estimate triangleMethod(const Array& a, const Measurements& m, const Options& o, bool selfPairs) {
  const std::size_t n = a.size();
  if (n < 3) return Estimate::fail(Status::Insufficient, "fewer than three sensors");
  const PlaneFrame frame = PlaneFrame::of(a);
  if (!frame.planar) return Estimate::fail(Status::Degenerate, "the array is not planar");
  if (frame.collinear) return Estimate::fail(Status::Degenerate, "the sensors are collinear");
  const PairW w = PairW::of(m, o.noise);
  std::vector<Vec2> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = frame.toLocal(a.sensor(i)).head<2>();

  bool anyTriangle = false;
  const std::vector<TriCurve> curves = triangleCurves(s, w, selfPairs, anyTriangle);
  if (!anyTriangle) return Estimate::fail(Status::Degenerate, "every triple of sensors is collinear");
  if (curves.empty()) return Estimate::fail(Status::Insufficient, "no triangle has a usable reading on each of its pairs");

  auto finish = [&](const std::vector<const TriCurve*>& set, double c) {
    const Spread sp = spreadAt(set, c);
    Estimate e;
    e.status = Status::Ok;
    e.position = frame.toWorld(sp.mean);
    e.scale = c * c;
    e.residual = std::sqrt(sp.sumSq / static_cast<double>(set.size()));
    if (!e.position.allFinite()) return Estimate::fail(Status::Failed, "non-finite estimate");
    return e;
  };

  if (o.gain) {
    const double c = std::sqrt(*o.gain);
    std::vector<const TriCurve*> set;
    for (const auto& t : curves)
      if (t.cRange && c >= t.cRange->first * (1 - 1e-12) && c <= t.cRange->second * (1 + 1e-12)) set.push_back(&t);
    if (set.empty()) return Estimate::fail(Status::Inadmissible, "no triangle's curve is real at the known gain");
    Estimate e = finish(set, c);
    if (e.status == Status::Ok) e.scale = *o.gain;  // as given (c * c may differ in the last bit)
    return e;
  }

  // Unknown gain: needs at least two triangles (four sensors).
  if (curves.size() < 2) return Estimate::fail(Status::Insufficient, "an unknown gain needs four or more sensors");
  double ccSpread = 0;
  for (const auto& t1 : curves)
    for (const auto& t2 : curves) ccSpread = std::max(ccSpread, (t1.tri.circumcentre - t2.tri.circumcentre).norm());
  if (ccSpread <= 1e-9 * a.diameter()) {
    return Estimate::fail(Status::Degenerate, "the circumcentres of all triangles coincide (000 Section IX.A): r is not determined");
  }
  // Elementary segments of c between the endpoints of the admissible intervals, with the
  // set of triangles admissible on each.
  std::vector<double> ends;
  double finiteMax = 0;
  for (const auto& t : curves)
    if (t.cRange) {
      ends.push_back(t.cRange->first);
      if (std::isfinite(t.cRange->second)) finiteMax = std::max(finiteMax, t.cRange->second);
    }
  if (ends.empty()) return Estimate::fail(Status::Inadmissible, "no triangle's curve is real for any gain");
  const double cap = std::max(finiteMax, *std::max_element(ends.begin(), ends.end())) * 10.0;
  for (const auto& t : curves)
    if (t.cRange) ends.push_back(std::min(t.cRange->second, cap));
  std::sort(ends.begin(), ends.end());
  std::size_t best = 0;
  std::map<std::vector<int>, std::pair<double, double>> regions;  // set -> [lo, hi]
  for (std::size_t i = 0; i + 1 < ends.size(); ++i) {
    const double lo = ends[i], hi = ends[i + 1];
    if (!(hi > lo)) continue;
    const double mid = std::sqrt(lo * hi);
    std::vector<int> set;
    for (std::size_t k = 0; k < curves.size(); ++k)
      if (curves[k].cRange && mid >= curves[k].cRange->first && mid <= curves[k].cRange->second) set.push_back(int(k));
    if (set.size() < best) continue;
    if (set.size() > best) {
      best = set.size();
      regions.clear();
    }
    auto it = regions.find(set);
    if (it == regions.end()) regions[set] = {lo, hi};
    else it->second = {std::min(it->second.first, lo), std::max(it->second.second, hi)};
  }
  if (best < 2) return Estimate::fail(Status::Inadmissible, "fewer than two triangles are admissible at any common gain");

  const auto [bestC, bestSet] = leastSpreadGain(curves, regions);
  return finish(bestSet, bestC);
}

}  // namespace

Estimate locateSpheroid(const Array& a, const Measurements& m, const Options& o) { return triangleMethod(a, m, o, false); }
Estimate locateSphere(const Array& a, const Measurements& m, const Options& o) { return triangleMethod(a, m, o, true); }

}  // namespace glint::localizer
