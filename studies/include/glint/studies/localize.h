#pragma once
// The localisers over many positions (measurement files or arrays), Hanebeck's error set and
// the Cramer-Rao bound over a sweep, with their files (docs/localizers.md).
#include <optional>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "glint/localizer/calibrated.h"
#include "glint/localizer/crlb.h"
#include "glint/localizer/measurement_file.h"
#include "glint/localizer/registry.h"
#include "glint/scenes/scene_desc.h"

namespace glint::studies {

// "rel=X" (sigma = X P) or "abs=X" (W); InputError naming `flag` otherwise.
localizer::NoiseModel parseNoise(const std::string& flag, const std::string& text);

// The weights of `glint localize --noise` (and Python's `noise=`): rel=X, abs=X, or "scene",
// the scene's own [noise] reading model (sceneNoiseSigma). InputError naming `flag` for any
// other text, and for "scene" when the scene has no [noise] table.
struct NoiseChoice {
  std::optional<localizer::NoiseModel> model;  // rel= or abs=
  bool scene = false;                          // the scene's [noise]
  bool given() const { return model || scene; }
};
NoiseChoice parseNoiseChoice(const std::string& flag, const std::string& text, const scenes::SceneDesc& d);

// The standard error of a reading of receiver r under the scene's [noise]:
// optics::NoiseModel::sigma (shot and read noise, the ADC step) evaluated at `reading`
// (localize passes the reading itself, the one value a real sensor's software has; the gap
// study, which knows it, the noise-free power; a negative value counts as 0), in
// quadrature with the reading's own standard error `se` (a simulated power's Monte Carlo
// error, which a noisy reading drawn around it carries too; NaN or 0: none).
double sceneNoiseSigma(const scenes::SceneDesc& d, std::size_t r, double reading, double se);
// Every finite reading's stderr replaced by sceneNoiseSigma: of a measurement set, or of
// (positions x n^2) arrays as localizeArrays takes them (stderr sized to power).
void weighBySceneNoise(const scenes::SceneDesc& d, localizer::MeasurementSet& set);
void weighBySceneNoise(const scenes::SceneDesc& d, const Eigen::MatrixXd& power, Eigen::MatrixXd& stderr_);

// What the localisers are told of the common gain g (docs/localizers.md, "--gain"):
//   unknown  estimated with the position (the default; 000's r)
//   known    the gain of the readings' source: the scene's simulation.gain for ideal
//            readings, 1 against a calibrated model (the readings are in the calibration's
//            units), the sweep's common gain for ray-traced readings in the gap study
//   VALUE    this gain (W m^2 for the sum model; relative to the calibration for a model)
struct GainSetting {
  enum class Kind { Unknown, Known, Value } kind = Kind::Unknown;
  double value = 0;  // Kind::Value
  bool unknown() const { return kind == Kind::Unknown; }
  std::string text() const;  // "unknown", "known" or the value
};
// InputError naming `flag` unless text is unknown, known or (when allowValue) a positive
// finite number.
GainSetting parseGain(const std::string& flag, const std::string& text, bool allowValue = true);

// What a localisation is told of the gain (`glint localize --gain`, Python localize(gain=)).
// `given` empty: the default, unknown, or known (1) for a model calibrated with the gain known.
// Unknown: estimated, against a calibrated model too (its gainKnown is cleared). Known: the
// scene's simulation.gain, or 1 against a calibrated model (its powers include the gain).
// Value: that gain. Sets o.gain; `cal` (may be null) is the model localised against.
void applyGain(const std::optional<GainSetting>& given, double sceneGain, localizer::CalibratedModel* cal,
               localizer::Options& o);

struct LocalizeOptions {
  std::vector<const localizer::Method*> methods;          // empty: all
  localizer::Options options;                             // model, gain, noise
  const localizer::CalibratedModel* calibrated = nullptr; // set: maximum likelihood against it (method "calibrated")
  int threads = 0;                                        // 0: all; the result does not depend on it
};

struct LocalizeResult {
  std::vector<std::string> methods;               // column order
  std::vector<std::size_t> positions;             // position indices
  std::vector<std::optional<Vec3>> truth;         // per position
  std::vector<localizer::Estimate> estimates;     // [position * methods + method]
  std::size_t ok = 0;
  const localizer::Estimate& at(std::size_t i, std::size_t m) const { return estimates[i * methods.size() + m]; }
};

LocalizeResult localizeSet(const localizer::Array& a, const localizer::MeasurementSet& set, const LocalizeOptions& o);
// The same on arrays: power and stderr (when not null) are (positions x n^2), row-major over
// (emitter, receiver); NaN marks a missing reading. Positions are numbered 0, 1, ...
LocalizeResult localizeArrays(const localizer::Array& a, const Eigen::MatrixXd& power, const Eigen::MatrixXd* stderr_,
                              const LocalizeOptions& o);

// One warning per method with ok estimates in the array's plane (ArrayPlane, array.h).
std::vector<std::string> inPlaneWarnings(const localizer::Array& a, const LocalizeResult& r);
// One warning per method whose ok estimates with a goodness of fit (Estimate::fitP: ml and
// calibrated, with the sigmas of a noise model or of the readings) fail it at p < kMisfitP
// ten times more often than chance would.
constexpr double kMisfitP = 1e-3;
std::vector<std::string> fitWarnings(const LocalizeResult& r);
// Every warning of a result: inPlaneWarnings, fitWarnings (unless the sigmas are not the
// readings' errors: `fitTest` false, e.g. a measurement file's stderr column, which is the
// error of its power column, weighting another column), then, when `cal` (the model of
// method "calibrated") is given, its ok estimates on a face of the calibrated box (boxFaceSentence).
std::vector<std::string> localizeWarnings(const localizer::Array& a, const localizer::CalibratedModel* cal, const LocalizeResult& r,
                                          bool fitTest = true);
// Why the estimates that are not ok are not: per method, its (status, note) groups, the most
// frequent first and at most `perMethod` of them (a last clause counts the rest), e.g.
// "hanebeck: 3 of 10 estimates insufficient (positions 0, 4, 7): an unknown gain needs ...".
// Empty when every estimate is ok.
std::vector<std::string> statusNotes(const LocalizeResult& r, std::size_t perMethod = 3);

// estimates.csv: position,method,status,x,y,z,scale,residual,true_x,true_y,true_z,error (the
// last four only when some position has the truth). Formatted by `threads` threads (0: all);
// the bytes do not depend on it.
std::string estimatesCsv(const LocalizeResult& r, int threads = 0);
// The same bytes handed to `write` in order, piece by piece (the header, then blocks of
// positions formatted on `threads` threads into a few reused buffers): the file is written
// without the whole text in memory. An exception from `write` ends it and is rethrown.
void writeEstimatesCsv(const LocalizeResult& r, int threads, const std::function<void(std::string_view)>& write);

// Hanebeck's error set Omega with d_point, d_plane and the hypothesis (001 eqs. 14-19) at
// every position, as ellipsoids.csv; `warning` gets the reason when the first position has
// no set.
std::string ellipsoidsCsv(const localizer::Array& a, const localizer::MeasurementSet& set, const localizer::Options& o,
                          double boundSigmas, std::string* warning);

struct CrlbOptions {
  localizer::ForwardModel model = localizer::ForwardModel::Sum;
  double gain = 1.0;
  localizer::NoiseModel noise;
  localizer::SigmaOfReading sigma;                         // set: it, not noise (sceneReadingSigma)
  const localizer::CalibratedModel* calibrated = nullptr;  // set: the bound against it, not model and gain
  bool gainUnknown = true;
};
// The scene's [noise] as the CRLB's reading model: sceneNoiseSigma at the mean power with no
// Monte Carlo error. `d` must outlive the function; it must have [noise].
localizer::SigmaOfReading sceneReadingSigma(const scenes::SceneDesc& d);
struct CrlbResult {
  std::vector<Vec3> positions;
  std::vector<localizer::Crlb> bounds;
};
// The CrlbOptions of `glint crlb` and `glint plot crlb` from their flags' text: `noise`
// (rel=X, abs=X or scene), `gain` (unknown or known; empty: unknown, or known for a model
// calibrated with the gain known), `model` (sum, product, or a calibrated model file, loaded
// into `cal` and checked against the scene's array; the options point into `cal`), at the
// scene's simulation.gain. InputError naming the flag.
CrlbOptions crlbOptionsFor(const scenes::SceneDesc& d, const std::string& noise, const std::string& gain, const std::string& model,
                           std::optional<localizer::CalibratedModel>& cal);
// The same from parsed values (Python's glint.crlb): gainUnknown unset is unknown, or known
// for a model calibrated with the gain known; `model` is used when `cal` is null.
CrlbOptions crlbOptionsOf(const scenes::SceneDesc& d, const NoiseChoice& noise, std::optional<bool> gainUnknown,
                          localizer::ForwardModel model, const localizer::CalibratedModel* cal);
// The bound of the scene's [noise] against an ideal model needs the board's gain: the model's
// powers are gain * s^-2 and the noise is the photodiode's at those powers. With the gain the
// scene's default (simulation.gain not given) a warning saying so, with the power and the
// relative noise it implies at the first position; empty otherwise.
std::string crlbGainWarning(const scenes::SceneDesc& d, const CrlbOptions& o);
// The part of that warning that any use of the scene's [noise] on an ideal model's powers shares
// (glint simulate's measured column too): the default gain, the median pair's power and its
// relative noise at the first position; empty with the gain given or without [noise].
std::string defaultGainSentence(const scenes::SceneDesc& d, localizer::ForwardModel model);
// localizer::cramerRao (cramerRaoCalibrated with o.calibrated) at every position; a position on or below a planar array's plane
// (ArrayPlane::onOrBehind) gets no bound and no GDOP, with the note saying so.
CrlbResult crlbOver(const localizer::Array& a, const std::vector<Vec3>& positions, const CrlbOptions& o);
// crlb.csv: position,x,y,z,crlb_xx,crlb_xy,crlb_xz,crlb_yy,crlb_yz,crlb_zz,sqrt_trace,gdop
std::string crlbCsv(const CrlbResult& r);

}  // namespace glint::studies
