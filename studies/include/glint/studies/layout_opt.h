#pragma once
// The layout optimiser of `glint layout optimize` and `glint paper ebrahimian`:
// N points inside a polygon with a minimum spacing, minimising any objective. An optional
// global stage (NLopt's ISRES, seeded with nlopt_srand(seed)), then NLopt's COBYLA (a
// derivative-free local method with inequality constraints, polished twice with smaller
// trust regions) from the given layout, from random feasible layouts drawn from PCG streams
// (seed, restart) and from the global stage's result. Single-threaded: deterministic for a
// seed.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "glint/optics/vec.h"

namespace glint::studies {

struct Polygon {
  std::vector<Vec2> v;  // vertices in order (either orientation), at least 3
  // Signed distance to the boundary: > 0 inside, < 0 outside.
  double signedDistance(const Vec2& p) const;
  Vec2 bboxMin() const;
  Vec2 bboxMax() const;
};
// "x1,y1;x2,y2;..." in the given unit (metres per unit), closed from the last vertex to the
// first (a last vertex that repeats the first is dropped): a simple polygon (no repeated
// vertex, no crossing edges); InputError naming `flag` otherwise.
Polygon parsePolygon(const std::string& text, double unit_m, const std::string& flag);

struct OptimizeOptions {
  double minSpacing = 0;
  std::uint64_t seed = 1;
  int restarts = 4;       // random starts besides the given layout
  int maxEvaluations = 400;  // per start of the local stage
  int globalEvaluations = 0; // > 0: first a global ISRES stage of this many evaluations
  std::function<void(const std::string&)> trace;  // NLopt's outcome of every local run (GLINT_DEBUG_NLOPT)
};

struct OptimizeResult {
  std::vector<Vec2> best;  // the given layout when no feasible layout scored a finite objective
  double objective = 0, initialObjective = 0;  // objective: infinite in that case
  int evaluations = 0;
  int feasibleLayouts = 0;  // the layouts scored that were inside the board with the spacing
};

using LayoutObjectiveFn = std::function<double(const std::vector<Vec2>&)>;
OptimizeResult optimizeLayout(const std::vector<Vec2>& initial, const Polygon& board, const LayoutObjectiveFn& objective,
                              const OptimizeOptions& options, const std::function<void(int, int, double)>& progress = {});

}  // namespace glint::studies
