#include "glint/studies/gap.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <iterator>

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/scenes/build.h"
#include "glint/scenes/surface.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/localize.h"
#include "glint/studies/parallel.h"

namespace glint::studies {

namespace fs = std::filesystem;

const char* gapInputName(GapInput in) {
  switch (in) {
    case GapInput::Ideal: return "ideal";
    case GapInput::Raytrace: return "raytrace";
    case GapInput::Noisy: return "noisy";
  }
  return "ideal";
}

namespace {
double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double h = (double(v.size()) - 1) * q;
  const auto lo = std::size_t(std::floor(h));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (h - double(lo)) * (v[hi] - v[lo]);
}
}  // namespace

GapStats GapStats::of(const std::vector<double>& v) {
  GapStats s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0, s2 = 0, mx = 0;
  for (double x : v) sum += x, s2 += x * x, mx = std::max(mx, x);
  s.mean = sum / double(v.size());
  s.rms = std::sqrt(s2 / double(v.size()));
  s.max = mx;
  s.median = percentile(v, 0.5);
  s.p95 = percentile(v, 0.95);
  return s;
}

const GapEntry* GapResult::bestIdealRaytrace() const {
  const GapEntry* best = nullptr;
  for (const auto& e : entries) {
    if (e.input != "raytrace" || e.ok == 0 || e.model == "calibrated") continue;
    if (double(e.ok) >= 0.9 * double(positions.size()) && (!best || e.err.rms < best->err.rms)) best = &e;
  }
  return best;
}

const GapEntry* GapResult::calibratedRaytrace() const {
  const GapEntry* c = nullptr;
  for (const auto& e : entries)
    if (e.input == "raytrace" && e.ok > 0 && e.model == "calibrated") c = &e;
  return c;
}

const GapEntry* GapResult::calibratedNoisy() const {
  for (const auto& e : entries)
    if (e.input == "noisy" && e.model == "calibrated") return &e;
  return nullptr;
}

