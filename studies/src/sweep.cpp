#include "glint/studies/sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/scenes/build.h"
#include "glint/studies/files.h"
#include "glint/studies/journal.h"
#include "glint/studies/parallel.h"

namespace glint::studies {

namespace fs = std::filesystem;

Sweep::Sweep(SweepPlan plan) : m_plan(std::move(plan)) {}
Sweep::~Sweep() = default;

void Sweep::run(const BlockWork& work, SweepSink& sink) {
  const std::size_t total = m_plan.total, block = std::max<std::size_t>(1, m_plan.block);
  const std::size_t blocks = (total + block - 1) / block;
  constexpr std::uint64_t kFailed = ~std::uint64_t(0);
  std::uint64_t start = 0;
  if (isRoot()) try {
      std::size_t have = 0;
      if (!m_plan.journal.empty()) {
        const bool exists = fs::exists(m_plan.journal);
        if (m_plan.resume && !exists && m_plan.notice)
          m_plan.notice("resume: no journal " + m_plan.journal + ": starting from the beginning");
        m_journal = std::make_unique<Journal>(
            m_plan.journal, m_plan.fingerprint + " positions " + std::to_string(total) + " block " + std::to_string(block),
            m_plan.resume && exists);
        if (m_plan.resume && exists && !m_journal->resumed() && m_plan.notice)
          m_plan.notice("resume: " + m_plan.journal + " holds no block (its run stopped while starting it): starting from the beginning");
        if (m_journal->resumed()) {
          have = std::min(blocks, sink.restore(m_journal->payloads()));
          m_journal->keep(have);
          if (m_plan.notice)
            m_plan.notice("resume: " + std::to_string(have) + " of " + std::to_string(blocks) + " blocks from " + m_plan.journal +
                          (have < blocks ? ", going on from position " + std::to_string(have * block) : ""));
        }
      }
      sink.begin(have);
      start = have;
    } catch (...) {
      // The other ranks wait for the start block: tell them to give up, then report here.
      std::uint64_t failed = kFailed;
      broadcast(failed);
      throw;
    }
  // Every rank must agree on where to start: rank 0 decides (the others only compute).
  broadcast(start);
  if (start == kFailed) return;
  m_resumed = std::size_t(start);
  const std::size_t first = std::size_t(start);
  try {
    distributeBlocks(
        blocks - first,
        [&](std::size_t k) {
          const std::size_t b0 = (first + k) * block;
          return work(b0, std::min(block, total - b0));
        },
        [&](std::size_t k, const std::string& bytes) {
          const std::string payload = sink.consume(first + k, bytes);
          if (m_journal) m_journal->append(payload);
          if (m_plan.progress) m_plan.progress(std::min(total, (first + k + 1) * block), total);
        });
  } catch (const InputError&) {
    // Bad input found mid-sweep: the same input would fail again, so nothing is kept.
    if (m_journal) m_journal->finish();
    sink.abandon();
    throw;
  }
}

void Sweep::finish() {
  if (m_journal) m_journal->finish();
}

std::string sceneFingerprint(const scenes::SceneDesc& d) {
  std::string s = "scene " + sha256Hex(d.source) + " overrides";
  for (const auto& ov : d.overrides) s += " " + ov;
  return s + sceneFilesFingerprint(d);
}

std::string sceneFilesFingerprint(const scenes::SceneDesc& d) {
  std::string s = " mesh " + (scenes::isMesh(d.object.shape) ? sha256File(d.object.meshPath) : std::string("none"));
  // The files the scene reads besides itself: the fixed objects' meshes, measured BRDF tables.
  for (const auto& f : d.fixedObjects)
    if (scenes::isMesh(f.object.shape)) s += " fixed-mesh " + std::to_string(f.index) + " " + sha256File(f.object.meshPath);
  std::vector<const scenes::MaterialDesc*> materials{&d.material};
  for (const auto& [part, m] : d.object.materialMap) materials.push_back(&m);
  for (const auto& f : d.fixedObjects) {
    materials.push_back(&f.material);
    for (const auto& [part, m] : f.object.materialMap) materials.push_back(&m);
  }
  if (d.board) materials.push_back(&d.board->material);
  for (std::size_t i = 0; i < materials.size(); ++i) {
    const scenes::MaterialDesc& m = *materials[i];
    for (const auto& c : m.components) materials.push_back(&c);
    if (m.model == scenes::MaterialModel::Measured) s += " brdf " + sha256File(m.filePath);
  }
  // Datasheet patterns as parsed (a pattern file's numbers, read once at parse time).
  for (const auto& sensor : d.sensors) {
    if (sensor.emitter.pattern()) s += " emitter " + sensor.name + " " + sha256Hex(sensor.emitter.pattern()->fingerprint());
    if (sensor.receiver.pattern()) s += " receiver " + sensor.name + " " + sha256Hex(sensor.receiver.pattern()->fingerprint());
    if (sensor.emitter.pattern90()) s += " emitter90 " + sensor.name + " " + sha256Hex(sensor.emitter.pattern90()->fingerprint());
    if (sensor.receiver.pattern90()) s += " receiver90 " + sensor.name + " " + sha256Hex(sensor.receiver.pattern90()->fingerprint());
  }
  return s;
}

std::string runFingerprint(const std::string& kind, const scenes::SceneDesc& d, std::int64_t samples) {
  return kind + " " + sceneFingerprint(d) + " seed " + std::to_string(d.simulation.seed) + " samples " + std::to_string(samples) +
         " bounces " + std::to_string(d.simulation.maxBounces) + " sampler " + scenes::samplerName(d.simulation.sampler) +
         (d.simulation.bidirectional ? " estimator bidirectional" : "") + " glint " + glintVersion();
}

// ---- BlockPowers ------------------------------------------------------------------------

// The layout of BlockPowers::pack: "GBP2" (the samples drawn after the budget).
constexpr char kBlockLayout[8] = {'G', 'B', 'P', '2', 0, 0, 0, 0};

std::string BlockPowers::pack() const {
  const std::uint64_t n = power.size(), m = budget.nonFinite.size();
  const double b[4] = {budget.emitted, budget.absorbed, budget.escaped, budget.detected};
  const std::int64_t used[4] = {budget.sampleRuns, budget.samples, budget.samplesMin, budget.samplesMax};
  std::string s(sizeof kBlockLayout + sizeof n + 2 * n * sizeof(double) + sizeof b + 1 + sizeof used + sizeof m + m * sizeof(std::int64_t),
                '\0');
  char* p = s.data();
  std::memcpy(p, kBlockLayout, sizeof kBlockLayout), p += sizeof kBlockLayout;
  std::memcpy(p, &n, sizeof n), p += sizeof n;
  std::memcpy(p, power.data(), n * sizeof(double)), p += n * sizeof(double);
  std::memcpy(p, stderr_.data(), n * sizeof(double)), p += n * sizeof(double);
  std::memcpy(p, b, sizeof b), p += sizeof b;
  *p++ = budget.valid ? 1 : 0;
  std::memcpy(p, used, sizeof used), p += sizeof used;
  std::memcpy(p, &m, sizeof m), p += sizeof m;
  if (m) std::memcpy(p, budget.nonFinite.data(), m * sizeof(std::int64_t));
  return s;
}

BlockPowers BlockPowers::unpack(const std::string& tagged) {
  BlockPowers out;
  std::uint64_t n = 0;
  GLINT_CHECK(tagged.size() >= sizeof kBlockLayout + sizeof n && std::memcmp(tagged.data(), kBlockLayout, sizeof kBlockLayout) == 0,
              "block of " << tagged.size() << " bytes without the layout tag");
  const std::string_view bytes(tagged.data() + sizeof kBlockLayout, tagged.size() - sizeof kBlockLayout);
  std::memcpy(&n, bytes.data(), sizeof n);
  const double* b = nullptr;
  const std::size_t fixed = sizeof n + 2 * n * sizeof(double) + 4 * sizeof(double) + 1 + 4 * sizeof(std::int64_t);
  std::uint64_t m = 0;
  GLINT_CHECK(n < (1ull << 40) && bytes.size() >= fixed + sizeof m, "block of " << bytes.size() << " bytes for " << n << " values");
  std::memcpy(&m, bytes.data() + fixed, sizeof m);
  GLINT_CHECK(m < (1ull << 20) && bytes.size() == fixed + sizeof m + m * sizeof(std::int64_t),
              "block of " << bytes.size() << " bytes for " << n << " values and " << m << " counts");
  const char* p = bytes.data() + sizeof n;
  out.power.resize(n), out.stderr_.resize(n);
  std::memcpy(out.power.data(), p, n * sizeof(double)), p += n * sizeof(double);
  std::memcpy(out.stderr_.data(), p, n * sizeof(double)), p += n * sizeof(double);
  double v[4];
  std::memcpy(v, p, sizeof v), p += sizeof v;
  b = v;
  out.budget.emitted = b[0], out.budget.absorbed = b[1], out.budget.escaped = b[2], out.budget.detected = b[3];
  out.budget.valid = *p++ != 0;
  std::int64_t used[4];
  std::memcpy(used, p, sizeof used);
  out.budget.sampleRuns = used[0], out.budget.samples = used[1], out.budget.samplesMin = used[2], out.budget.samplesMax = used[3];
  out.budget.nonFinite.resize(m);
  if (m) std::memcpy(out.budget.nonFinite.data(), bytes.data() + fixed + sizeof m, m * sizeof(std::int64_t));
  return out;
}

// ---- PowerSource ------------------------------------------------------------------------

PowerSource::PowerSource(const scenes::SceneDesc& d, scenes::PositionSet positions, std::uint64_t streamOffset,
                         scenes::SimulationModel model, const raytrace::TraceOptions& options,
                         std::function<void(std::size_t, const raytrace::PositionPowers&)> onPosition)
    : m_d(d), m_positions(std::move(positions)), m_offset(streamOffset), m_model(model), m_onPosition(std::move(onPosition)) {
  if (model == scenes::SimulationModel::Raytrace) {
    m_geometry = std::make_unique<scenes::ObjectGeometry>(scenes::buildObject(d, 0));
    m_transport = std::make_unique<raytrace::Transport>(d, *m_geometry, options);
  }
}

PowerSource::~PowerSource() = default;

// Ideal blocks hold about 65536 rows whatever the sensor count (4096 positions of 4 sensors,
// one position of 256 or more), so that memory does not grow with the sensors squared.
std::size_t PowerSource::blockSize() const {
  if (m_transport) return raytrace::kRaytraceBlock;
  const std::size_t n2 = std::max<std::size_t>(1, m_d.sensors.size() * m_d.sensors.size());
  return std::clamp<std::size_t>(65536 / n2, 1, 4096);
}

SweepPlan PowerSource::plan(std::string fingerprint, std::string journal, bool resume, ProgressFn progress, NoticeFn notice) const {
  SweepPlan p;
  p.total = size();
  p.block = blockSize();
  p.fingerprint = std::move(fingerprint);
  p.journal = std::move(journal);
  p.resume = resume;
  p.progress = std::move(progress);
  p.notice = std::move(notice);
  return p;
}

BlockPowers PowerSource::block(std::size_t first, std::size_t count) const {
  const std::size_t n = m_d.sensors.size(), n2 = n * n;
  BlockPowers out;
  out.power.assign(count * n2, 0.0);
  out.stderr_.assign(count * n2, 0.0);
  if (!m_transport) {
    const optics::IdealModel model = *scenes::idealModelOf(m_model);
    for (std::size_t i = 0; i < count; ++i) {
      const Vec3 p = m_positions.at(first + i);
      for (std::size_t k = 0; k < n2; ++k) {
        if (!m_d.measured(k / n, k % n)) {  // no reading (NaN, as in localizer::Measurements)
          out.power[i * n2 + k] = out.stderr_[i * n2 + k] = std::nan("");
          continue;
        }
        const double P = raytrace::idealPower(m_d, model, p, k / n, k % n);
        // A position on top of a sensor makes the model singular: not a number to write.
        if (!std::isfinite(P))
          throw InputError(m_d.path + ": position " + std::to_string(first + i) + " " + scenes::pointIn(p, m_d.units) +
                           " coincides with a sensor: the ideal model is singular there");
        out.power[i * n2 + k] = P;
      }
    }
    return out;
  }
  std::vector<Vec3> ps;
  for (std::size_t i = 0; i < count; ++i) ps.push_back(m_positions.at(first + i));
  const std::vector<raytrace::PositionPowers> results = m_transport->simulateBlock(std::size_t(m_offset + first), ps);
  for (std::size_t i = 0; i < count; ++i) {
    const raytrace::PositionPowers& pp = results[i];
    out.budget.add(pp.budget);
    for (std::size_t k = 0; k < n2; ++k) out.power[i * n2 + k] = pp.pairs[k].power, out.stderr_[i * n2 + k] = pp.pairs[k].stderr_W;
    if (m_onPosition) m_onPosition(first + i, pp);
  }
  return out;
}

// ---- Powers into memory -----------------------------------------------------------------

namespace {

class MatrixSink : public SweepSink {
public:
  MatrixSink(SweepPowers& out, std::size_t n2, std::size_t block) : m_out(out), m_n2(n2), m_block(block) {}
  std::size_t restore(const std::vector<std::string>& payloads) override {
    std::size_t k = 0;
    for (; k < payloads.size(); ++k)
      if (!fill(k, payloads[k])) break;
    return k;
  }
  void begin(std::size_t firstBlock) override {
    // Blocks not restored start from nothing (a partly restored budget is kept).
    (void)firstBlock;
  }
  std::string consume(std::size_t b, const std::string& bytes) override {
    GLINT_CHECK(fill(b, bytes), "block " << b << " does not fit the sweep");
    return bytes;
  }

private:
  bool fill(std::size_t b, const std::string& bytes) {
    BlockPowers bp;
    try {
      bp = BlockPowers::unpack(bytes);
    } catch (const InternalError&) {
      return false;
    }
    const std::size_t rows = std::size_t(m_out.power.rows()), b0 = b * m_block;
    if (b0 >= rows || bp.power.size() != std::min(m_block, rows - b0) * m_n2) return false;
    for (std::size_t v = 0; v < bp.power.size(); ++v) {
      m_out.power(Eigen::Index(b0 + v / m_n2), Eigen::Index(v % m_n2)) = bp.power[v];
      m_out.stderr_(Eigen::Index(b0 + v / m_n2), Eigen::Index(v % m_n2)) = bp.stderr_[v];
    }
    m_out.budget.add(bp.budget);
    return true;
  }
  SweepPowers& m_out;
  std::size_t m_n2, m_block;
};

void broadcastMatrices(SweepPowers& out) {
  if (worldSize() <= 1) return;
  const std::size_t np = std::size_t(out.power.size()) * sizeof(double);
  std::string bytes;
  if (isRoot()) {
    bytes.resize(2 * np);
    std::memcpy(bytes.data(), out.power.data(), np);
    std::memcpy(bytes.data() + np, out.stderr_.data(), np);
  }
  broadcastBytes(bytes);
  std::memcpy(out.power.data(), bytes.data(), np);
  std::memcpy(out.stderr_.data(), bytes.data() + np, np);
}

}  // namespace

SweepPowers runPowers(const PowerSource& source, Sweep& sweep) {
  const std::size_t n2 = source.sensors() * source.sensors(), total = source.size();
  SweepPowers out;
  for (std::size_t i = 0; i < total; ++i) out.positions.push_back(source.positions().at(i));
  out.power = Eigen::MatrixXd::Zero(Eigen::Index(total), Eigen::Index(n2));
  out.stderr_ = Eigen::MatrixXd::Zero(Eigen::Index(total), Eigen::Index(n2));
  MatrixSink sink(out, n2, source.blockSize());
  sweep.run([&](std::size_t first, std::size_t count) { return source.block(first, count).pack(); }, sink);
  broadcastMatrices(out);
  return out;
}

raytrace::TraceOptions traceOptionsOf(const scenes::SceneDesc& d, std::int64_t samples, int threads) {
  raytrace::TraceOptions t;
  t.samples = samples;
  t.maxBounces = int(d.simulation.maxBounces);
  t.seed = d.simulation.seed;
  t.sampler = d.simulation.sampler;
  t.bidirectional = d.simulation.bidirectional;
  t.threads = threads;
  // Fault injection for the tests of the non-finite count (TraceOptions::faultNonFiniteEvery).
  if (const char* every = std::getenv("GLINT_FAULT_NONFINITE_EVERY")) t.faultNonFiniteEvery = std::atoll(every);
  t.faultNonFiniteTerms = std::getenv("GLINT_FAULT_NONFINITE_TERMS") != nullptr;  // TraceOptions::faultNonFiniteTerms
  return t;
}

std::vector<std::pair<std::string, std::int64_t>> nonFinitePerEmitter(const scenes::SceneDesc& d, const raytrace::EnergyBudget& budget) {
  std::vector<std::pair<std::string, std::int64_t>> out;
  for (std::size_t k = 0; k < d.sensors.size(); ++k) {
    const std::int64_t c = k < budget.nonFinite.size() ? budget.nonFinite[k] : 0;
    // A lone receiver appears when the bidirectional estimator's receiver side met one.
    if (d.sensors[k].emits() || c > 0) out.emplace_back(d.sensors[k].name, c);
  }
  return out;
}

SweepPowers tracePositions(const scenes::SceneDesc& d, const scenes::PositionSet& positions, std::uint64_t streamOffset,
                           std::int64_t samples, int threads, const ProgressFn& progress) {
  const PowerSource source(d, positions, streamOffset, scenes::SimulationModel::Raytrace, traceOptionsOf(d, samples, threads));
  Sweep sweep(source.plan("", "", false, progress));
  return runPowers(source, sweep);
}

}  // namespace glint::studies
