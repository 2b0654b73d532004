#pragma once
// The one sweep runner of simulate, gap, calibrate and the pictures: positions in blocks,
// computed here or on the MPI ranks (parallel.h), consumed on rank 0 in block order by a
// sink, each consumed block recorded in the journal (journal.h) so that `--resume` goes on
// from the last verified block; progress after every block.
//
// Every block is a pure function of (seed, its positions, their stream indices), so a
// resumed or distributed run gives the same bytes as one uninterrupted process.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "glint/raytrace/transport.h"
#include "glint/scenes/scene_desc.h"

namespace glint::studies {

class Journal;

// Progress of a sweep: positions done of total (on rank 0, after every block).
using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;
// A line for the user about the run itself ("resume: ..."); the command line prints it.
using NoticeFn = std::function<void(const std::string&)>;

struct SweepPlan {
  std::size_t total = 0;    // positions
  std::size_t block = 1;    // positions per block
  std::string journal;      // the journal's path; empty: no journal (nothing to resume)
  std::string fingerprint;  // everything the blocks depend on (sceneFingerprint + options)
  bool resume = false;
  ProgressFn progress;
  NoticeFn notice;
};

// Receives the blocks on rank 0.
class SweepSink {
public:
  virtual ~SweepSink() = default;
  // Resuming: the journal's payloads of blocks 0 .. k-1. Returns how many of them the sink
  // takes (it may check its own files and take fewer; 0 starts afresh).
  virtual std::size_t restore(const std::vector<std::string>& payloads) = 0;
  // Called once before the first block computed by this run (after restore).
  virtual void begin(std::size_t firstBlock) = 0;
  // Block `b`'s bytes, in block order; returns what the journal keeps for it.
  virtual std::string consume(std::size_t b, const std::string& bytes) = 0;
  // The run stopped on bad input: no resume can help, so the sink removes its partial files.
  virtual void abandon() {}
};

// work(first, count): the bytes of positions first .. first + count - 1.
using BlockWork = std::function<std::string(std::size_t first, std::size_t count)>;

class Sweep {
public:
  explicit Sweep(SweepPlan plan);
  ~Sweep();
  // Runs every block the sink did not restore. On the other MPI ranks this only computes.
  void run(const BlockWork& work, SweepSink& sink);
  // Deletes the journal: call once every output of the run is in place.
  void finish();
  std::size_t resumedBlocks() const { return m_resumed; }

private:
  SweepPlan m_plan;
  std::unique_ptr<Journal> m_journal;
  std::size_t m_resumed = 0;
};

// What a run's outputs depend on besides its options: the scene file's bytes, the --set
// overrides and the bytes of the mesh file it loads ("scene SHA overrides ... mesh SHA").
std::string sceneFingerprint(const scenes::SceneDesc& d);
// Its part for the files the scene reads besides itself (meshes, measured BRDF tables,
// datasheet patterns): " mesh SHA ..." (" mesh none" and nothing more when it reads none).
std::string sceneFilesFingerprint(const scenes::SceneDesc& d);
// A traced sweep's fingerprint: "KIND", the scene's, the seed, samples, bounces and glint's version.
std::string runFingerprint(const std::string& kind, const scenes::SceneDesc& d, std::int64_t samples);

// ---- Powers of a set of positions ------------------------------------------------------

// One position's readings of every pair, row-major over (emitter, receiver).
struct BlockPowers {
  std::vector<double> power, stderr_;  // positions x n^2
  raytrace::EnergyBudget budget;       // summed over the block's positions in order
  // The bytes of a journal record and of an MPI message: a layout tag, then the values.
  // unpack throws InternalError on bytes of another layout or size (a journal's reader then
  // trusts the record no further).
  std::string pack() const;
  static BlockPowers unpack(const std::string& bytes);
};

// The powers of `positions` by `model`; position i draws from the streams of position index
// streamOffset + i (optics/streams.h), so the scene's own sweep with offset 0 is `glint
// simulate`'s. Ideal models: the scene's gain, no standard error; a position on a sensor
// (a non-finite power) is an InputError. onPosition (raytrace) sees every position's full
// result where it was computed.
class PowerSource {
public:
  PowerSource(const scenes::SceneDesc& d, scenes::PositionSet positions, std::uint64_t streamOffset,
              scenes::SimulationModel model, const raytrace::TraceOptions& options,
              std::function<void(std::size_t, const raytrace::PositionPowers&)> onPosition = {});
  ~PowerSource();
  std::size_t size() const { return m_positions.size(); }
  std::size_t blockSize() const;  // raytrace::kRaytraceBlock, or about 65536 rows for the ideal models
  const scenes::PositionSet& positions() const { return m_positions; }
  std::size_t sensors() const { return m_d.sensors.size(); }
  BlockPowers block(std::size_t first, std::size_t count) const;
  // The plan of this source's sweep (its positions, its blocks) for a run.
  SweepPlan plan(std::string fingerprint, std::string journal = {}, bool resume = false, ProgressFn progress = {},
                 NoticeFn notice = {}) const;

private:
  const scenes::SceneDesc& m_d;
  scenes::PositionSet m_positions;
  std::uint64_t m_offset;
  scenes::SimulationModel m_model;
  std::function<void(std::size_t, const raytrace::PositionPowers&)> m_onPosition;
  std::unique_ptr<scenes::ObjectGeometry> m_geometry;
  std::unique_ptr<raytrace::Transport> m_transport;
};

// A whole set of positions' powers in memory (positions x n^2).
struct SweepPowers {
  std::vector<Vec3> positions;
  Eigen::MatrixXd power, stderr_;
  raytrace::EnergyBudget budget;
};

// Runs `source` through `sweep` into memory (the caller finishes the sweep once its outputs
// are written). On every MPI rank the result is the whole matrix (rank 0's, broadcast), so
// all ranks go on with the same data.
SweepPowers runPowers(const PowerSource& source, Sweep& sweep);

// The trace options of the scene's [simulation] (samples, bounces, seed, sampler, estimator)
// with `samples` per emitter and `threads`.
raytrace::TraceOptions traceOptionsOf(const scenes::SceneDesc& d, std::int64_t samples, int threads);

// The budget's non-finite sample counts (raytrace::EnergyBudget::nonFinite) as (name, count)
// for every emitter of the scene, in the scene's order (0 where the budget has none), and for
// a lone receiver whose receiver-side samples (the bidirectional estimator) met one.
std::vector<std::pair<std::string, std::int64_t>> nonFinitePerEmitter(const scenes::SceneDesc& d, const raytrace::EnergyBudget& budget);

// Traced powers of every position of `positions` into memory, without a journal.
SweepPowers tracePositions(const scenes::SceneDesc& d, const scenes::PositionSet& positions, std::uint64_t streamOffset,
                           std::int64_t samples, int threads, const ProgressFn& progress = {});

}  // namespace glint::studies
