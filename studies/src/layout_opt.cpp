#include "glint/studies/layout_opt.h"

#include <nlopt.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/optics/rng.h"
#include "glint/optics/streams.h"
#include "glint/studies/files.h"

namespace glint::studies {

double Polygon::signedDistance(const Vec2& p) const {
  // Distance to the nearest edge, positive when p is inside (even-odd rule).
  double d = std::numeric_limits<double>::infinity();
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    const Vec2 &a = v[j], &b = v[i];
    const Vec2 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    d = std::min(d, (p - (a + t * ab)).norm());
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x())) inside = !inside;
  }
  return inside ? d : -d;
}

Vec2 Polygon::bboxMin() const {
  Vec2 m = v.front();
  for (const auto& p : v) m = m.cwiseMin(p);
  return m;
}
Vec2 Polygon::bboxMax() const {
  Vec2 m = v.front();
  for (const auto& p : v) m = m.cwiseMax(p);
  return m;
}

namespace {

// Twice the signed area of (a, b, c): > 0 counter-clockwise, 0 collinear (exact arithmetic on
// the parsed doubles' products, as the orientation predicates of a simple-polygon test).
double orient(const Vec2& a, const Vec2& b, const Vec2& c) { return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x(); }

// c on the closed segment [a, b], given orient(a, b, c) == 0.
bool onSegment(const Vec2& a, const Vec2& b, const Vec2& c) {
  return std::min(a.x(), b.x()) <= c.x() && c.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= c.y() &&
         c.y() <= std::max(a.y(), b.y());
}

bool segmentsMeet(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const double d1 = orient(q1, q2, p1), d2 = orient(q1, q2, p2), d3 = orient(p1, p2, q1), d4 = orient(p1, p2, q2);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  return (d1 == 0 && onSegment(q1, q2, p1)) || (d2 == 0 && onSegment(q1, q2, p2)) || (d3 == 0 && onSegment(p1, p2, q1)) ||
         (d4 == 0 && onSegment(p1, p2, q2));
}

// Why the closed polygon v is not simple ("" when it is): a repeated vertex, two edges that
// meet other than at their shared vertex, or an edge that folds back onto the next. Inside
// and outside (Polygon::signedDistance) mean nothing for an outline that crosses itself.
std::string selfIntersection(const std::vector<Vec2>& v) {
  const std::size_t n = v.size();
  auto vertex = [](std::size_t i) { return "vertex " + std::to_string(i + 1); };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n, k = (i + 2) % n;
    if (v[i] == v[j]) return vertex(j) + " repeats " + vertex(i);
    if (orient(v[i], v[j], v[k]) == 0 && (v[j] - v[i]).dot(v[k] - v[j]) < 0) return "the outline folds back at " + vertex(j);
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // adjacent through the closing edge
      if (segmentsMeet(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]))
        return "the outline crosses itself (the edge from " + vertex(i) + " meets the edge from " + vertex(j) + ")";
    }
  return "";
}

}  // namespace

Polygon parsePolygon(const std::string& text, double unit_m, const std::string& flag) {
  Polygon poly;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ';');) {
    const auto comma = item.find(',');
    // Blanks may stand around each number.
    auto number = [&](std::string s) {
      s.erase(s.find_last_not_of(' ') + 1);
      return finiteNumber(s);
    };
    const auto x = comma == std::string::npos ? std::nullopt : number(item.substr(0, comma));
    const auto y = comma == std::string::npos ? std::nullopt : number(item.substr(comma + 1));
    if (!x || !y) throw InputError(flag + " " + text + ": expected \"x1,y1;x2,y2;x3,y3...\" (bad vertex \"" + item + "\")");
    poly.v.emplace_back(*x * unit_m, *y * unit_m);
    // The scene's range of positions (docs/scene-format.md): the layout written inside the
    // board must load again.
    if (!(poly.v.back().cwiseAbs().maxCoeff() <= 1e6))
      throw InputError(flag + " " + text + ": vertex " + std::to_string(poly.v.size()) + " (" + item +
                       ") is out of range (components must be within 1e6 m, got " + num(poly.v.back().cwiseAbs().maxCoeff()) + " m)");
  }
  if (poly.v.size() > 3 && poly.v.back() == poly.v.front()) poly.v.pop_back();  // closed by repeating the first vertex
  if (poly.v.size() < 3) throw InputError(flag + " " + text + ": a polygon needs at least 3 vertices");
  // A crossing outline first: a bow tie's signed area cancels, but "no area" would mislead.
  if (const std::string why = selfIntersection(poly.v); !why.empty()) throw InputError(flag + " " + text + ": " + why);
  double area = 0;
  for (std::size_t i = 0, j = poly.v.size() - 1; i < poly.v.size(); j = i++)
    area += poly.v[j].x() * poly.v[i].y() - poly.v[i].x() * poly.v[j].y();
  if (!(std::abs(area) > 0)) throw InputError(flag + " " + text + ": the polygon has no area");
  return poly;
}

