#pragma once
// A calibrated forward model: each pair's power over the working volume, learned
// from a ray-traced calibration sweep, and maximum likelihood against it. It replaces the
// ideal model of 000 eq. 1 where that model is wrong (cos^m cones, the glint off a finite
// object, a hand) while keeping the unknown common gain g of 000 Section IV.
//
// Two forms, both of L_er(p) = ln P_er(p) (natural log of the calibrated power, W):
// - table: the parametric law below plus a residual field tabulated on the calibration grid
//   (lo..hi, steps nodes per axis) and interpolated by tensor Catmull-Rom cubics (C1; linear
//   extrapolation ghost nodes at the faces). The parametric part carries the steep 1/s^k
//   fall-off, so the tabulated rest is smooth and a 1 cm grid suffices. Evaluated inside the
//   box only (p is clamped to it);
// - parametric: eq. 1 with the cosine factors and free exponents,
//     L_er(p) = c_er + aE ln cos(theta_e) + aR ln cos(theta_r) - kSum ln(|p-e| + |p-r|)
//               - kProd ln(|p-e| |p-r|) + bPhase ln((1 + cos alpha) / 2),
//   theta_e the angle at the emitter between its normal and p - e (theta_r likewise), alpha
//   the angle at p between the directions to e and r (a diffuse ball is darker off
//   retro-reflection: its phase function),
//   fitted by weighted linear least squares on ln P (eq. 1 is c = ln g, aE = aR = kProd = 0,
//   kSum = 2; a cos^m emitter and cos^n receiver would add aE = m, aR = n).
// A pair is usable when its calibration power is positive at half the positions or more; the
// parametric law is fitted to the positive readings, and the table holds a floor (a tenth of
// the pair's smallest positive power) where the pair saw nothing.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "glint/localizer/types.h"

namespace glint::localizer {

struct CalibratedModel {
  enum class Form { Table, Parametric };
  Form form = Form::Table;
  std::vector<std::string> names;  // sensor order of the pairs (e * n + r)
  std::vector<Vec3> emitters, receivers, normals;
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // the calibrated box (m)
  std::array<int, 3> steps{1, 1, 1};          // table nodes per axis (x fastest)
  std::vector<std::vector<double>> table;     // per pair: ln P - parametric at the nodes, or empty (unusable)
  std::vector<double> relError;               // per pair: RMS relative standard error of the calibration powers
  // per pair: the model's relative error that the Monte Carlo errors do not explain (the
  // table's interpolation, the parametric law's misfit; setModelError); empty or 0: none known
  std::vector<double> modelError;
  std::vector<double> constant;               // c_er of the parametric law (NaN: unusable)
  double aE = 0, aR = 0, kSum = 2, kProd = 0, bPhase = 0;
  // The gain is known (glint calibrate --gain known): readings are in the calibration's units,
  // so the localiser takes g = 1 unless told another gain, instead of estimating it.
  bool gainKnown = false;
  std::string provenance;                     // free text: scene, seed, samples
  // The scene the model was calibrated on, table by table (the studies' record of what holds
  // the light's physics: table name -> sha256 of its text); the localiser does not read it.
  std::map<std::string, std::string> sceneTables;

  std::size_t size() const { return names.size(); }
  // relError[pair] and modelError[pair], 0 where the model carries none.
  double relErrorOf(std::size_t pair) const { return relError.empty() ? 0.0 : relError[pair]; }
  double modelErrorOf(std::size_t pair) const { return modelError.empty() ? 0.0 : modelError[pair]; }
  bool usable(std::size_t pair) const;
  // L_er(p) = ln P_er(p) and its gradient in p (p clamped into the box first).
  double logPower(std::size_t pair, const Vec3& p, Vec3* grad = nullptr) const;
  Vec3 clamp(const Vec3& p) const;
  // p lies on a face of the box that a position can leave it through (an axis with hi > lo),
  // within 1e-9 of the box's diagonal: where locateCalibrated holds an estimate whose descent
  // points outwards, since the model does not extrapolate.
  bool onFace(const Vec3& p) const;
  // The parametric law alone (both forms have it), at p as given.
  double parametricLogPower(std::size_t pair, const Vec3& p, Vec3* grad) const;
};

// The data of a calibration sweep: positions (m), powers and standard errors (positions x
// n^2, row-major over (emitter, receiver)).
struct CalibrationData {
  std::vector<Vec3> positions;
  Eigen::MatrixXd power, stderr_;
};

// Table form: `data.positions` must be the grid lo..hi with `steps` nodes, x fastest.
CalibratedModel fitCalibratedTable(const Array& a, const std::vector<Vec3>& normals, const CalibrationData& data,
                                   const Vec3& lo, const Vec3& hi, const std::array<int, 3>& steps);
// Parametric form: any set of positions; lo..hi is their bounding box.
CalibratedModel fitCalibratedParametric(const Array& a, const std::vector<Vec3>& normals, const CalibrationData& data);

// The positions at which a table model is checked against readings it was not fitted to:
// `count` points of Roberts' R3 sequence, frac(1/2 + i a) for i = 1..count with
// a = (1/phi, 1/phi^2, 1/phi^3) and phi = 1.2207... the positive root of x^4 = x + 1, mapped
// into the box lo..hi. The steps are irrational, so no point lies on a node plane of the
// grid; an axis with lo = hi holds lo.
std::vector<Vec3> heldOutPositions(const Vec3& lo, const Vec3& hi, std::size_t count);

// m.modelError from readings m was not fitted to (held out; the table form's check): per
// usable pair, over the positions where the pair saw light,
//   sqrt(max(0, mean (ln P_model - ln P)^2 - mean (stderr / P)^2 - relError^2)),
// the ln-error the readings' and the calibration's Monte Carlo errors do not explain. With
// inSample (the parametric form's own fitted readings, `fitted` unknowns over `observations`
// readings in all) the mean square is scaled by observations / (observations - fitted) and
// relError is not subtracted again. 0 for a pair with no such position.
void setModelError(CalibratedModel& m, const CalibrationData& readings, bool inSample = false, std::size_t fitted = 0);

// JSON file "glint-calibrated-model" version 1 (docs/gap.md). Loading validates every field
// and throws InputError "FILE: key: ..." on bad input.
CalibratedModel loadCalibratedModel(const std::string& path);
std::string calibratedModelJson(const CalibratedModel& m);

// Maximum likelihood against the model: readings P_er ~ g P_er(p) with relative errors,
// least squares on ln P over (p, ln g) (g unknown unless o.gain, which is then the factor
// relative to the calibration), each residual weighted by 1/(sigma_meas^2 + sigma_cal^2) in
// relative terms (sigma_meas from o.noise, else the stderr column, else 1 %; sigma_cal the
// pair's relError). The goodness of fit (Estimate::fitP) divides the same residuals by
// sigma_meas^2 + sigma_cal^2 + sigma_model^2 (the pair's modelError): the readings are
// tested against every error the model knows of. (Weighting the fit by it too makes it
// less accurate: docs/gap.md.) Started from
// the best nodes of a grid over the box, Levenberg-Marquardt kept inside the box.
// residual: RMS of the normalised log residuals. The array must be the model's (same names,
// same order).
Estimate locateCalibrated(const CalibratedModel& model, const Array& a, const Measurements& m, const Options& o);

}  // namespace glint::localizer
