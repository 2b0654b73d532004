#include "glint/studies/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "glint/optics/error.h"
#include "glint/optics/streams.h"
#include "glint/studies/array.h"
#include "glint/studies/files.h"
#include "glint/studies/parallel.h"

namespace glint::studies {

namespace {

// Rows first .. first + count of a sweep's powers (the budget stays with the caller).
SweepPowers rowsOf(const SweepPowers& p, std::size_t first, std::size_t count) {
  SweepPowers out;
  out.positions.assign(p.positions.begin() + std::ptrdiff_t(first), p.positions.begin() + std::ptrdiff_t(first + count));
  out.power = p.power.middleRows(Eigen::Index(first), Eigen::Index(count));
  out.stderr_ = p.stderr_.middleRows(Eigen::Index(first), Eigen::Index(count));
  return out;
}

// The parametric law's fitted unknowns: a constant per usable pair and its five exponents.
std::size_t parametricUnknowns(const localizer::CalibratedModel& m) {
  std::size_t n = 5;
  for (std::size_t k = 0; k < m.size() * m.size(); ++k) n += m.usable(k);
  return n;
}

}  // namespace

std::size_t heldOutCount(std::size_t nodes) { return std::clamp<std::size_t>(nodes / 4, 8, 64); }

CalibrationResult runCalibration(const scenes::SceneDesc& d, const CalibrateOptions& o) {
  using Form = localizer::CalibratedModel::Form;
  const scenes::PositionSet& sweep = d.calibrationSweep();
  const bool table = o.form == Form::Table;
  if (table && !sweep.isGrid())
    throw InputError(d.path + ": calibration: --form table needs a grid sweep ([calibration] grid or [positions] grid)");
  // The table is checked on held-out positions traced after the nodes (the nodes' streams
  // and powers are those of the grid alone).
  const std::size_t nodes = sweep.size(), heldOut = table ? heldOutCount(nodes) : 0;
  checkResources("the calibration of " + std::to_string(nodes + heldOut) + " positions",
                 double(nodes + heldOut) * double(d.sensors.size() * d.sensors.size()) * 64, 0, "", o.maxMemory);
  CalibrationResult r;
  r.samples = d.calibrationSamples.value_or(d.simulation.samples);
  std::vector<Vec3> all;
  all.reserve(nodes + heldOut);
  for (std::size_t i = 0; i < nodes; ++i) all.push_back(sweep.at(i));
  if (table)
    for (const Vec3& p : localizer::heldOutPositions(sweep.gridMin_m(), sweep.gridMax_m(), heldOut)) all.push_back(p);
  const PowerSource source(d, scenes::PositionSet::fromList(std::move(all)), optics::streams::kCalibrationPositions,
                           scenes::SimulationModel::Raytrace, traceOptionsOf(d, r.samples, o.threads));
  if (!o.journal.empty()) createParentFolder(o.journal, "--out");
  const std::string what = table ? "calibrate table, " + std::to_string(heldOut) + " held out" : "calibrate parametric";
  Sweep traced(source.plan(runFingerprint(what, d, r.samples), o.journal, o.resume, o.progress, o.notice));
  SweepPowers powers = runPowers(source, traced);
  if (!isRoot()) return r;  // MPI: the other ranks only traced
  r.journal = o.journal;
  r.data = rowsOf(powers, 0, nodes);
  r.heldOut = rowsOf(powers, nodes, heldOut);
  r.data.budget = powers.budget;
  const localizer::Array a = arrayOf(d);
  const localizer::CalibrationData data{r.data.positions, r.data.power, r.data.stderr_};
  if (table) {
    const auto& st = sweep.gridSteps();
    r.model = localizer::fitCalibratedTable(a, sensorNormals(d), data, sweep.gridMin_m(), sweep.gridMax_m(),
                                            {int(st[0]), int(st[1]), int(st[2])});
    localizer::setModelError(r.model, {r.heldOut.positions, r.heldOut.power, r.heldOut.stderr_});
  } else {
    r.model = localizer::fitCalibratedParametric(a, sensorNormals(d), data);
    localizer::setModelError(r.model, data, true, parametricUnknowns(r.model));
  }
  r.model.provenance = "glint " + glintVersion() + " calibrate " + d.path + " (sha256 " + sha256Hex(d.source) + "), seed " +
                       std::to_string(d.simulation.seed) + ", " + std::to_string(r.samples) + " samples, " +
                       std::to_string(nodes) + " positions" + (heldOut ? " + " + std::to_string(heldOut) + " held out" : std::string()) + ", streams from 2^32";
  r.model.gainKnown = o.gainKnown;
  r.model.sceneTables = physicsDigest(d);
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

std::string modelErrorSentence(const CalibrationResult& r) {
  const localizer::CalibratedModel& m = r.model;
  const std::size_t n = m.size();
  double s2 = 0, worst = -1;
  std::size_t used = 0, at = 0;
  for (std::size_t k = 0; k < n * n && k < m.modelError.size(); ++k) {
    if (!m.usable(k)) continue;
    s2 += m.modelError[k] * m.modelError[k], ++used;
    if (m.modelError[k] > worst) worst = m.modelError[k], at = k;
  }
  const std::string from = r.heldOut.positions.empty() ? "its fit's residuals" : std::to_string(r.heldOut.positions.size()) + " held-out positions";
  if (used == 0) return "model error beyond the Monte Carlo (" + from + "): no usable pair";
  char t[256];
  std::snprintf(t, sizeof t, "model error beyond the Monte Carlo (%s): RMS %.3g, largest %.3g (%s->%s) in ln P over the usable pairs",
                from.c_str(), std::sqrt(s2 / double(used)), worst, m.names[at / n].c_str(), m.names[at % n].c_str());
  return t;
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
