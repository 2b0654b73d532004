#pragma once
// The calibration driver (docs/gap.md): traces the scene's calibration sweep ([calibration],
// else [positions]; streams from 2^32, optics/streams.h) and fits the calibrated forward model
// of localizer/calibrated.h.
#include <string>

#include "glint/localizer/calibrated.h"
#include "glint/scenes/scene_desc.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

struct CalibrateOptions {
  localizer::CalibratedModel::Form form = localizer::CalibratedModel::Form::Table;
  bool gainKnown = false;  // recorded in the model (CalibratedModel::gainKnown)
  int threads = 0;
  ProgressFn progress;
  NoticeFn notice;
  std::string journal;  // the traced blocks' journal (MODEL.journal); empty: none
  bool resume = false;
  std::optional<double> maxMemory;  // bytes (files.h: memoryLimitBytes)
};

struct CalibrationResult {
  bool complete = false;             // false on MPI ranks other than 0 (they only traced)
  localizer::CalibratedModel model;  // the fitted model, with its provenance
  SweepPowers data;                  // the calibration sweep's traced powers
  // The table form's held-out positions (localizer::heldOutPositions, heldOutCount of them)
  // and their powers, traced after the sweep: the model's error off its nodes
  // (CalibratedModel::modelError). Empty for the parametric form, whose error is taken from
  // its own fit's residuals.
  SweepPowers heldOut;
  std::int64_t samples = 0;
  std::size_t usable = 0;            // pairs the model can use
  // The parametric form fitted to the same data, and its RMS ln-residual on the positive
  // readings (how well eq. 1 with cosines describes the physics).
  localizer::CalibratedModel parametric;
  double parametricRmsLnResidual = NAN;
  std::string journal;
};

// The held-out positions of a table of `nodes` nodes: a quarter of them, 8 to 64.
std::size_t heldOutCount(std::size_t nodes);

// InputError when the table form has no grid sweep or fewer pairs are usable than there are
// unknowns (4; 3 with the gain known).
CalibrationResult runCalibration(const scenes::SceneDesc& d, const CalibrateOptions& o);

// "model error beyond the Monte Carlo (N held-out positions): RMS X, largest Y (E->R) in ln P"
// (the parametric form: "(its fit's residuals)"), over the usable pairs.
std::string modelErrorSentence(const CalibrationResult& r);

// Writes the model file (localizer::calibratedModelJson), then removes the run's journal.
void writeCalibratedModel(const CalibrationResult& r, const std::string& path);

}  // namespace glint::studies