namespace {

// Gap positions that are nodes of a calibration table (they are not held out).
std::size_t calibrationNodes(const localizer::CalibratedModel& cal, const std::vector<Vec3>& positions) {
  if (cal.form != localizer::CalibratedModel::Form::Table) return 0;
  std::size_t atNodes = 0;
  for (const Vec3& p : positions) {
    bool node = true;
    for (int ax = 0; ax < 3 && node; ++ax) {
      const int s = cal.steps[std::size_t(ax)];
      if (s == 1) {
        node = std::abs(p[ax] - cal.lo[ax]) < 1e-9;
        continue;
      }
      const double u = (p[ax] - cal.lo[ax]) / (cal.hi[ax] - cal.lo[ax]) * (s - 1);
      node = std::abs(u - std::round(u)) < 1e-6 && u > -1e-6 && u < s - 1 + 1e-6;
    }
    atNodes += node;
  }
  return atNodes;
}

// Every method under every model on every input at position i.
// Rows of position i into rows[(local * nI + in) * nM + mo) * nK + me], local = i - first.
void localizeAt(const scenes::SceneDesc& d, const scenes::ObjectGeometry& geom, const localizer::Array& array,
                const std::vector<const localizer::Method*>& methods, const localizer::CalibratedModel* cal,
                std::size_t i, std::size_t first, const GapResult& r, std::vector<GapRow>& rows) {
  const std::size_t n = array.size(), pairs = n * n;
  const std::size_t nI = r.inputs.size(), nM = r.models.size(), nK = methods.size();
  const Vec3 p = r.positions[i];
  const scenes::SurfaceQuery sq(geom, p);
  std::vector<Vec3> gl(pairs);
  Vec3 gm = Vec3::Zero();
  for (std::size_t k = 0; k < pairs; ++k) {
    gl[k] = sq.glintPoint(array.emitters[k / n], array.receivers[k % n]);
    gm += gl[k];
  }
  gm /= double(pairs);
  for (std::size_t in = 0; in < nI; ++in)
    for (std::size_t mo = 0; mo < nM; ++mo) {
      const AssumedModel& model = r.models[mo];
      const GapInput input = r.inputs[in];
      if (model.calibrated && input == GapInput::Ideal) continue;
      localizer::Measurements m(n);
      m.truth = p;
      for (std::size_t k = 0; k < pairs; ++k) {
        const auto e = Eigen::Index(k / n), rr = Eigen::Index(k % n);
        if (!d.measured(k / n, k % n)) continue;  // no reading: NaN from Measurements' constructor
        double P = 0, s = 0;
        if (input == GapInput::Ideal) {
          P = raytrace::idealPower(d, model.ideal, p, k / n, k % n);
        } else {
          P = r.power(Eigen::Index(i), Eigen::Index(k));
          s = r.stderr_(Eigen::Index(i), Eigen::Index(k));
          if (input == GapInput::Noisy) {  // weighted by its noise and the Monte Carlo error together
            s = sceneNoiseSigma(d, k % n, P, s);
            P = raytrace::noisyReading(d, i, k / n, k % n, P);
          }
        }
        m.power(e, rr) = (P > 0 && std::isfinite(P)) ? P : std::nan("");
        m.stderr_(e, rr) = s;
      }
      localizer::Options opt;
      opt.model = model.ideal;
      if (const double g = r.givenGain[in * nM + mo]; std::isfinite(g)) opt.gain = g;
      for (std::size_t me = 0; me < nK; ++me) {
        GapRow& row = rows[(((i - first) * nI + in) * nM + mo) * nK + me];
        row.truth = p;
        if (model.calibrated && methods[me]->name != "ml") continue;
        row.present = true;
        row.est = model.calibrated ? localizer::locateCalibrated(*cal, array, m, opt) : methods[me]->locate(array, m, opt);
        if (row.est.status != localizer::Status::Ok) continue;
        const Vec3 x = row.est.position;
        row.err = x - p;
        row.surf = x - sq.closestPoint(x);
        row.glint = x - gm;
        double best = INFINITY;
        for (const Vec3& g : gl) best = std::min(best, (x - g).norm());
        row.glintNearest = best;
      }
    }
}

// pairs.csv's numbers: each pair's range-sum exponent (ln P = a_k - k ln s by least squares
// over the positions where the pair sees light), the global exponent (a common slope with
// one intercept per pair) from the same centred sums, the best common gains and the
// intensity gap per ideal model.
void intensityGap(const scenes::SceneDesc& d, const localizer::Array& array, GapResult& r) {
  const std::size_t n = array.size(), pairs = n * n, np = r.positions.size();
  r.exponent.assign(pairs, NAN);
  double gxy = 0, gxx = 0;
  for (std::size_t k = 0; k < pairs; ++k) {
    std::vector<std::pair<double, double>> v;
    for (std::size_t i = 0; i < np; ++i) {
      const double P = r.power(Eigen::Index(i), Eigen::Index(k));
      if (!(P > 0)) continue;
      const Vec3 p = r.positions[i];
      v.push_back({std::log((p - array.emitters[k / n]).norm() + (p - array.receivers[k % n]).norm()), std::log(P)});
    }
    if (v.size() < 2) continue;
    double mx = 0, my = 0, raw = 0;
    for (auto& [x, y] : v) mx += x, my += y, raw += x * x;
    mx /= double(v.size()), my /= double(v.size());
    double sxy = 0, sxx = 0;
    for (auto& [x, y] : v) sxy += (x - mx) * (y - my), sxx += (x - mx) * (x - mx);
    if (sxx > 1e-12 * raw) r.exponent[k] = -sxy / sxx;
    gxy += sxy, gxx += sxx;
  }
  if (gxx > 0) r.globalExponent = -gxy / gxx;
  const std::size_t nm = r.idealModels;
  std::vector<std::vector<double>> lnRatio(nm);
  r.gains.assign(np, std::vector<double>(nm, NAN));
  for (std::size_t i = 0; i < np; ++i) {
    const Vec3 p = r.positions[i];
    for (std::size_t mi = 0; mi < nm; ++mi)
      r.gains[i][mi] = bestCommonGain(d, r.models[mi].ideal, p, [&](std::size_t e, std::size_t rr) {
        return r.power(Eigen::Index(i), Eigen::Index(e * n + rr));
      });
    for (std::size_t k = 0; k < pairs; ++k) {
      const double P = r.power(Eigen::Index(i), Eigen::Index(k));
      for (std::size_t mi = 0; mi < nm; ++mi) {
        const double ratio = P / (r.gains[i][mi] * raytrace::idealPower(d, r.models[mi].ideal, p, k / n, k % n));
        if (P > 0) lnRatio[mi].push_back(std::abs(std::log(ratio)));
      }
    }
  }
  for (std::size_t mi = 0; mi < nm; ++mi) r.intensityGap.push_back(GapStats::of(lnRatio[mi]));
}

// The per-entry samples of the summary, gathered chunk by chunk in position order.
struct EntrySamples {
  bool run = false;
  std::size_t ok = 0, inPlane = 0, onBoxFace = 0;
  std::vector<std::size_t> statuses = std::vector<std::size_t>(std::size(localizer::kStatuses), 0);
  std::vector<double> err, surf, glint, nearest;
  Vec3 bias = Vec3::Zero();
};

void gather(const GapResult& r, const ArrayPlane& plane, const localizer::CalibratedModel* cal, const std::vector<GapRow>& rows,
            std::size_t count, std::vector<EntrySamples>& acc) {
  const std::size_t nI = r.inputs.size(), nM = r.models.size(), nK = r.methods.size();
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t e = 0; e < nI * nM * nK; ++e) {
      const GapRow& row = rows[i * nI * nM * nK + e];
      EntrySamples& a = acc[e];
      ++a.statuses[std::size_t(row.est.status)];
      if (row.est.status != localizer::Status::Ok) continue;
      ++a.ok;
      a.inPlane += plane.holds(row.est.position);
      if (cal && r.models[(e / nK) % nM].calibrated) a.onBoxFace += cal->onFace(row.est.position);
      a.err.push_back(row.err.norm()), a.surf.push_back(row.surf.norm()), a.glint.push_back(row.glint.norm());
      a.nearest.push_back(row.glintNearest);
      a.bias += row.err;
    }
}

