#pragma once
// Monte Carlo light transport from the emitters' cos^m cones to the receivers.
//
// Power reported by receiver j for emitter k, with the object at one sweep position:
//   P_kj = direct_kj + specular_kj + diffuse_kj
// - direct: the straight line from emitter to receiver, I_k(theta) resp_j A_j cos^n(phi) / d^2,
//   when the object does not block it (deterministic).
// - specular (material mirror): deterministic connections.
//     analytic sphere: the glint point g (where the reflection law holds in the plane of
//     centre, emitter and receiver; found by bracketed root finding), with the astigmatic
//     ray-tube spreading of a convex mirror:
//       E_n = rho I(theta_e) / d1^2 * d_t d_s / ((d_t + d2)(d_s + d2)),
//       1/d_t = 1/d1 + 2/(R cos i),  1/d_s = 1/d1 + 2 cos i / R,
//     P = resp A E_n cos^n(phi);
//     planar facets (disc, polyhedra, mesh triangles): the image-source construction,
//       P = rho I(theta_e) resp A cos^n(phi) / |y - e'|^2, e' the emitter mirrored in the facet,
//       when the reflection point lies inside the facet and both legs are unoccluded.
// - diffuse (lambert, phong, cone): emitter samples drawn uniformly over the cone that holds
//   the object's bounding sphere (flux weight I(omega)/pdf; directions outside miss the object
//   and carry nothing when nothing else is in the scene), traced with Embree; at every bounce
//   a next-event connection to each receiver (a point drawn on its aperture disc),
//   f cos(theta_o) resp A cos^n(phi) / d^2 with a shadow ray, combined by multiple importance
//   sampling (balance heuristic) with BRDF-sampled rays that hit the aperture; paths continue
//   by BRDF sampling; Russian roulette with survival 1/2 after max_bounces (unbiased).
// Emitter discs (radius > 0) are sampled uniformly over their area in the diffuse and glint
// estimators; the direct and image-source terms use the emitter centre.
// - bidirectional (TraceOptions::bidirectional; scenes whose surfaces are all reciprocal and
//   diffuse, scenes::bidirectionalObstacle): receiver j also starts paths of its own, a point
//   uniform on its aperture (pdf 1/A) and a direction drawn as the emitters draw theirs: a
//   uniform cone towards the object's bounding sphere, mixed half and half with directions in
//   proportion to the response (cos^n or its datasheet pattern) when the board can be reached,
//   the response alone from inside the sphere; throughput resp A R(w) / pdf(w), traced by BRDF sampling
//   with the same Russian roulette; at every vertex x a connection to each emitter k (a point
//   uniform on its disc), f cos(theta_x) I_k(w_ex) / d^2 with a shadow ray. A path e, x_1..x_m, y
//   is then made by three strategies: the emitter's next-event connection (area density
//   p_e(x_1) prod_i p_B(x_i -> x_i+1) / A), its BRDF-sampled ray hitting the aperture, and the
//   receiver's connection (p_r(x_m) prod_i p_B(x_i+1 -> x_i) / A, the BRDF pdfs of the path
//   read backwards); each strategy's contribution carries its balance-heuristic weight (Veach
//   1997, ch. 10, eq. 10.9 with n_s = 1: the emitter and the receiver draw the same budget),
//   the weights computed from the same vertices by both sides, so they sum to 1 on every path
//   and the estimate stays unbiased whichever side stopped first. (The roulette's survival
//   factors are the same for both connections of an m-vertex path and cancel; the aperture
//   hit keeps its weight relative to the emitter's connection, p_B / p_L, as without the
//   receiver side.) The pair's power adds the receiver-side mean, its variance the receiver
//   side's (independent streams, optics/streams.h).
// Standard errors: with scrambled Sobol' points (TraceOptions::sampler, optics/sobol.h), that
// of the independent batch means (BatchPlan); with independent draws, the sample standard
// deviation of the per-sample contributions / sqrt(N); deterministic terms have none.
// Randomness: one PCG stream per (seed, position, emitter, batch), which also seeds the
// batch's scrambles: the result does not depend on the thread count.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "glint/optics/sobol.h"
#include "glint/scenes/build.h"
#include "glint/scenes/surface.h"
#include "glint/scenes/scene_desc.h"

