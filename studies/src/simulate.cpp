#include "glint/studies/simulate.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/render/image.h"
#include "glint/scenes/build.h"
#include "glint/studies/files.h"
#include "glint/studies/parallel.h"

namespace glint::studies {

namespace fs = std::filesystem;

scenes::SceneDesc withSimulateOptions(const scenes::SceneDesc& d, const SimulateOptions& o) {
  scenes::SceneDesc s = d;
  if (o.model) s.simulation.model = *o.model;
  if (o.samples) {
    if (*o.samples < 1) throw InputError("samples must be >= 1 (got " + std::to_string(*o.samples) + ")");
    s.simulation.samples = *o.samples;
  }
  if (!(o.targetRelError >= 0) || !std::isfinite(o.targetRelError)) {
    char got[32];
    std::snprintf(got, sizeof got, "%.15g", o.targetRelError);
    throw InputError(std::string("target_rel_error must be a finite number >= 0 (got ") + got + ")");
  }
  return s;
}

namespace {

raytrace::TraceOptions traceOptions(const scenes::SceneDesc& d, const SimulateOptions& o, int maps) {
  raytrace::TraceOptions t = traceOptionsOf(d, d.simulation.samples, o.threads);
  t.targetRelError = o.targetRelError;
  t.mapResolution = maps;
  return t;
}

std::string rowsOf(const scenes::SceneDesc& d, std::size_t first, const BlockPowers& bp) {
  const std::size_t n = d.sensors.size(), n2 = n * n;
  std::string out;
  for (std::size_t v = 0; v < bp.power.size(); ++v) {
    const std::size_t i = first + v / n2, k = v % n2;
    out += raytrace::rowText(d, i, d.positions.at(i), k / n, k % n, bp.power[v], bp.stderr_[v]);
  }
  return out;
}

// The maps of one position: NPY (W/m^2), JSON sidecar and a grey PNG preview per emitter.
void writeMapFiles(const scenes::SceneDesc& d, const raytrace::MapGrid& grid, const fs::path& dir, std::size_t pos,
                   const raytrace::PositionPowers& pp) {
  const std::size_t r = std::size_t(grid.res);
  for (std::size_t e = 0; e < pp.maps.size(); ++e) {
    if (!d.sensors[e].emits()) continue;
    const std::string stem = "pos" + std::to_string(pos) + "_" + d.sensors[e].name;
    const auto& m = pp.maps[e];
    writeFileAtomically((dir / (stem + ".npy")).string(), npyBytes({r, r}, m.data()));
    double mx = 0;
    for (double v : m) mx = std::max(mx, v);
    render::Image px(static_cast<int>(r), static_cast<int>(r));
    // Row 0 of the PNG is the top (largest v); grey sqrt(E / max) (an 8-bit grey PNG).
    for (std::size_t i = 0; i < r; ++i)
      for (std::size_t j = 0; j < r; ++j) {
        const auto g = std::uint8_t(mx > 0 ? std::lround(255.0 * std::sqrt(m[i * r + j] / mx)) : 0);
        px.set(int(j), int(r - 1 - i), {g, g, g, 255});
      }
    writeFileAtomically((dir / (stem + ".png")).string(), render::pngBytes(px));
    nlohmann::ordered_json j;
    j["array"] = stem + ".npy";
    j["quantity"] = "reflected irradiance on the sensor plane";
    j["units"] = "W/m^2";
    j["dtype"] = "float64";
    j["shape"] = {r, r};
    j["layout"] = "row i along v, column j along u; pixel (i, j) centred at origin + (j + 1/2)/res width u + (i + 1/2)/res height v";
    j["origin_m"] = {grid.origin.x(), grid.origin.y(), grid.origin.z()};
    j["u"] = {grid.u.x(), grid.u.y(), grid.u.z()};
    j["v"] = {grid.v.x(), grid.v.y(), grid.v.z()};
    j["width_m"] = grid.width;
    j["height_m"] = grid.height;
    j["position"] = pos;
    const Vec3 p = d.positions.at(pos);
    j["object_position_m"] = {p.x(), p.y(), p.z()};
    j["emitter"] = d.sensors[e].name;
    j["png_scale"] = "sqrt(E / max), max = " + std::to_string(mx) + " W/m^2";
    writeFileAtomically((dir / (stem + ".json")).string(), j.dump(2) + "\n");
  }
}

// The measurement file, appended block by block to FILE.partial; each journal record holds
// the file's length after the block, the block's SHA-256 and its energy budget, so a resume
// trusts exactly the bytes that verify.
class CsvSink : public SweepSink {
public:
  CsvSink(const scenes::SceneDesc& d, std::string path, std::size_t block, double targetRelError)
      : m_d(d), m_path(std::move(path)), m_partial(m_path + ".partial"), m_block(block), m_target(targetRelError) {}
  ~CsvSink() override {
    if (m_fd >= 0) ::close(m_fd);
  }