void summarise(GapResult& r, const std::vector<EntrySamples>& acc) {
  const std::size_t np = r.positions.size();
  for (std::size_t in = 0; in < r.inputs.size(); ++in)
    for (std::size_t mo = 0; mo < r.models.size(); ++mo)
      for (std::size_t me = 0; me < r.methods.size(); ++me) {
        const EntrySamples& a = acc[(in * r.models.size() + mo) * r.methods.size() + me];
        if (!a.run) continue;
        GapEntry e;
        e.input = gapInputName(r.inputs[in]), e.model = r.models[mo].name(), e.method = r.methods[me];
        e.positions = np;
        e.ok = a.ok, e.inPlane = a.inPlane, e.onBoxFace = a.onBoxFace;
        e.statuses = a.statuses;
        e.bias = e.ok ? Vec3(a.bias / double(e.ok)) : Vec3::Constant(NAN);
        e.err = GapStats::of(a.err), e.surf = GapStats::of(a.surf), e.glint = GapStats::of(a.glint), e.nearest = GapStats::of(a.nearest);
        if (e.ok) {
          const double v[] = {e.err.median, e.surf.median, e.glint.median};
          const char* names[] = {"centre", "surface", "glint"};
          e.closest = names[std::min_element(v, v + 3) - v];
        }
        r.entries.push_back(e);
      }
}

// The gain each (input, model) is told (GapOptions::gain).
void givenGains(const scenes::SceneDesc& d, const GainSetting& gain, GapResult& r) {
  r.gain = gain;
  const std::size_t nI = r.inputs.size(), nM = r.models.size(), n = r.sensors.size();
  r.givenGain.assign(nI * nM, NAN);
  if (gain.unknown()) return;
  for (std::size_t in = 0; in < nI; ++in)
    for (std::size_t mo = 0; mo < nM; ++mo) {
      double& g = r.givenGain[in * nM + mo];
      if (gain.kind == GainSetting::Kind::Value) g = gain.value;
      else if (r.models[mo].calibrated) g = 1.0;
      else if (r.inputs[in] == GapInput::Ideal) g = d.simulation.gain;
      else {
        // The geometric mean over the sweep of each position's best common gain.
        double s = 0;
        std::size_t c = 0;
        for (std::size_t i = 0; i < r.positions.size(); ++i) {
          const double gi = bestCommonGain(d, r.models[mo].ideal, r.positions[i], [&](std::size_t e, std::size_t k) {
            return r.power(Eigen::Index(i), Eigen::Index(e * n + k));
          });
          if (std::isfinite(gi) && gi > 0) s += std::log(gi), ++c;
        }
        g = c ? std::exp(s / double(c)) : NAN;
      }
    }
}