namespace glint::raytrace {

// Benchmarks (TraceOptions::replay): the Embree queries of one traced position, replayed
// through a bare rtcIntersect1 / rtcOccluded1 loop on the same scene.
struct QueryReplay {
  std::size_t queries = 0, occlusionQueries = 0, hits = 0;
  std::size_t mismatches = 0;  // replayed queries whose hit differs from the traced one (0: faithful)
  double replaySeconds = 0;  // the bare loop over the recorded queries (the least of three)
};

struct TraceOptions {
  std::int64_t samples = 100000;  // the budget per (position, emitter)
  // > 0: stop adding fixed-size batches once every receiver of the emitter has a relative
  // standard error at or below this (receivers that see nothing count as reached), or the
  // budget is spent. Batch b of (position, emitter) draws from its own stream
  // (seed, position, emitter, b + 1), so the batches do not depend on timing or threads.
  double targetRelError = 0.0;
  std::int64_t batchSize = 4096;
  // The Monte Carlo draws (optics/sobol.h): padded Owen-scrambled Sobol' points, an independent
  // randomisation per batch, standard errors from the spread of the batch means (BatchPlan); or
  // independent PCG draws, standard errors from the spread of the samples.
  optics::SampleStream::Kind sampler = optics::SampleStream::Kind::Sobol;
  int maxBounces = 4;
  std::uint64_t seed = 1;
  int threads = 0;  // 0: all hardware threads
  int mapResolution = 0;  // > 0: also the sensor-plane irradiance maps (MapGrid)
  bool objectMaps = false;  // also the flux arriving on each cell of the object (ObjectCells)
  // Mesh objects: instance one prototype BVH at every position (On), rebuild the scene for
  // each position (Off), or choose by the cost model (Auto; instancingPays).
  enum class Instancing { Auto, On, Off } instancing = Instancing::Auto;
  // Also trace paths from the receivers and weigh both sides by multiple importance sampling
  // (the bidirectional estimator above; InternalError for a scene bidirectionalObstacle refuses
  // or with objectMaps). The relative-error target then applies to each side's share.
  bool bidirectional = false;
  // Tests: the bidirectional estimator with its weights set to the receiver's connection alone
  // (1 where it can make the path, the emitter side's Monte Carlo weighted 0, its deterministic
  // terms kept, its paths not traced; no energy budget): the receiver side as an estimator by itself.
  bool receiverSideOnly = false;
  // Fault injection (tests): with k > 0, the launch throughput of every k-th Monte Carlo
  // sample of each (position, emitter), counting from the first, is NaN (and of each
  // (position, receiver) of the bidirectional estimator's receiver side).
  std::int64_t faultNonFiniteEvery = 0;
  // Fault injection (tests): every deterministic term (direct link, cover crosstalk, glints,
  // image sources) is NaN.
  bool faultNonFiniteTerms = false;
  // Benchmarks, with threads = 1: record every Embree query of a simulate() call and replay
  // them on its scene before it is released (the replay is not part of the call's result).
  QueryReplay* replay = nullptr;
};

// The batches of one (position, emitter), each its own stream (seed, position, emitter, b + 1).
// Independent draws: batches of batchSize, the last one partial. Sobol': the budget split
// into batches of nearly equal size (they differ by at most one sample), at most batchSize
// each and at least kMinBatches of them (fewer only when the budget is smaller, with one
// sample each); the relative-error target is checked from the kMinBatches-th batch on. The
// standard error of K batch means has K - 1 degrees of freedom: PairPower::stderr_W is it
// times studentFactor95(K - 1), so that power +- 1.96 stderr_W is a 95 % interval (the
// factor is 1.041 at K = 32, 1.0 in the limit).
struct BatchPlan {
  static constexpr std::int64_t kMinBatches = 32;
  std::int64_t budget = 1, batchSize = 1;  // Independent: the batch size
  std::int64_t count = 1, base = 1, extra = 0;  // Sobol': count batches, the first `extra` of base + 1
  bool equal = false;
  std::int64_t minBatchesToStop = 1;
  static BatchPlan of(const TraceOptions& o);
  // The size of batch b when `drawn` samples have been drawn before it.
  std::int64_t size(std::uint64_t b, std::int64_t drawn) const {
    return equal ? base + (std::int64_t(b) < extra ? 1 : 0) : std::min(batchSize, budget - drawn);
  }
};

// t_(dof, 0.975) / z_0.975: Student's 95 % quantile over the normal one (1 for dof < 1).
double studentFactor95(std::int64_t dof);

// The instancing cost model (docs/physics.md, "Instancing"). Rebuilding a position's scene
// costs a BVH build, beta(T) T seconds for T triangles; instancing one prototype costs the
// two-level traversal, a fraction of the tracing: phi seconds per emitter sample. Instancing
// pays when beta(T) T >= phi S E (S samples per emitter, E emitters). beta and phi are fitted
// on this project's 2-core machine to `bench/instancing.sh` (icospheres of 1280 to 1.3 M
// triangles and the hand, one thread; medians of three): beta = 2.0e-6 s below Scene's
// compact threshold (high-quality build; measured 1.8-2.6e-6), 0.35e-6 s at and above it
// (compact, medium quality; 0.35-0.36e-6), phi = 1.5e-7 s (0.8-4.3e-7, growing with T). The
// modelled crossover is within a factor 1.6 of the measured one from 2314 to 327680
// triangles (3 at 1.3 M, where the model instances up to 0.76 M samples per emitter against
// 0.26 M measured). The prototype's own build, paid once per sweep, is left out.
struct InstancingCost {
  static constexpr double kBuildSecondsPerTriangle = 2.0e-6;
  static constexpr double kCompactBuildSecondsPerTriangle = 0.35e-6;
  static constexpr double kInstanceSecondsPerEmitterSample = 1.5e-7;
  static constexpr std::size_t kCompactTriangles = 200000;  // Scene::commit's compact layout from here
};
bool instancingPays(std::size_t triangles, std::int64_t samples, std::size_t emitters);

// The sensor plane's irradiance map grid over scenes::sensorPlaneRect: the board's rectangle,
// or without a board the sensors' bounding rectangle with half its size added on every side
// (at least 2 cm).
// Pixel (i, j) (row i along v, column j along u) is centred at
// origin + (j + 1/2) / res * width * u + (i + 1/2) / res * height * v.
struct MapGrid {
  int res = 0;
  Vec3 origin = Vec3::Zero(), u = Vec3::UnitX(), v = Vec3::UnitY(), normal = Vec3::UnitZ();
  double width = 0, height = 0;
  static MapGrid of(const scenes::SceneDesc& scene, int res);
};

// The cells of the object that PositionPowers::objectMaps accumulates into. An analytic
// sphere: nTheta x nPhi latitude-longitude cells about its centre in world axes, cell
// i * nPhi + j holding the directions with polar angle (from +z) in [i, i + 1) pi / nTheta and
// azimuth (from +x towards +y) in [j, j + 1) 2 pi / nPhi; its area is exactly
// R^2 (cos theta_i - cos theta_i+1) 2 pi / nPhi. A mesh object (polyhedra, disc, mesh files):
// its triangles, in the mesh's order.
struct ObjectCells {
  bool sphere = false;
  int nTheta = 0, nPhi = 0;
  std::size_t count = 0;
  static ObjectCells of(const scenes::ObjectGeometry& g, int nTheta = 32, int nPhi = 64);
  // The sphere's cell of a direction from its centre (need not be unit).
  std::size_t cellOf(const Vec3& fromCentre) const;
  // A cell's area on the sphere of radius r, or a mesh triangle's area (the mesh in metres).
  double area(std::size_t cell, double r, const scenes::TriangleMesh& mesh) const;
};

// Per emitter, with TraceOptions::objectMaps: the flux (W) that arrives at each object cell
// (emitted light and light reflected by the board, the window or the object itself), by the
// Monte Carlo estimator of diffuse materials; deterministic (mirror) estimators leave it
// empty. incident2 is the per-sample second moment (W^2) for standard errors,
// sqrt((incident2 - incident^2) / (samples - 1)). absorbed and reflected: what the object's
// BRDF absorbed and sent on of it; at every object vertex arrived = absorbed + reflected, so
// the cells' sum equals absorbed + reflected (energy conservation of the accumulator).
struct ObjectMap {
  std::vector<double> incident, incident2;
  // Per receiver (empty for lone emitters' rows), per cell: the Monte Carlo part of the pair's
  // power whose last reflection was on that cell (W); its sum over the cells is the pair's
  // Monte Carlo power less what last reflected off the board or the window.
  std::vector<std::vector<double>> detected;
  double absorbed = 0, reflected = 0;
  std::int64_t samples = 0;
};

// Monte Carlo pairs: stderr_W is the standard error of the power, and with Sobol' points the
// batch means' standard error scaled to the normal quantile (BatchPlan): power +- 1.96 stderr_W
// is a 95 % interval either way. 0 for deterministic estimators.
struct PairPower {
  double power = 0, stderr_W = 0;
};

// Energy budget of the Monte Carlo paths (diffuse materials), W, summed over emitters:
// emitted = absorbed + escaped + detected. emitted is the emitters' total flux Phi; escaped
// counts what leaves the scene (including the flux outside the sampled cone) less what the
// receivers detected; absorbed includes the Russian-roulette balance (zero in expectation).
// The identity holds per sample by construction (a telescoping sum), so `closure` checks the
// bookkeeping: no path dropped, no NaN.
struct EnergyBudget {
  double emitted = 0, absorbed = 0, escaped = 0, detected = 0;
  bool valid = false;  // false for deterministic (mirror) estimators
  // Per sensor index (as emitter, and with the bidirectional estimator as receiver too): the
  // Monte Carlo samples that met a NaN or an infinity (in a
  // path's throughput, a connection, a BRDF weight), and the deterministic terms (direct link,
  // crosstalk, glint, image source) that were one. That value is dropped, never summed: the
  // path ends there, and the sample keeps what it had added while finite. Empty: none.
  std::vector<std::int64_t> nonFinite = {};
  // The Monte Carlo samples drawn: runs (position and emitter, or with the bidirectional
  // estimator position and receiver, that drew any), their total, and the fewest and most of
  // one run (equal to simulation.samples unless a target relative error stopped runs early).
  std::int64_t sampleRuns = 0, samples = 0, samplesMin = 0, samplesMax = 0;
  void addRun(std::int64_t n) {
    if (n <= 0) return;
    samplesMin = sampleRuns ? std::min(samplesMin, n) : n, samplesMax = std::max(samplesMax, n);
    ++sampleRuns, samples += n;
  }
  void add(const EnergyBudget& o) {
    if (nonFinite.size() < o.nonFinite.size()) nonFinite.resize(o.nonFinite.size(), 0);
    for (std::size_t k = 0; k < o.nonFinite.size(); ++k) nonFinite[k] += o.nonFinite[k];
    if (o.sampleRuns > 0) {
      samplesMin = sampleRuns ? std::min(samplesMin, o.samplesMin) : o.samplesMin, samplesMax = std::max(samplesMax, o.samplesMax);
      sampleRuns += o.sampleRuns, samples += o.samples;
    }
    if (!o.valid) return;
    valid = true;
    emitted += o.emitted, absorbed += o.absorbed, escaped += o.escaped, detected += o.detected;
  }
  std::int64_t nonFiniteTotal() const {
    std::int64_t t = 0;
    for (const auto c : nonFinite) t += c;
    return t;
  }
  double closure() const { return emitted > 0 ? std::abs(emitted - absorbed - escaped - detected) / emitted : 0.0; }
};

// N x N pairs of one position, row-major (emitter, receiver).
struct PositionPowers {
  EnergyBudget budget;
  std::vector<PairPower> pairs;
  std::vector<std::int64_t> samplesUsed;  // per emitter (0 for deterministic estimators)
  std::vector<std::int64_t> receiverSamplesUsed;  // per receiver, with TraceOptions::bidirectional
  std::int64_t rays = 0;                  // intersection + occlusion queries made
  // With mapResolution > 0: per emitter, res x res reflected irradiance (W/m^2, row-major) on
  // the sensor plane: light that left the object (or board) after at least one reflection.
  std::vector<std::vector<double>> maps;
  std::vector<ObjectMap> objectMaps;  // per emitter, with TraceOptions::objectMaps
};

// `glint bench trace`: (a) the simulator's ray throughput on position 0 of the scene and
// (b) a bare loop of rtcIntersect1 on the same Embree scene with as many rays, drawn the
// same way (the emitter cones towards the object's bounding sphere), both with `threads`.
// Time to precision of a traced position: per pair, CPU seconds x (stderr / power)^2, which
// does not depend on the sample count (the variance falls as 1/N), so cost / 1e-4 is the
// time to a 1 % relative standard error. Pairs with no Monte Carlo error (stderr 0: the
// deterministic estimators of mirrors) are left out.
struct PrecisionCost {
  std::size_t pairs = 0, selfPairs = 0;  // the pairs with a Monte Carlo error; of them (e, e)
  double medianSelfCost = 0;             // the median over the self pairs, s
  double medianCost = 0;                 // the median over all of them, s
  double worstCost = 0;                  // the largest over all pairs, s
  std::string worstPair;                 // "E -> R"
};

// Every time is the least of three runs after a warm-up (benchTrace).
struct TraceBench {
  std::int64_t rays = 0;
  double traceRaysPerS = 0, rawRaysPerS = 0, efficiency = 0;  // efficiency: see replay below
  double traceRaysPerS1 = 0;  // the simulator with one thread
  // Rebuilding the scene per position (what the sweep does) against tracing one position.
  double buildSecondsPerPosition = 0, traceSecondsPerPosition = 0;
  double instanceSecondsPerPosition = 0;  // the same scene with the object instanced
  double traceSecondsPerPositionRebuilt = 0;  // tracing a rebuilt (not instanced) scene
  // The queries of one position at one thread, replayed bare: efficiency = replay time /
  // trace time (1 = glint adds nothing to Embree's own work).
  QueryReplay replay;
  std::int64_t replayPaths = 0;         // the Monte Carlo paths of that position (all emitters)
  double traceSecondsPerPosition1 = 0;  // the same position traced by one thread
  PrecisionCost precision;              // of that one-thread trace
  // The same position traced by one thread with independent draws (TraceOptions::sampler):
  // the baseline of the scrambled Sobol' points' gain, precision / precisionIndependent. With
  // Sobol' points the cost falls with the sample count (the variance falls faster than 1/N),
  // so the gain holds for the bench's --samples.
  PrecisionCost precisionIndependent;
  // Its time: the same estimators on PCG draws, so that the scrambled points' own cost is
  // traceSecondsPerPosition1 - traceSecondsPerPositionIndependent1.
  double traceSecondsPerPositionIndependent1 = 0;
  // The same position traced by one thread with the bidirectional estimator
  // (TraceOptions::bidirectional), when the scene allows it; otherwise why not
  // (scenes::bidirectionalObstacle).
  PrecisionCost precisionBidirectional;
  std::string bidirectionalObstacle;
  double bareLoopRatio = 0;  // traceRaysPerS / rawRaysPerS: rawRaysPerS's loop generates its own rays
};
TraceBench benchTrace(const scenes::SceneDesc& scene, std::int64_t samples, int threads);
// PrecisionCost of `pp`, traced in `seconds` of one thread.
PrecisionCost precisionCost(const scenes::SceneDesc& scene, const PositionPowers& pp, double seconds);

class Transport {
public:
  Transport(const scenes::SceneDesc& desc, const scenes::ObjectGeometry& geometry, TraceOptions options);
  ~Transport();
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  PositionPowers simulate(std::size_t positionIndex, const Vec3& position) const;
  // Several positions at once (indices first, first + 1, ...), in parallel; the same results
  // as simulate() one by one.
  std::vector<PositionPowers> simulateBlock(std::size_t first, const std::vector<Vec3>& positions) const;