  std::size_t restore(const std::vector<std::string>& payloads) override {
    refuseLink(m_partial);
    std::ifstream in(m_partial, std::ios::binary);
    if (!in) return 0;
    std::uint64_t end = 0;
    std::string head(raytrace::measurementHeader(m_d) + "\n");
    std::string got(head.size(), '\0');
    if (!in.read(got.data(), std::streamsize(got.size())) || got != head) return 0;
    end = head.size();
    std::size_t k = 0;
    for (; k < payloads.size(); ++k) {
      Record rec;
      if (!Record::parse(payloads[k], rec) || rec.end < end) break;
      std::string bytes(rec.end - end, '\0');
      in.seekg(std::streamoff(end));
      if (!in.read(bytes.data(), std::streamsize(bytes.size())) || sha256Hex(bytes) != rec.digest) break;
      m_budget.add(rec.budget);
      m_dark.add(rec.dark);
      m_misses.add(rec.misses);
      end = rec.end;
    }
    m_end = end;
    return k;
  }

  void begin(std::size_t firstBlock) override {
    refuseLink(m_partial);
    if (firstBlock == 0) {
      m_budget = {}, m_dark = {}, m_misses = {};
      m_fd = ::open(m_partial.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
      if (m_fd < 0) throw OsError::fromErrno(m_partial, "cannot write");
      m_end = 0;
      append(raytrace::measurementHeader(m_d) + "\n");
      return;
    }
    m_fd = ::open(m_partial.c_str(), O_WRONLY | O_NOFOLLOW | O_CLOEXEC);
    if (m_fd < 0 || ::ftruncate(m_fd, off_t(m_end)) != 0 || ::lseek(m_fd, off_t(m_end), SEEK_SET) != off_t(m_end))
      throw OsError::fromErrno(m_partial, "cannot write");
  }

  std::string consume(std::size_t b, const std::string& bytes) override {
    const BlockPowers bp = BlockPowers::unpack(bytes);
    const std::string text = rowsOf(m_d, b * m_block, bp);
    append(text);
    m_budget.add(bp.budget);
    const std::size_t n2 = m_d.sensors.size() * m_d.sensors.size();
    DarkPositions dark;
    dark.add(b * m_block, bp.power.data(), n2 ? bp.power.size() / n2 : 0, n2);
    m_dark.add(dark);
    TargetMisses misses;
    misses.add(b * m_block, bp.power.data(), bp.stderr_.data(), n2 ? bp.power.size() / n2 : 0, n2, m_target);
    m_misses.add(misses);
    return Record{m_end, sha256Hex(text), bp.budget, dark, misses}.pack();
  }

  // Syncs and closes the partial file: it is complete, ready to be renamed into place.
  const std::string& finishPartial() {
    const bool ok = ::fsync(m_fd) == 0;
    const bool closed = ::close(m_fd) == 0;
    m_fd = -1;
    if (!ok || !closed) throw OsError::fromErrno(m_partial, "write failed");
    return m_partial;
  }
  const raytrace::EnergyBudget& budget() const { return m_budget; }
  const DarkPositions& dark() const { return m_dark; }
  const TargetMisses& misses() const { return m_misses; }
  void abandon() override {
    if (m_fd >= 0) ::close(m_fd), m_fd = -1;
    std::error_code ec;
    fs::remove(m_partial, ec);
  }

private:
  struct Record {
    std::uint64_t end = 0;
    std::string digest;
    raytrace::EnergyBudget budget;
    DarkPositions dark;    // the block's
    TargetMisses misses;   // the block's
    // "s2 END DIGEST VALID EMITTED ABSORBED ESCAPED DETECTED DARK FIRST MISSES WORST WPOS WPAIR
    // RUNS SAMPLES SMIN SMAX M C1 .. CM": RUNS .. SMAX the budget's samples drawn, the counts the
    // budget's non-finite samples per sensor. "s2" names the layout: a record of another one
    // does not parse, and its block is traced again.
    static constexpr const char* kLayout = "s2 ";
    std::string pack() const {
      char b[480];
      std::snprintf(b, sizeof b, "%s%llu %s %d %a %a %a %a %zu %zu %zu %a %zu %zu %lld %lld %lld %lld %zu", kLayout,
                    static_cast<unsigned long long>(end),
                    digest.c_str(), budget.valid ? 1 : 0, budget.emitted, budget.absorbed, budget.escaped, budget.detected, dark.count,
                    dark.first, misses.count, misses.worst, misses.position, misses.pair, static_cast<long long>(budget.sampleRuns),
                    static_cast<long long>(budget.samples), static_cast<long long>(budget.samplesMin),
                    static_cast<long long>(budget.samplesMax), budget.nonFinite.size());
      std::string s = b;
      for (const auto c : budget.nonFinite) s += " " + std::to_string(c);
      return s;
    }
    static bool parse(const std::string& full, Record& r) {
      if (full.rfind(kLayout, 0) != 0) return false;
      const std::string s = full.substr(std::strlen(kLayout));
      unsigned long long end = 0;
      char digest[65] = {0};
      int valid = 0, used = 0;
      std::size_t m = 0;
      long long runs = 0, samples = 0, smin = 0, smax = 0;
      if (std::sscanf(s.c_str(), "%llu %64s %d %la %la %la %la %zu %zu %zu %la %zu %zu %lld %lld %lld %lld %zu%n", &end, digest, &valid,
                      &r.budget.emitted, &r.budget.absorbed, &r.budget.escaped, &r.budget.detected, &r.dark.count, &r.dark.first,
                      &r.misses.count, &r.misses.worst, &r.misses.position, &r.misses.pair, &runs, &samples, &smin, &smax, &m,
                      &used) != 18 ||
          m > 65535 || !(r.misses.worst >= 0) || runs < 0 || samples < runs || smin < 0 || smax < smin || (runs > 0) != (smin > 0))
        return false;
      r.budget.sampleRuns = runs, r.budget.samples = samples, r.budget.samplesMin = smin, r.budget.samplesMax = smax;
      std::istringstream rest(s.substr(std::size_t(used)));
      r.budget.nonFinite.assign(m, 0);
      for (auto& c : r.budget.nonFinite)
        if (!(rest >> c) || c < 0) return false;
      std::string extra;
      if (rest >> extra) return false;
      r.end = end, r.digest = digest, r.budget.valid = valid != 0;
      return true;
    }
  };
  void append(const std::string& text) {
    const char* p = text.data();
    std::size_t left = text.size();
    while (left > 0) {
      const ssize_t w = ::write(m_fd, p, left);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw OsError::fromErrno(m_partial, "write failed");
      p += w, left -= std::size_t(w);
    }
    if (::fdatasync(m_fd) != 0) throw OsError::fromErrno(m_partial, "write failed");
    m_end += text.size();
  }
  const scenes::SceneDesc& m_d;
  std::string m_path, m_partial;
  std::size_t m_block;
  int m_fd = -1;
  std::uint64_t m_end = 0;
  raytrace::EnergyBudget m_budget;
  DarkPositions m_dark;
  double m_target;
  TargetMisses m_misses;
};

}  // namespace

SimulationResult simulate(const scenes::SceneDesc& scene, const SimulateOptions& o) {
  const scenes::SceneDesc d = withSimulateOptions(scene, o);
  const double values = double(d.positions.size()) * double(d.sensors.size() * d.sensors.size());
  checkResources("the simulation of " + std::to_string(d.positions.size()) + " positions", values * 8 * (d.noise ? 7 : 6), 0, "",
                 o.maxMemory);
  const auto t0 = std::chrono::steady_clock::now();
  const PowerSource source(d, d.positions, 0, d.simulation.model, traceOptions(d, o, 0));
  Sweep sweep(source.plan("", "", false, o.progress));
  SweepPowers sp = runPowers(source, sweep);
  SimulationResult r;
  r.model = d.simulation.model;
  r.samples = d.simulation.samples;
  r.targetRelError = o.targetRelError;
  r.positions = std::move(sp.positions);
  r.sensors = d.sensors.size();
  r.power = std::move(sp.power);
  r.stderr_ = std::move(sp.stderr_);
  r.budget = sp.budget;
  if (d.simulation.model == scenes::SimulationModel::Raytrace) r.misses = TargetMisses::of(r.power, r.stderr_, o.targetRelError);
  if (d.noise) {
    const std::size_t n = r.sensors;
    r.measured = Eigen::MatrixXd(r.power.rows(), r.power.cols());
    for (Eigen::Index i = 0; i < r.power.rows(); ++i)
      for (Eigen::Index k = 0; k < r.power.cols(); ++k)
        (*r.measured)(i, k) = d.measured(std::size_t(k) / n, std::size_t(k) % n)
                                  ? raytrace::noisyReading(d, std::size_t(i), std::size_t(k) / n, std::size_t(k) % n, r.power(i, k))
                                  : std::nan("");
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string measurementsCsv(const scenes::SceneDesc& d, const SimulationResult& r) {
  const std::size_t n = r.sensors;
  GLINT_CHECK(n == d.sensors.size() && std::size_t(r.power.rows()) == r.positions.size(), "result of another scene");
  std::string out = raytrace::measurementHeader(d) + "\n";
  for (std::size_t i = 0; i < r.positions.size(); ++i)
    for (std::size_t k = 0; k < n * n; ++k)
      out += raytrace::rowText(d, i, r.positions[i], k / n, k % n, r.power(Eigen::Index(i), Eigen::Index(k)),
                               r.stderr_(Eigen::Index(i), Eigen::Index(k)));
  return out;
}

void DarkPositions::add(std::size_t firstIndex, const double* power, std::size_t positions, std::size_t n2) {
  for (std::size_t i = 0; i < positions; ++i) {
    bool lit = false;
    for (std::size_t k = 0; k < n2 && !lit; ++k) lit = power[i * n2 + k] > 0;
    if (lit) continue;
    if (count == 0 || firstIndex + i < first) first = firstIndex + i;
    ++count;
  }
}

void DarkPositions::add(const DarkPositions& other) {
  if (other.count && (count == 0 || other.first < first)) first = other.first;
  count += other.count;
}

DarkPositions darkPositions(const Eigen::MatrixXd& power) {
  DarkPositions dark;
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = power;
  dark.add(0, rows.data(), std::size_t(rows.rows()), std::size_t(rows.cols()));
  return dark;
}

std::string darkPositionsSentence(const scenes::SceneDesc& d, const DarkPositions& dark, std::size_t total, const Vec3& p) {
  if (!dark.count) return "";
  const double u = scenes::toMetres(1.0, d.units);
  char t[256];
  std::snprintf(t, sizeof t, "%zu of %zu sweep positions leave every receiver dark (the first: position %zu at (%.6g, %.6g, %.6g) %s)",
                dark.count, total, dark.first, p.x() / u, p.y() / u, p.z() / u, scenes::unitName(d.units));
  return t;
}

namespace {
// The rows (i, k) of `positions` x n2 readings above the target; at(i, k) gives (power, stderr).
template <class At>
TargetMisses missesOf(std::size_t firstIndex, std::size_t positions, std::size_t n2, double targetRelError, At&& at) {
  TargetMisses block;
  if (!(targetRelError > 0)) return block;
  for (std::size_t i = 0; i < positions; ++i)
    for (std::size_t k = 0; k < n2; ++k) {
      const auto [p, se] = at(i, k);
      if (!(p > 0) || !(se > targetRelError * p)) continue;
      ++block.count;
      if (se / p > block.worst) block.worst = se / p, block.position = firstIndex + i, block.pair = k;
    }
  return block;
}
}  // namespace

void TargetMisses::add(std::size_t firstIndex, const double* power, const double* stderr_, std::size_t positions, std::size_t n2,
                       double targetRelError) {
  add(missesOf(firstIndex, positions, n2, targetRelError,
               [&](std::size_t i, std::size_t k) { return std::pair(power[i * n2 + k], stderr_[i * n2 + k]); }));
}

TargetMisses TargetMisses::of(const Eigen::MatrixXd& power, const Eigen::MatrixXd& stderr_, double targetRelError) {
  return missesOf(0, std::size_t(power.rows()), std::size_t(power.cols()), targetRelError, [&](std::size_t i, std::size_t k) {
    return std::pair(power(Eigen::Index(i), Eigen::Index(k)), stderr_(Eigen::Index(i), Eigen::Index(k)));
  });
}

std::string TargetMisses::json(const scenes::SceneDesc& d) const {
  const std::size_t n = d.sensors.size();
  nlohmann::ordered_json w;  // null when every row reached the target
  if (count)
    w = {{"position", position}, {"emitter", d.sensors.at(pair / n).name}, {"receiver", d.sensors.at(pair % n).name}, {"rel_error", worst}};
  return nlohmann::ordered_json{{"rows", count}, {"worst", w}}.dump();
}

void TargetMisses::add(const TargetMisses& o) {
  if (!o.count) return;
  const bool better = count == 0 || o.worst > worst || (o.worst == worst && std::pair(o.position, o.pair) < std::pair(position, pair));
  if (better) worst = o.worst, position = o.position, pair = o.pair;
  count += o.count;
}

std::string targetMissesSentence(const scenes::SceneDesc& d, const TargetMisses& m, std::size_t rows, double targetRelError,
                                 std::int64_t samples) {
  if (!m.count) return "";
  const std::size_t n = d.sensors.size();
  char t[512];
  std::snprintf(t, sizeof t,
                "%zu of %zu rows are above --target-rel-error %.6g: their samples (simulation.samples = %lld per emitter) ran out first "
                "(the worst: stderr/power %.6g at position %zu, %s -> %s); raise --samples",
                m.count, rows, targetRelError, static_cast<long long>(samples), m.worst, m.position,
                d.sensors.at(m.pair / n).name.c_str(), d.sensors.at(m.pair % n).name.c_str());
  return t;
}

namespace {
// The Monte Carlo samples drawn (raytrace::EnergyBudget); null when nothing was sampled (the
// deterministic estimators of a mirror alone).
nlohmann::ordered_json samplesUsedJson(const raytrace::EnergyBudget& b) {
  if (b.sampleRuns == 0) return nullptr;
  return {{"scope", "Monte Carlo samples drawn per position and emitter (and per position and receiver with the bidirectional "
                    "estimator): their runs, total, fewest and most"},
          {"runs", b.sampleRuns},
          {"total", b.samples},
          {"min", b.samplesMin},
          {"max", b.samplesMax}};
}

nlohmann::ordered_json nonFiniteJson(const scenes::SceneDesc& d, const raytrace::EnergyBudget& budget) {
  nlohmann::ordered_json per = nlohmann::ordered_json::object();
  for (const auto& [name, count] : nonFinitePerEmitter(d, budget)) per[name] = count;
  return {{"scope", "Monte Carlo samples and deterministic terms that met a NaN or an infinity, per emitter: the value was dropped, never summed"},
          {"total", budget.nonFiniteTotal()},
          {"per_emitter", per}};
}
}  // namespace

std::string simulationMetaJson(const scenes::SceneDesc& d, scenes::SimulationModel model, double targetRelError,
                               const raytrace::EnergyBudget& budget, const std::string& date, const DarkPositions& dark,
                               const TargetMisses& misses) {
  const bool rt = model == scenes::SimulationModel::Raytrace;
  nlohmann::ordered_json meta;
  meta["scene"] = d.path;
  meta["scene_sha256"] = sha256Hex(d.source);
  meta["overrides"] = d.overrides;
  meta["model"] = scenes::simulationModelName(model);
  meta["gain"] = d.simulation.gain;
  meta["seed"] = d.simulation.seed;
  if (rt) {
    meta["samples"] = d.simulation.samples;
    meta["samples_used"] = samplesUsedJson(budget);
    meta["target_rel_error"] = targetRelError;
    if (targetRelError > 0) meta["target_rel_error_missed"] = nlohmann::ordered_json::parse(misses.json(d));
    if (budget.valid) {
      meta["energy_budget"] = {{"scope", "Monte Carlo paths (diffuse materials), all positions and emitters"},
                               {"emitted_W", budget.emitted},
                               {"absorbed_W", budget.absorbed},
                               {"escaped_W", budget.escaped},
                               {"detected_W", budget.detected},
                               {"relative_closure", budget.closure()}};
    } else {
      meta["energy_budget"] = nullptr;  // deterministic (mirror) estimators
    }
    meta["max_bounces"] = d.simulation.maxBounces;
    meta["sampler"] = scenes::samplerName(d.simulation.sampler);
    meta["estimator"] = scenes::estimatorName(d.simulation.bidirectional);
    meta["non_finite_samples"] = nonFiniteJson(d, budget);
  }
  meta["positions"] = d.positions.size();
  meta["sensors"] = d.sensors.size();
  meta["rows"] = d.positions.size() * d.pairCount();
  meta["dark_positions"] = {{"count", dark.count}, {"first", dark.count ? nlohmann::ordered_json(dark.first) : nlohmann::ordered_json()}};
  meta["glint_version"] = glintVersion();
  meta["date"] = date;
  return meta.dump(2) + "\n";
}

SimulateSummary simulateToFolder(const scenes::SceneDesc& scene, const SimulateOptions& o, const SimulateToFolder& out) {
  const scenes::SceneDesc d = withSimulateOptions(scene, o);
  const bool rt = d.simulation.model == scenes::SimulationModel::Raytrace;
  if (out.maps > 0 && !rt) throw InputError("--maps needs --model raytrace (or simulation.model = \"raytrace\")");
  const OutputFolder folder(out.folder, "--out", isRoot());  // rank 0 writes; the other MPI ranks only compute
  // About 100 bytes a row (and 22 more for the noisy reading); the blocks keep memory small.
  const double rows = double(d.positions.size()) * double(d.sensors.size() * d.sensors.size());
  checkResources("glint simulate (" + std::to_string(d.positions.size()) + " positions)", 0, rows * (d.noise ? 122 : 100), out.folder,
                 o.maxMemory);
  const std::string csv = (fs::path(out.folder) / "measurements.csv").string();
  const raytrace::MapGrid grid = raytrace::MapGrid::of(d, out.maps);
  const fs::path mapDir = fs::path(out.folder) / "maps";
  if (out.maps > 0) createFolder(mapDir.string(), "--out");
  std::function<void(std::size_t, const raytrace::PositionPowers&)> onPosition;
  if (out.maps > 0)
    onPosition = [&](std::size_t pos, const raytrace::PositionPowers& pp) { writeMapFiles(d, grid, mapDir, pos, pp); };
  const auto t0 = std::chrono::steady_clock::now();
  const PowerSource source(d, d.positions, 0, d.simulation.model, traceOptions(d, o, rt ? out.maps : 0), onPosition);
  const std::string kind = std::string("simulate model ") + scenes::simulationModelName(d.simulation.model) + " target " +
                           std::to_string(o.targetRelError) + " maps " + std::to_string(out.maps);
  Sweep sweep(source.plan(runFingerprint(kind, d, d.simulation.samples), csv + ".journal", out.resume, o.progress, out.notice));
  CsvSink sink(d, csv, source.blockSize(), rt ? o.targetRelError : 0.0);
  sweep.run([&](std::size_t first, std::size_t count) { return source.block(first, count).pack(); }, sink);
  SimulateSummary s;
  s.csv = csv;
  s.rows = d.positions.size() * d.pairCount();
  if (!isRoot()) return s;  // rank 0 writes the files
  s.budget = sink.budget();
  s.dark = sink.dark();
  s.misses = sink.misses();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // measurements.csv and meta.json are published together.
  FileSet files;
  files.write((fs::path(out.folder) / "meta.json").string(),
              simulationMetaJson(d, d.simulation.model, o.targetRelError, s.budget, utcNowIso8601(), s.dark, s.misses));
  files.adopt(sink.finishPartial(), csv);
  files.commit();
  sweep.finish();
  return s;
}

}  // namespace glint::studies