// GapResult::noiseBound: the bound at every gap position, against the calibrated model (the
// last of r.models) with the gain as the noisy input's calibrated localiser was told.
std::vector<double> noiseBounds(const scenes::SceneDesc& d, const localizer::Array& a, const localizer::CalibratedModel& cal,
                                const GapResult& r) {
  const std::size_t in = std::size_t(std::find(r.inputs.begin(), r.inputs.end(), GapInput::Noisy) - r.inputs.begin());
  NoiseChoice scene;
  scene.scene = true;
  const CrlbOptions o = crlbOptionsOf(d, scene, !std::isfinite(r.givenGain[in * r.models.size() + r.models.size() - 1]),
                                      localizer::ForwardModel::Sum, &cal);
  std::vector<double> out;
  for (const localizer::Crlb& c : crlbOver(a, r.positions, o).bounds) out.push_back(c.ok ? c.sqrtTrace : NAN);
  return out;
}

}  // namespace

GapResult runGap(const scenes::SceneDesc& d, const GapOptions& o, GapStream* stream) {
  GapResult r;
  const scenes::ObjectGeometry geom = scenes::buildObject(d, 0);
  std::vector<const localizer::Method*> methods = o.methods;
  if (methods.empty())
    for (const auto& m : localizer::methods()) methods.push_back(&m);
  if (o.models.empty()) throw InputError("--models: no model given");
  const localizer::Array array = arrayOf(d);
  const scenes::PositionSet& sweep = d.gapSweep();
  {
    // The study holds every row in memory and writes about 400 bytes a row and 250 a pair.
    const double np = double(sweep.size()), n2 = double(d.sensors.size() * d.sensors.size());
    const double rows = np * 3 * double(o.models.size() + 1) * double(methods.size());
    // Streamed, the rows leave memory chunk by chunk: the summary's samples (4 doubles an
    // entry) and the traced powers stay.
    const double perRow = stream ? 40 : double(sizeof(GapRow)) + 400;
    checkResources("the gap study of " + std::to_string(sweep.size()) + " positions", rows * perRow + np * n2 * 64,
                   rows * 400 + np * n2 * 250, o.outputFolder, o.maxMemory);
  }
  const auto t0 = std::chrono::steady_clock::now();
  // The ray-traced powers of the sweep (journalled blocks, here or on the MPI ranks).
  const PowerSource source(d, sweep, 0, scenes::SimulationModel::Raytrace, traceOptionsOf(d, d.simulation.samples, o.threads));
  Sweep traced(source.plan(runFingerprint("gap", d, d.simulation.samples), o.journal, o.resume, o.progress, o.notice));
  SweepPowers rt = runPowers(source, traced);
  r.traceSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!isRoot()) return r;  // MPI: the other ranks only traced
  r.journal = o.journal;     // removed by writeGapFiles once every output is in place

  r.scene = d.path, r.sceneSha256 = sha256Hex(d.source), r.overrides = d.overrides;
  r.lengthUnit = scenes::unitName(d.units);
  r.seed = d.simulation.seed, r.samples = d.simulation.samples, r.maxBounces = d.simulation.maxBounces;
  r.sampler = scenes::samplerName(d.simulation.sampler);
  r.estimator = scenes::estimatorName(d.simulation.bidirectional);
  r.shape = scenes::shapeName(d.object.shape), r.material = scenes::materialName(d.material.model);
  r.nonFinite = nonFinitePerEmitter(d, rt.budget);
  for (const auto& f : d.fixedObjects) {
    r.fixedObjects.push_back("objects[" + std::to_string(f.index) + "]: " + scenes::shapeName(f.object.shape) + " (" +
                             scenes::materialName(f.material.model) + ")");
  }
  r.layoutDiameter = array.diameter();
  r.sensors = array.names;
  r.positions = std::move(rt.positions);
  r.power = std::move(rt.power), r.stderr_ = std::move(rt.stderr_);
  r.inputs = {GapInput::Ideal, GapInput::Raytrace};
  if (d.noise) r.inputs.push_back(GapInput::Noisy);
  for (optics::IdealModel m : o.models)
    if (std::none_of(r.models.begin(), r.models.end(), [&](const AssumedModel& a) { return a.ideal == m; }))
      r.models.push_back({false, m});
  r.idealModels = r.models.size();
  if (o.calibrated) {
    r.models.push_back({true, optics::IdealModel::Sum});
    r.calibratedFile = o.calibratedFile;
    r.calibratedForm = o.calibrated->form == localizer::CalibratedModel::Form::Table ? "table" : "parametric";
    r.calibratedProvenance = o.calibrated->provenance;
    r.calibratedScene = modelSceneWarning(*o.calibrated, d, o.calibratedFile.empty() ? "the calibrated model" : o.calibratedFile);
    r.calibratedLo = o.calibrated->lo, r.calibratedHi = o.calibrated->hi;
    r.atCalibrationNodes = calibrationNodes(*o.calibrated, r.positions);
  }
  for (const auto* m : methods) r.methods.push_back(m->name);
  givenGains(d, o.gain, r);
  const localizer::CalibratedModel* cal = o.calibrated ? &*o.calibrated : nullptr;
  const std::size_t perPosition = r.inputs.size() * r.models.size() * r.methods.size();
  if (!stream) r.rows.reserve(r.positions.size() * perPosition);
  std::vector<EntrySamples> acc(perPosition);
  const ArrayPlane plane(array);
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  // Chunks of positions, localised in parallel; their rows go to the stream (and are dropped)
  // or to the result.
  constexpr std::size_t kChunk = 256;
  for (std::size_t first = 0; first < r.positions.size(); first += kChunk) {
    const std::size_t count = std::min(kChunk, r.positions.size() - first);
    std::vector<GapRow> rows(count * perPosition);
    arena.execute([&] {
      tbb::parallel_for(first, first + count, [&](std::size_t i) { localizeAt(d, geom, array, methods, cal, i, first, r, rows); });
    });
    if (first == 0)
      for (std::size_t e = 0; e < perPosition; ++e) acc[e].run = rows[e].present && rows[e].est.status != localizer::Status::Unsupported;
    gather(r, plane, cal, rows, count, acc);
    if (stream) stream->rows(r, rows, first, count);
    else std::move(rows.begin(), rows.end(), std::back_inserter(r.rows));
  }
  intensityGap(d, array, r);
  summarise(r, acc);
  if (d.noise && cal) r.noiseBound = noiseBounds(d, array, *cal, r);
  r.complete = true;
  return r;
}

std::string inPlaneWarning(const GapResult& r) {
  std::string list;
  for (const auto& e : r.entries)
    if (e.inPlane)
      list += (list.empty() ? "" : ", ") + e.method + " (" + e.input + ", " + e.model + ") " + std::to_string(e.inPlane) + " of " +
              std::to_string(e.ok);
  if (list.empty()) return "";
  return "ok estimates in the array's plane (within 1e-6 of its size), where no object above the sensors can be: " + list +
         " (the readings fall off faster than the model allows)";
}

std::vector<std::string> gapWarnings(const GapResult& r) {
  std::vector<std::string> out;
  if (!r.calibratedScene.empty()) out.push_back(r.calibratedScene);
  if (std::string w = inPlaneWarning(r); !w.empty()) out.push_back(std::move(w));
  for (const auto& e : r.entries)
    if (e.onBoxFace)
      out.push_back(boxFaceSentence(e.method + " (" + e.input + ", " + e.model + ")", r.calibratedLo, r.calibratedHi, e.onBoxFace, e.ok));
  return out;
}

}  // namespace glint::studies
