#pragma once
// The gap study (docs/gap.md): how far the ideal model of 000 (eq. 1, eq. 2) is from the
// ray-traced physics. Every localiser, under each assumed model, on three inputs over the
// scene's gap sweep ([gap], else [positions]):
//   ideal     the assumed model's own powers (the control: every method must land on the truth)
//   raytrace  the ray-traced powers (position i uses simulate's streams for index i)
//   noisy     the ray-traced powers through the scene's [noise] reading (with [noise] only)
// plus the calibrated localiser (localizer/calibrated.h) on the last two when a model is
// given. Errors are measured against the object's reference point, the surface point nearest
// the estimate, and the pairs' glint points (scenes/surface.h).
#include <optional>
#include <string>
#include <vector>

#include "glint/localizer/calibrated.h"
#include "glint/localizer/registry.h"
#include "glint/scenes/scene_desc.h"
#include "glint/studies/localize.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

enum class GapInput { Ideal, Raytrace, Noisy };
const char* gapInputName(GapInput in);

// An entry of the model axis: an ideal law, or the calibrated model.
struct AssumedModel {
  bool calibrated = false;
  optics::IdealModel ideal = optics::IdealModel::Sum;
  std::string name() const { return calibrated ? "calibrated" : optics::idealModelName(ideal); }
};

struct GapOptions {
  std::vector<const localizer::Method*> methods;                                 // empty: all
  std::vector<optics::IdealModel> models{optics::IdealModel::Sum, optics::IdealModel::Product};
  std::optional<localizer::CalibratedModel> calibrated;
  std::string calibratedFile;  // the model file's name, as summary.json records it
  // What the localisers are told of the gain. known: the scene's simulation.gain on the
  // ideal input, 1 for the calibrated model, and on the ray-traced and noisy inputs the
  // sweep's common gain per ideal model (the geometric mean of the positions' best common
  // gains: a gain calibrated once, not per position).
  GainSetting gain;
  int threads = 0;             // 0: all; the result does not depend on it
  ProgressFn progress;
  NoticeFn notice;
  std::string journal;  // the traced blocks' journal (DIR/gap.journal); empty: none
  bool resume = false;
  std::string outputFolder;          // where the files will go: its free space is checked first
  std::optional<double> maxMemory;   // bytes (files.h: memoryLimitBytes)
};

struct GapRow {
  bool present = false;     // run (the calibrated model: ml on the raytrace and noisy inputs only)
  localizer::Estimate est;  // est.status Unsupported: the method does not support the model
  Vec3 err = Vec3::Constant(NAN), surf = Vec3::Constant(NAN), glint = Vec3::Constant(NAN);
  double glintNearest = NAN;
  Vec3 truth = Vec3::Zero();
};

// Order statistics of a sample; percentiles by linear interpolation between order
// statistics (numpy's default).
struct GapStats {
  std::size_t n = 0;
  double mean = NAN, median = NAN, rms = NAN, p95 = NAN, max = NAN;
  static GapStats of(const std::vector<double>& v);
};

struct GapEntry {
  std::string input, model, method;
  std::size_t positions = 0, ok = 0;
  std::size_t inPlane = 0;             // of the ok, the estimates in the array's plane (ArrayPlane)
  std::size_t onBoxFace = 0;           // the calibrated model's: of the ok, those on a face of its box (CalibratedModel::onFace)
  std::vector<std::size_t> statuses;   // positions per localizer::Status (kStatuses order)
  GapStats err, surf, glint, nearest;  // metres
  Vec3 bias = Vec3::Constant(NAN);     // mean of estimate - truth over the ok positions
  std::string closest;                 // "centre", "surface" or "glint": the smallest median
};

struct GapResult {
  bool complete = false;  // false on MPI ranks other than 0 (they only traced)
  // The run.
  std::string scene, sceneSha256, shape, material;  // shape and material names (the tracked object)
  // The fixed objects beside it, each "objects[I]: SHAPE (MATERIAL)"; empty for one object.
  std::vector<std::string> fixedObjects;
  // Per emitter (name, count): the traced samples that met a NaN or an infinity, dropped
  // (raytrace::EnergyBudget::nonFinite); summary.json non_finite_samples.
  std::vector<std::pair<std::string, std::int64_t>> nonFinite;
  std::string lengthUnit;                           // the scene's length unit (m, cm, mm)
  std::vector<std::string> overrides;
  std::uint64_t seed = 0;
  std::int64_t samples = 0, maxBounces = 0;
  std::string sampler;  // raytrace::TraceOptions::sampler: "sobol" or "independent"
  std::string estimator;  // simulation.estimator: "emitter" or "bidirectional"
  double layoutDiameter = 0;
  std::vector<std::string> sensors;  // names
  std::vector<Vec3> positions;
  std::vector<GapInput> inputs;
  std::vector<AssumedModel> models;
  std::vector<std::string> methods;
  std::size_t idealModels = 0;  // models[0 .. idealModels) are the ideal laws
  GainSetting gain;
  std::vector<double> givenGain;  // [input * models + model]: the gain the localisers were told (NaN: unknown)
  // rows[((i * inputs + in) * models + mo) * methods + me]
  std::vector<GapRow> rows;
  const GapRow& row(std::size_t i, std::size_t in, std::size_t mo, std::size_t me) const {
    return rows[((i * inputs.size() + in) * models.size() + mo) * methods.size() + me];
  }
  // The ray-traced powers (positions x n^2) and, per position and ideal model, the best
  // common gain; per pair the fitted range-sum exponent (ln P = a - k ln s).
  Eigen::MatrixXd power, stderr_;
  std::vector<std::vector<double>> gains;  // [position][ideal model]
  std::vector<double> exponent;
  double globalExponent = NAN;
  std::vector<GapStats> intensityGap;  // per ideal model: |ln(P / (g P_ideal))| over the lit pairs
  std::vector<GapEntry> entries;       // one per (input, model, method) that ran
  // The calibrated model, when given.
  std::string calibratedFile, calibratedForm, calibratedProvenance;
  std::string calibratedScene;  // modelSceneWarning of the model against the study's scene ("": the same light)
  Vec3 calibratedLo = Vec3::Zero(), calibratedHi = Vec3::Zero();  // its box (m)
  std::size_t atCalibrationNodes = 0;
  // With [noise] and a calibrated model: per position, the sqrt(trace) of the Cramer-Rao bound
  // against the model at the scene's [noise] (crlbOver with sceneReadingSigma; NaN where there
  // is none), the gain known or not as the calibrated localiser was told; empty otherwise.
  std::vector<double> noiseBound;
  double traceSeconds = 0;
  std::string journal;  // the traced blocks' journal, until the outputs are written

