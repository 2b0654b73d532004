// The floor of the emitter-side estimator on the lone Lambert sphere of `glint bench trace
// bench/scenes/sphere-lambert.toml`: the same estimator's arithmetic written as one straight
// loop for that one case, with none of the tracer's generality (no materials but Lambert, no
// board, window, maps, energy budget or finiteness checks). Per path: the scrambled Sobol'
// draws (optics::SampleStream), a uniform direction in the cone around the sphere weighted by
// the emitter's intensity over its pdf, the analytic hit, and a next-event connection to a
// uniform point on each receiver's aperture with the balance heuristic against cosine sampling
// (docs/physics.md, "Next-event connections"), and the cosine-sampled continuation, which
// leaves a convex object hit from outside and meets nothing but, at times, an aperture (the
// connections' MIS partner).
//
// `floor_ns_per_path` is the least time per path a scalar path engine could take on this
// scene; `glint bench trace` reports the replay's Embree time per query beside the tracer's
// time per path, so replay / floor bounds the efficiency any scalar engine can print on it.
// Before timing, the loop's powers are checked against the ray tracer's on the same scene
// (within 5 combined standard errors on every pair): the floor does all the estimator's work.
// `draws_ns_per_path` (BM_LambertSpherePathDraws) is the part of it the draws alone take.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "glint/optics/rng.h"
#include "glint/optics/sampling.h"
#include "glint/optics/sobol.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"