  struct Impl;  // the transport's state (transport.cpp)

private:
  PositionPowers simulateHere(std::size_t positionIndex, const Vec3& position) const;  // in the current arena
  // Embree intersects in float (6e-8 of the coordinates) and the ray offsets grow with the
  // coordinates, so a scene far from the origin is traced in a frame moved by m_origin: the
  // sensors' centroid rounded to whole metres (zero, and no copies, for a scene within half
  // a metre of the origin). m_desc and m_geom are the moved scene and geometry when it is not
  // zero. Powers, maps and budgets do not depend on the frame.
  Vec3 m_origin = Vec3::Zero();
  std::shared_ptr<const scenes::SceneDesc> m_desc;
  std::shared_ptr<const scenes::ObjectGeometry> m_geom;
  std::unique_ptr<Impl> m_impl;
};

// The glint point on a sphere (scenes/surface.h), used by the mirror estimator.
using scenes::sphereGlintPoint;

// A point-to-point connection through a plane-parallel slab of index n (Snell at both faces):
// the start point `a` above the slab's near face, the end point `b` beyond its far face, `tg`
// of glass in between (for k internal reflections, tg = (2k + 1) thickness), D the distance
// between the points across the slab normal. theta is the angle of the path in air to the
// normal, and g the irradiance normal to the arriving ray per unit radiant intensity sent
// along the path, g = dOmega / dA_perp = sin(theta) / (D dD/dtheta cos(theta)) with
// D(theta) = (a + b) tan(theta) + tg tan(theta_t): the straight-line 1/d^2 when tg = 0.
struct SlabPath {
  double theta = 0, g = 0;
};
SlabPath slabPath(double a, double b, double tg, double D, double n);

// Blocks of kRaytraceBlock positions are the unit of the sweeps (studies/sweep.h: journal,
// MPI); the results do not depend on the blocking.
inline constexpr std::size_t kRaytraceBlock = 4;

}  // namespace glint::raytrace
