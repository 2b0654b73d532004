#pragma once
// Pieces shared by `glint gap` and `glint calibrate` (issue 5): the sensor array of a scene,
// and a ray-traced sweep gathered into matrices.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common.h"
#include "glint/localizer/calibrated.h"
#include "glint/localizer/methods.h"
#include "glint/localizer/types.h"
#include "glint/scenes/scene_desc.h"

namespace glint::app {

localizer::Array arrayOf(const scenes::SceneDesc& d);
// The best common gain of a position for an ideal model: least squares in ln P, i.e. the
// geometric mean of P / P_model over the pairs that see light (P_model = raytrace::idealPower,
// which carries the scene's gain: the result multiplies it). power(e, r) gives the readings.
// NaN when no pair sees light.
double bestCommonGain(const scenes::SceneDesc& d, scenes::SimulationModel model, const Vec3& p,
                      const std::function<double(std::size_t, std::size_t)>& power);
// The localisers named by a --method / --methods list (names or "all", in the order given);
// InputError naming `flag` for an unknown name or an empty list.
std::vector<localizer::Method> chooseMethods(const std::string& flag, const std::vector<std::string>& names);
std::vector<Vec3> sensorNormals(const scenes::SceneDesc& d);

// Ray-traced powers of every position of `sweep` (positions x n^2, row-major over (emitter,
// receiver)). Position i draws from the streams of position index streamOffset + i, so a
// sweep equal to [positions] with offset 0 reproduces `glint simulate --model raytrace`.
struct SweepPowers {
  std::vector<Vec3> positions;
  Eigen::MatrixXd power, stderr_;
};
// With a journal, every block's powers are appended to journal->path (a line of %.17g
// numbers, flushed) as they arrive; with journal->resume the blocks found there are not
// traced again (a journal of another run, by its first line, is an input error). The caller
// removes the journal once its outputs are written (issue 8: --resume of gap and calibrate).
struct SweepJournal {
  std::string path, fingerprint;
  bool resume = false;
};
SweepPowers traceSweep(const scenes::SceneDesc& d, const scenes::PositionSet& sweep, std::uint64_t streamOffset,
                       std::int64_t samples, int threads, const ProgressFn& progress, const SweepJournal* journal = nullptr);

// The stream offset of calibration sweeps: 2^32, far from any gap or simulate position index.
inline constexpr std::uint64_t kCalibrationStreams = 1ull << 32;

// Loads a calibrated model and checks it belongs to the scene's array (names, order,
// positions within 1 um): InputError naming the file otherwise.
localizer::CalibratedModel loadModelFor(const std::string& path, const localizer::Array& a);

}  // namespace glint::app
