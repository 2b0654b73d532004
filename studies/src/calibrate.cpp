#include "glint/studies/calibrate.h"

#include <cmath>
#include <filesystem>

#include "glint/optics/error.h"
#include "glint/optics/streams.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/parallel.h"

namespace glint::studies {

CalibrationResult runCalibration(const scenes::SceneDesc& d, const CalibrateOptions& o) {
  using Form = localizer::CalibratedModel::Form;
  const scenes::PositionSet& sweep = d.calibrationSweep();
  const bool table = o.form == Form::Table;
  if (table && !sweep.isGrid())
    throw InputError(d.path + ": calibration: --form table needs a grid sweep ([calibration] grid or [positions] grid)");
  checkResources("the calibration of " + std::to_string(sweep.size()) + " positions",
                 double(sweep.size()) * double(d.sensors.size() * d.sensors.size()) * 64, 0, "", o.maxMemory);
  CalibrationResult r;
  r.samples = d.calibrationSamples.value_or(d.simulation.samples);
  const PowerSource source(d, sweep, optics::streams::kCalibrationPositions, scenes::SimulationModel::Raytrace,
                           traceOptionsOf(d, r.samples, o.threads));
  if (!o.journal.empty()) createParentFolder(o.journal, "--out");
  Sweep traced(source.plan(runFingerprint(table ? "calibrate table" : "calibrate parametric", d, r.samples), o.journal, o.resume,
                           o.progress, o.notice));
  r.data = runPowers(source, traced);
  if (!isRoot()) return r;  // MPI: the other ranks only traced
  r.journal = o.journal;
  const localizer::Array a = arrayOf(d);
  const localizer::CalibrationData data{r.data.positions, r.data.power, r.data.stderr_};
  if (table) {
    const auto& st = sweep.gridSteps();
    r.model = localizer::fitCalibratedTable(a, sensorNormals(d), data, sweep.gridMin_m(), sweep.gridMax_m(),
                                            {int(st[0]), int(st[1]), int(st[2])});
  } else {
    r.model = localizer::fitCalibratedParametric(a, sensorNormals(d), data);
  }
  r.model.provenance = "glint " + glintVersion() + " calibrate " + d.path + " (sha256 " + sha256Hex(d.source) + "), seed " +
                       std::to_string(d.simulation.seed) + ", " + std::to_string(r.samples) + " samples, " +
                       std::to_string(sweep.size()) + " positions, streams from 2^32";
  r.model.gainKnown = o.gainKnown;
  for (std::size_t k = 0; k < a.size() * a.size(); ++k) r.usable += r.model.usable(k);
  const std::size_t need = o.gainKnown ? 3 : 4;  // the unknowns: the position, and the gain unless known
  if (r.usable < need)
    throw InputError(d.path + ": calibration: only " + std::to_string(r.usable) + " pairs see the object everywhere on the calibration sweep (need " +
                     std::to_string(need) + (o.gainKnown ? " with the gain known)" : "; 3 with --gain known)"));
  // How well the parametric form describes the same data (the table reproduces its nodes).
  r.parametric = localizer::fitCalibratedParametric(a, sensorNormals(d), data);
  double s2 = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < r.data.positions.size(); ++i)
    for (std::size_t k = 0; k < a.size() * a.size(); ++k) {
      const double P = r.data.power(Eigen::Index(i), Eigen::Index(k));
      if (!r.parametric.usable(k) || !(P > 0)) continue;
      const double res = std::log(P) - r.parametric.logPower(k, r.data.positions[i]);
      s2 += res * res, ++cnt;
    }
  r.parametricRmsLnResidual = std::sqrt(s2 / double(std::max<std::size_t>(cnt, 1)));
  r.complete = true;
  return r;
}

void writeCalibratedModel(const CalibrationResult& r, const std::string& path) {
  GLINT_CHECK(r.complete, "writeCalibratedModel on an MPI worker's partial result");
  createParentFolder(path, "--out");
  writeFileAtomically(path, localizer::calibratedModelJson(r.model));
  if (!r.journal.empty()) {
    std::error_code ec;
    std::filesystem::remove(r.journal, ec);
  }
}

}  // namespace glint::studies