namespace {

using glint::Vec3;
using glint::optics::Frame;

struct FloorScene {
  glint::scenes::SceneDesc desc;
  Vec3 centre;
  double radius = 0, rho = 0;
};

FloorScene floorScene() {
  FloorScene f{glint::scenes::parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/bench/scenes/sphere-lambert.toml"), {}, 0, 0};
  f.centre = f.desc.positions.at(0);
  f.radius = f.desc.object.radius_m();
  f.rho = f.desc.material.reflectance;
  return f;
}

// The tracer's batches (independently scrambled Sobol' points each) and 50 of them per emitter,
// about glint bench trace's default 200000 samples.
const std::int64_t kBatch = glint::raytrace::TraceOptions{}.batchSize, kSamples = 50 * kBatch;

// The sums of one emitter's samples per receiver, and the batch means (the tracer's standard
// error: the spread of the batch means), batch-major.
struct FloorSums {
  std::vector<double> sum, batchMeans;
};

void floorPaths(const FloorScene& s, std::size_t k, FloorSums& out) {
  const auto& sensors = s.desc.sensors;
  const std::size_t n = sensors.size();
  const auto& em = sensors[k];
  const Vec3 e = em.emitterPosition(), toC = s.centre - e;
  const double dc = toC.norm(), cosMax = std::sqrt(1.0 - (s.radius / dc) * (s.radius / dc));
  const double conePdf = glint::optics::uniformConePdf(cosMax), fr = s.rho / glint::kPi;
  const Frame cone(toC / dc);
  std::vector<Frame> rxFrame;
  std::vector<double> rxRadius;
  for (const auto& r : sensors) rxFrame.emplace_back(r.normal), rxRadius.push_back(r.receiver.radius_m());
  out.sum.assign(n, 0.0), out.batchMeans.clear();
  std::vector<double> batch(n);
  for (std::int64_t first = 0, b = 0; first < kSamples; first += kBatch, ++b) {
    glint::optics::Rng rng(s.desc.simulation.seed, 0, k, std::uint64_t(b) + 1);
    glint::optics::SampleStream u(rng, glint::optics::SampleStream::Kind::Sobol);
    const std::int64_t m = std::min(kBatch, kSamples - first);
    std::fill(batch.begin(), batch.end(), 0.0);
    for (std::int64_t i = 0; i < m; ++i) {
      u.startSample(std::uint32_t(i));
      const double u1 = u.uniform(), u2 = u.uniform();
      const Vec3 w = cone.toWorld(glint::optics::sampleUniformCone(u1, u2, cosMax));
      const double beta = em.emitterIntensity(w) / conePdf;
      const Vec3 oc = e - s.centre;
      const double hb = oc.dot(w), disc = hb * hb - (oc.squaredNorm() - s.radius * s.radius);
      if (!(disc >= 0)) continue;
      const Vec3 nrm = (e + (-hb - std::sqrt(disc)) * w - s.centre).normalized();
      const Vec3 x = s.centre + s.radius * nrm;
      for (std::size_t j = 0; j < n; ++j) {
        const auto& rs = sensors[j];
        const glint::Vec2 q = glint::optics::sampleUniformDiscConcentric(u.uniform(), u.uniform()) * rxRadius[j];
        const Vec3 dv = rs.receiverPosition() + rxFrame[j].toWorld(Vec3(q.x(), q.y(), 0)) - x;
        const double d2 = dv.squaredNorm(), d = std::sqrt(d2);
        const Vec3 wo = dv / d;
        const double cosTheta = wo.dot(nrm), cosPhi = -rs.normal.dot(wo);
        if (cosTheta <= 0 || cosPhi <= 0) continue;
        const double A = rs.receiver.area_m2();
        const double pL = d2 / (A * cosPhi), pB = cosTheta / glint::kPi;
        batch[j] += pL / (pL + pB) * beta * fr * cosTheta * rs.receiver.responsivity_A_W() * A * rs.receiverResponse(-wo) / d2;
      }
      // The cosine-sampled continuation: its hits on the apertures are the connections' MIS
      // partners (weight pB / (pB + pL)); it meets nothing else.
      const Vec3 wl = glint::optics::sampleCosineHemisphere(u.uniform(), u.uniform());
      const Vec3 w2 = Frame(nrm).toWorld(wl);
      const double beta2 = beta * s.rho, pB = wl.z() / glint::kPi;
      for (std::size_t j = 0; j < n; ++j) {
        const auto& rs = sensors[j];
        const double den = rs.normal.dot(w2);
        if (den >= 0) continue;
        const double t = rs.normal.dot(rs.receiverPosition() - x) / den, A = rs.receiver.area_m2();
        if (!(t > 0) || (x + t * w2 - rs.receiverPosition()).squaredNorm() > A / glint::kPi) continue;
        const double pL = t * t / (A * -den);
        batch[j] += pB / (pB + pL) * beta2 * rs.receiver.responsivity_A_W() * rs.receiverResponse(-w2) / -den;
      }
    }
    for (std::size_t j = 0; j < n; ++j) out.sum[j] += batch[j], out.batchMeans.push_back(batch[j] / double(m));
  }
}

// The largest |floor - tracer| over the pairs in units of their combined standard error.
double worstDeviation(const FloorScene& s) {
  glint::raytrace::TraceOptions opt;
  opt.samples = kSamples;
  opt.seed = s.desc.simulation.seed + 1;  // other draws than the floor's
  opt.maxBounces = int(s.desc.simulation.maxBounces);
  const glint::scenes::ObjectGeometry g = glint::scenes::buildObject(s.desc, 0);
  const glint::raytrace::Transport t(s.desc, g, opt);
  const auto pp = t.simulate(0, s.centre);
  const std::size_t n = s.desc.sensors.size();
  double worst = 0;
  FloorSums f;
  for (std::size_t k = 0; k < n; ++k) {
    floorPaths(s, k, f);
    const std::size_t batches = f.batchMeans.size() / n;
    for (std::size_t j = 0; j < n; ++j) {
      // Equal batches (kSamples is a multiple of kBatch): the mean of the batch means.
      const double B = double(batches), mean = f.sum[j] / double(kSamples);
      double ss = 0;
      for (std::size_t b = 0; b < batches; ++b) ss += (f.batchMeans[b * n + j] - mean) * (f.batchMeans[b * n + j] - mean);
      const double se = std::sqrt(ss / (B - 1) / B), other = pp.pairs[k * n + j].stderr_W;
      const double dev = std::abs(mean - pp.pairs[k * n + j].power) / std::sqrt(se * se + other * other);
      worst = std::max(worst, std::isfinite(dev) ? dev : 1e300);
    }
  }
  return worst;
}

void BM_LambertSpherePathFloor(benchmark::State& state) {
  const FloorScene s = floorScene();
  const double worst = worstDeviation(s);
  state.counters["worst_pair_deviation_sigma"] = worst;
  if (!(worst < 5.0)) {
    state.SkipWithError(("the floor's powers are not the tracer's: " + std::to_string(worst) + " standard errors").c_str());
    return;
  }
  FloorSums f;
  std::int64_t paths = 0;
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < s.desc.sensors.size(); ++k) {
      floorPaths(s, k, f);
      benchmark::DoNotOptimize(f.sum.data());
      paths += kSamples;
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["floor_ns_per_path"] = seconds / double(paths) * 1e9;
}

// The floor's draws alone: the 12 scrambled Sobol' dimensions of each path (2 for the cone,
// 2 per receiver's aperture point, 2 for the continuation), in the same batches.
void BM_LambertSpherePathDraws(benchmark::State& state) {
  const FloorScene s = floorScene();
  constexpr std::size_t kDims = 12;  // a constant, so that the sums below live in registers
  if (2 + 2 * s.desc.sensors.size() + 2 != kDims) {
    state.SkipWithError("the bench scene has four receivers");
    return;
  }
  std::int64_t paths = 0;
  double seconds = 0;
  std::array<double, kDims> acc{};  // one sum per dimension: no chain of additions through a sample's draws
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < s.desc.sensors.size(); ++k)
      for (std::int64_t first = 0, b = 0; first < kSamples; first += kBatch, ++b) {
        glint::optics::Rng rng(s.desc.simulation.seed, 0, k, std::uint64_t(b) + 1);
        glint::optics::SampleStream u(rng, glint::optics::SampleStream::Kind::Sobol);
        for (std::int64_t i = 0; i < std::min(kBatch, kSamples - first); ++i) {
          u.startSample(std::uint32_t(i));
          for (std::size_t d = 0; d < kDims; ++d) acc[d] += u.uniform();
        }
      }
    for (double& a : acc) benchmark::DoNotOptimize(a);
    paths += kSamples * std::int64_t(s.desc.sensors.size());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["draws_ns_per_path"] = seconds / double(paths) * 1e9;
}

BENCHMARK(BM_LambertSpherePathFloor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LambertSpherePathDraws)->Unit(benchmark::kMillisecond);

}  // namespace