namespace {

struct Ctx {
  const Polygon* board;
  const LayoutObjectiveFn* objective;
  double minSpacing;
  std::size_t n;
  int evaluations = 0;
};

std::vector<Vec2> unpack(const double* x, std::size_t n) {
  std::vector<Vec2> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = Vec2(x[2 * i], x[2 * i + 1]);
  return s;
}

double objectiveThunk(unsigned n2, const double* x, double*, void* data) {
  auto* c = static_cast<Ctx*>(data);
  ++c->evaluations;
  const double f = (*c->objective)(unpack(x, n2 / 2));
  // A non-finite objective (a singular Fisher matrix: coincident sensors) scores 1e30, far
  // above any layout's and small enough that COBYLA's linear models of it stay finite (at
  // 1e300 their differences overflow to inf and NaN, on which COBYLA never returns).
  return std::isfinite(f) ? f : 1e30;
}

// Constraints g <= 0: every point inside the board, every pair at least minSpacing apart.
void constraintsThunk(unsigned m, double* result, unsigned n2, const double* x, double*, void* data) {
  auto* c = static_cast<Ctx*>(data);
  const auto s = unpack(x, n2 / 2);
  unsigned k = 0;
  for (const auto& p : s) result[k++] = -c->board->signedDistance(p);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) result[k++] = c->minSpacing - (s[i] - s[j]).norm();
  GLINT_CHECK(k == m, "constraint count " << k << " != " << m);
}

bool feasible(const std::vector<Vec2>& s, const Polygon& b, double minSpacing, double slack = 0) {
  for (const auto& p : s)
    if (b.signedDistance(p) < -slack) return false;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if ((s[i] - s[j]).norm() < minSpacing) return false;
  return true;
}

}  // namespace