  // The best ideal-model method on the ray-traced input (ok at >= 90 % of the positions,
  // lowest RMS) and the calibrated entry there; nullptr when there is none.
  const GapEntry* bestIdealRaytrace() const;
  const GapEntry* calibratedRaytrace() const;
  const GapEntry* calibratedNoisy() const;  // the calibrated entry on the noisy input (nullptr: none)
};

// Where a study's rows go as they are computed, chunk by chunk in position order, when they
// should not stay in memory (GapResult::rows is then empty; the summary and the traced
// powers stay). rows holds positions first .. first + count - 1, as GapResult::row orders them.
class GapStream {
public:
  virtual ~GapStream() = default;
  virtual void rows(const GapResult& r, const std::vector<GapRow>& rows, std::size_t first, std::size_t count) = 0;
};

GapResult runGap(const scenes::SceneDesc& d, const GapOptions& o, GapStream* stream = nullptr);
// `glint gap`: the study with its rows streamed into DIR's gap.csv and gap.npy (memory does
// not grow with the rows), then the other three files; all five published together, then the
// journal removed. Returns the result without rows.
GapResult runGapToFolder(const scenes::SceneDesc& d, const GapOptions& o, const std::string& dir);

// The five outputs (docs/gap.md) and their writer, which publishes them together.
std::string gapCsv(const GapResult& r);
std::string gapNpy(const GapResult& r);  // (positions, inputs, models, methods, 12) float64
std::string pairsCsv(const scenes::SceneDesc& d, const GapResult& r);
std::string gapSummaryJson(const GapResult& r);
std::string gapSummaryMarkdown(const GapResult& r);
// Writes gap.csv, gap.npy, pairs.csv, summary.json and summary.md into `dir` (all or none),
// then removes the run's journal.
void writeGapFiles(const scenes::SceneDesc& d, const GapResult& r, const std::string& dir);
// The same five files added to a set published with other outputs (the report's).
class FileSet;
void addGapFiles(FileSet& files, const scenes::SceneDesc& d, const GapResult& r, const std::string& dir);

// A length in millimetres as summary.md writes it: 3 significant digits, %.2e below 0.01 mm,
// "-" when missing.
std::string formatMillimetres(double metres);

// The 12 fields of gap.npy's last axis.
const std::vector<std::string>& gapNpyFields();

// A gap study read back from DIR (gap.csv and summary.json), for plots and reports of a
// study run earlier. InputError naming the file and row on anything malformed.
GapResult readGapFiles(const std::string& dir);
// The length unit of the scene a gap study in DIR ran (summary.json's length_unit), the
// unit its plots' axes use by default; centimetres for a folder whose summary.json does
// not record one or is missing.
scenes::LengthUnit gapLengthUnit(const std::string& dir);
// DIR/pairs.csv (docs/gap.md): per position and measured pair the ray-traced power and, per
// ideal model, its power, the position's common gain and the ratio; per pair the exponent.
struct GapPairs {
  std::vector<std::string> models;  // the ideal models of the columns, in order
  struct Row {
    std::size_t position = 0;
    Vec3 truth = Vec3::Zero();
    std::string emitter, receiver;
    double rangeSum = 0, power = 0, stderr_ = 0, exponent = 0;
    std::vector<double> ideal, gain, ratio;  // per model
  };
  std::vector<Row> rows;
};
// InputError naming the file and line for a missing file, column or malformed row.
GapPairs readGapPairs(const std::string& dir);
// The same from a study in memory (what pairs.csv is written from).
GapPairs gapPairsOf(const scenes::SceneDesc& d, const GapResult& r);

// One line naming every entry with ok estimates in the array's plane (GapEntry::inPlane), or
// "" when none has any.
std::string inPlaneWarning(const GapResult& r);
// Every warning of a study's estimates: inPlaneWarning, then one sentence per calibrated entry
// with ok estimates on a face of the calibrated box (GapEntry::onBoxFace, boxFaceSentence).
std::vector<std::string> gapWarnings(const GapResult& r);

}  // namespace glint::studies
