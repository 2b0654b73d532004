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
  std::int64_t samples = 0;
  std::size_t usable = 0;            // pairs the model can use
  // The parametric form fitted to the same data, and its RMS ln-residual on the positive
  // readings (how well eq. 1 with cosines describes the physics).
  localizer::CalibratedModel parametric;
  double parametricRmsLnResidual = NAN;
  std::string journal;
};

// InputError when the table form has no grid sweep or fewer pairs are usable than there are
// unknowns (4; 3 with the gain known).
CalibrationResult runCalibration(const scenes::SceneDesc& d, const CalibrateOptions& o);

// Writes the model file (localizer::calibratedModelJson), then removes the run's journal.
void writeCalibratedModel(const CalibrationResult& r, const std::string& path);

}  // namespace glint::studies