OptimizeResult optimizeLayout(const std::vector<Vec2>& initial, const Polygon& board, const LayoutObjectiveFn& objective,
                              const OptimizeOptions& o, const std::function<void(int, int, double)>& progress) {
  const std::size_t n = initial.size();
  Ctx ctx{&board, &objective, o.minSpacing, n};
  OptimizeResult best;
  best.initialObjective = objective(initial);
  best.best = initial;
  best.objective = std::numeric_limits<double>::infinity();
  if (feasible(initial, board, o.minSpacing)) best.objective = best.initialObjective, ++best.feasibleLayouts;
  const Vec2 lo = board.bboxMin(), hi = board.bboxMax();
  const double size = (hi - lo).norm();
  const unsigned m = unsigned(n + n * (n - 1) / 2);
  const std::vector<double> tol(m, 1e-9 * size);
  // Box bounds of every coordinate (the board's bounding box), and a layout packed into
  // NLopt's vector, clamped into the box.
  std::vector<double> lb(2 * n), ub(2 * n);
  for (std::size_t i = 0; i < n; ++i) lb[2 * i] = lo.x(), lb[2 * i + 1] = lo.y(), ub[2 * i] = hi.x(), ub[2 * i + 1] = hi.y();
  auto packClamped = [&](const std::vector<Vec2>& layout) {
    std::vector<double> x(2 * n);
    for (std::size_t i = 0; i < n; ++i)
      x[2 * i] = std::clamp(layout[i].x(), lo.x(), hi.x()), x[2 * i + 1] = std::clamp(layout[i].y(), lo.y(), hi.y());
    return x;
  };
  // Global stage: NLopt's ISRES (evolution strategy with stochastic ranking of the
  // constraints) seeded from o.seed; its result is one more start for the local stage.
  std::vector<Vec2> globalStart;
  if (o.globalEvaluations > 0) {
    nlopt_srand(static_cast<unsigned long>(o.seed));
    nlopt_opt opt = nlopt_create(NLOPT_GN_ISRES, unsigned(2 * n));
    std::vector<double> x = packClamped(initial);
    nlopt_set_lower_bounds(opt, lb.data());
    nlopt_set_upper_bounds(opt, ub.data());
    nlopt_set_min_objective(opt, objectiveThunk, &ctx);
    nlopt_add_inequality_mconstraint(opt, m, constraintsThunk, &ctx, tol.data());
    nlopt_set_maxeval(opt, o.globalEvaluations);
    nlopt_set_population(opt, unsigned(20 * (2 * n + 1)));
    double f = 0;
    nlopt_optimize(opt, x.data(), &f);
    nlopt_destroy(opt);
    globalStart = unpack(x.data(), n);
  }
  for (int start = 0; start <= o.restarts + (globalStart.empty() ? 0 : 1); ++start) {
    std::vector<Vec2> s0 = start == o.restarts + 1 ? globalStart : initial;
    if (start > 0 && start <= o.restarts) {
      // A random feasible layout: rejection sampling in the bounding box, stream (seed, start).
      optics::Rng rng(o.seed, std::uint64_t(start), 0, optics::streams::kLayoutStartBatch);
      bool ok = false;
      for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
        for (auto& p : s0) p = lo + Vec2(rng.uniform(), rng.uniform()).cwiseProduct(hi - lo);
        ok = feasible(s0, board, o.minSpacing);
      }
      if (!ok) continue;
    }
    std::vector<double> x = packClamped(s0);
    // COBYLA from this start, then twice more from where it stopped with a smaller trust
    // region (a rough objective stalls a single run early).
    for (const double stepFraction : {0.05, 0.01, 0.002}) {
      nlopt_opt opt = nlopt_create(NLOPT_LN_COBYLA, unsigned(2 * n));
      const std::vector<double> step(2 * n, stepFraction * size);
      nlopt_set_lower_bounds(opt, lb.data());
      nlopt_set_upper_bounds(opt, ub.data());
      nlopt_set_min_objective(opt, objectiveThunk, &ctx);
      nlopt_add_inequality_mconstraint(opt, m, constraintsThunk, &ctx, tol.data());
      nlopt_set_xtol_abs1(opt, 1e-7 * size);
      nlopt_set_maxeval(opt, o.maxEvaluations);
      nlopt_set_initial_step(opt, step.data());
      double f = 0;
      const nlopt_result rc = nlopt_optimize(opt, x.data(), &f);  // any outcome: the point reached is scored below
      nlopt_destroy(opt);
      if (o.trace) {
        char line[160];
        std::snprintf(line, sizeof line, "nlopt start %d step %g: result %d, f %g, evaluations %d", start, stepFraction, int(rc), f,
                      ctx.evaluations);
        o.trace(line);
      }
    }
    const std::vector<Vec2> s = unpack(x.data(), n);
    // Constraints hold to COBYLA's tolerance (1e-9 of the board's size).
    if (feasible(s, board, o.minSpacing - 1e-8 * size, 1e-8 * size)) {
      ++best.feasibleLayouts;
      const double fs = objective(s);
      if (fs < best.objective) best.objective = fs, best.best = s;
    }
    if (progress) progress(start, o.restarts, best.objective);
  }
  best.evaluations = ctx.evaluations;
  return best;
}

}  // namespace glint::studies
