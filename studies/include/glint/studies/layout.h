#pragma once
// Where to put the sensors (docs/layout.md): 000 Section IX and 004 over the scene's study
// volume (the [gap] sweep, else [positions]), and the layout optimiser (layout_opt.h) with
// the CRLB or the ray-traced gap as its objective.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "glint/localizer/layout.h"
#include "glint/localizer/types.h"
#include "glint/scenes/scene_desc.h"
#include "glint/studies/array.h"
#include "glint/studies/layout_opt.h"

namespace glint::studies {

// The sensors must lie in one horizontal plane z = const for the 2-D layout tools; InputError
// naming the sensor otherwise. Returns that z (metres).
double sensorPlaneZ(const scenes::SceneDesc& d);

// The measures at one position of the study volume.
struct PositionMeasures {
  double minAngle = NAN, medianAngle = NAN;  // degrees, between the sensor triangles' intersection curves
  double crlb = NAN, gdop = NAN;             // sqrt(trace) of the CRLB (1 % noise, gain unknown, sum model), m
  double esProduct = NAN, esVolume = NAN;    // 004's measures
};
PositionMeasures measuresAt(const localizer::Array& a, const Vec3& p, double gain);

struct LayoutAnalysis {
  std::string scene;
  std::vector<std::string> names;
  std::vector<localizer::TriangleCentre> triangles;  // every triangle's circumcentre
  double coincidence = 0;  // spread of the circumcentres / spread of the sensors
  bool degenerate = false, nearlyDegenerate = false;
  // 000 eq. 20 for four sensors.
  struct Eq20 {
    std::optional<std::array<Vec2, 4>> centres;  // nullopt: three sensors are collinear
    int rank = 0;
    double conditionNumber = NAN, roundTripError = NAN;
  };
  std::optional<Eq20> eq20;
  std::vector<Vec3> positions;
  std::vector<PositionMeasures> measures;
  double worstCrlb = 0, meanCrlb = NAN, minAngle = 180;  // minAngle NaN: fewer than two curves
  std::size_t singular = 0;  // positions where the Fisher matrix is singular
  SceneIdentifiability identifiability;  // array.h: the layout's, gain unknown and known
};
LayoutAnalysis analyzeLayout(const scenes::SceneDesc& d);
// centres.csv, layout.csv, layout.npy and analysis.json into `dir`.
void writeLayoutFiles(const LayoutAnalysis& a, const std::string& dir);

enum class LayoutObjective { CrlbWorst, CrlbMean, GapRms };
const char* layoutObjectiveName(LayoutObjective o);

struct LayoutOptimizeOptions {
  Polygon board;              // metres
  std::size_t sensors = 0;    // 0: the scene's; more: copies of the last sensor
  LayoutObjective objective = LayoutObjective::CrlbWorst;
  std::string method = "selig";  // the localiser of gap-rms
  double minSpacing_m = 0;
  OptimizeOptions optimizer;  // seed, restarts, evaluations (minSpacing is set from minSpacing_m)
  std::function<void(int start, int of, double best)> progress;
};
struct LayoutOptimizeResult {
  scenes::SceneDesc scene;   // the scene with the optimised layout's N sensors (positions: the start)
  std::vector<Vec2> initial, best;  // metres
  double initialObjective = 0, objective = 0;
  int evaluations = 0;
  std::size_t positions = 0;
  bool startOutsideBoard = false;
};
LayoutOptimizeResult optimizeSensorLayout(const scenes::SceneDesc& d, const LayoutOptimizeOptions& o);
// The optimised scene as TOML, with a comment naming the run.
std::string optimisedSceneToml(const LayoutOptimizeResult& r, LayoutObjective objective);
// The before/after table as printed by `glint layout optimize`.
std::string layoutOptimizeTable(const LayoutOptimizeResult& r, LayoutObjective objective);

}  // namespace glint::studies
