#pragma once
// The simulation of a scene's sweep: the power of every (emitter, receiver) pair at every
// position of [positions], by the ideal models (000 eq. 1, eq. 2) or the ray tracer
// (raytrace/transport.h). The measurement file it writes is documented in
// docs/measurements.md (rows: raytrace/sweep.h).
#include <Eigen/Core>
#include <optional>
#include <string>

#include "glint/scenes/scene_desc.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

struct SimulateOptions {
  std::optional<scenes::SimulationModel> model;  // default: the scene's simulation.model
  std::optional<std::int64_t> samples;            // raytrace: per emitter (default: simulation.samples)
  double targetRelError = 0;                      // raytrace: raytrace::TraceOptions::targetRelError
  int threads = 0;                                // 0: all; the result does not depend on it
  ProgressFn progress;
  std::optional<double> maxMemory;                // bytes (files.h: memoryLimitBytes)
};

// The scene with the options applied (model, samples), as the simulation sees it.
scenes::SceneDesc withSimulateOptions(const scenes::SceneDesc& d, const SimulateOptions& o);

// The rows of a ray-traced sweep whose standard error is above targetRelError times their
// power: the samples (simulation.samples per emitter) ran out before --target-rel-error was
// reached. Rows without power (dark, or not measured) have no relative error and are not counted.
struct TargetMisses {
  std::size_t count = 0;
  double worst = 0;                  // the largest stderr / power among them
  std::size_t position = 0, pair = 0;  // where it is: the position index, emitter * n + receiver
  // Adds the rows of `power` and `stderr_` (positions x n2, as BlockPowers holds them), the
  // first of which is position `firstIndex`. Merging in any order gives the same result.
  void add(std::size_t firstIndex, const double* power, const double* stderr_, std::size_t positions, std::size_t n2,
           double targetRelError);
  void add(const TargetMisses& other);
  // The same over a (positions x n2) power and stderr pair of matrices, rows numbered from 0.
  static TargetMisses of(const Eigen::MatrixXd& power, const Eigen::MatrixXd& stderr_, double targetRelError);
  // meta.json's target_rel_error_missed: {"rows": K, "worst": {"position", "emitter",
  // "receiver", "rel_error"} or null}, the names those of `d`'s sensors.
  std::string json(const scenes::SceneDesc& d) const;
};
struct SimulationResult {
  scenes::SimulationModel model = scenes::SimulationModel::IdealSum;
  std::int64_t samples = 0;
  double targetRelError = 0;
  std::vector<Vec3> positions;           // metres
  std::size_t sensors = 0;
  Eigen::MatrixXd power, stderr_;        // positions x sensors^2, row-major over (emitter, receiver), W
  std::optional<Eigen::MatrixXd> measured;  // the [noise] readings, same layout
  raytrace::EnergyBudget budget;         // raytrace, diffuse materials
  TargetMisses misses;                   // raytrace with targetRelError > 0
  double seconds = 0;
};

// In memory (no journal, no MPI). `d` must outlive the call only.
SimulationResult simulate(const scenes::SceneDesc& d, const SimulateOptions& o);

// The measurement file of a result: the bytes `glint simulate` writes.
std::string measurementsCsv(const scenes::SceneDesc& d, const SimulationResult& r);

// The positions of a sweep where no receiver sees light: no pair's power is above zero, so
// no localiser can place the object there.
struct DarkPositions {
  std::size_t count = 0;
  std::size_t first = 0;  // the lowest such position index, when count > 0
  // Adds the dark positions among `power` (positions x n^2, as BlockPowers and
  // SimulationResult hold them), the first of which has index `firstIndex`.
  void add(std::size_t firstIndex, const double* power, std::size_t positions, std::size_t n2);
  void add(const DarkPositions& other);
};
// The dark positions of a (positions x n^2) power matrix, rows numbered from 0.
DarkPositions darkPositions(const Eigen::MatrixXd& power);
// "K of N sweep positions leave every receiver dark (the first: position I at (x, y, z) UNIT)"
// for a sweep of `total` positions whose position `dark.first` is `first` (metres), in the
// scene's unit; empty when none is dark.
std::string darkPositionsSentence(const scenes::SceneDesc& d, const DarkPositions& dark, std::size_t total, const Vec3& first);

// "K of R rows are above --target-rel-error X: ... (the worst: W at position I, E -> R)" for a
// run of `samples` per emitter, or empty when none is.
std::string targetMissesSentence(const scenes::SceneDesc& d, const TargetMisses& m, std::size_t rows, double targetRelError,
                                 std::int64_t samples);

// meta.json of a simulation (docs/measurements.md); `date` is an ISO 8601 UTC time.
std::string simulationMetaJson(const scenes::SceneDesc& d, scenes::SimulationModel model, double targetRelError,
                               const raytrace::EnergyBudget& budget, const std::string& date, const DarkPositions& dark = {},
                               const TargetMisses& misses = {});

// `glint simulate`: streams DIR/measurements.csv block by block (journal DIR/measurements.csv.journal,
// --resume, MPI) and writes DIR/meta.json on rank 0. maps > 0 (raytrace) also writes the
// reflected irradiance over the sensor plane per position and emitter into DIR/maps.
struct SimulateToFolder {
  std::string folder;
  bool resume = false;
  int maps = 0;
  NoticeFn notice;
};
struct SimulateSummary {
  std::string csv;             // the measurement file written
  std::size_t rows = 0;
  raytrace::EnergyBudget budget;
  DarkPositions dark;          // rank 0: every position of the file, resumed blocks included
  TargetMisses misses;         // rank 0, likewise
  double seconds = 0;
};
SimulateSummary simulateToFolder(const scenes::SceneDesc& d, const SimulateOptions& o, const SimulateToFolder& out);

}  // namespace glint::studies
