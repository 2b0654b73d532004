#include "glint/studies/array.h"

#include <cmath>
#include <algorithm>
#include <cstdio>

#include "glint/optics/error.h"
#include "glint/raytrace/sweep.h"
#include "glint/scenes/build.h"
#include "glint/studies/files.h"
#include "glint/studies/sweep.h"

namespace glint::studies {

localizer::Array arrayOf(const scenes::SceneDesc& d) {
  localizer::Array a;
  for (const auto& s : d.sensors) {
    a.names.push_back(s.name);
    a.emitters.push_back(s.emitterPosition());
    a.receivers.push_back(s.receiverPosition());
    a.facing += s.normal;
  }
  if (d.separateParts()) {
    for (const auto& s : d.sensors)
      a.parts.push_back(s.part == scenes::SensorPart::Both       ? localizer::Part::Both
                        : s.part == scenes::SensorPart::Emitter ? localizer::Part::Emitter
                                                                : localizer::Part::Receiver);
  }
  a.pairs = d.pairMask;
  return a;
}

ArrayPlane::ArrayPlane(const localizer::Array& a) : m_frame(localizer::PlaneFrame::of(a)), m_tolerance(1e-6 * a.diameter()) {}

bool ArrayPlane::holds(const Vec3& p) const { return m_frame.planar && std::abs(m_frame.toLocal(p).z()) <= m_tolerance; }

bool ArrayPlane::onOrBehind(const Vec3& p) const {
  return m_frame.planar && !m_frame.collinear && m_frame.toLocal(p).z() <= m_tolerance;
}

std::string inPlaneSentence(const std::string& what, std::size_t inPlane, std::size_t ok) {
  return what + ": " + std::to_string(inPlane) + " of its " + std::to_string(ok) +
         " estimates lie in the array's plane (within 1e-6 of its size), where no object above the sensors can be: the "
         "readings fall off faster than the model allows, and its best point is on the plane";
}

std::string boxFaceSentence(const std::string& what, const Vec3& lo, const Vec3& hi, std::size_t onFace, std::size_t ok) {
  char box[200];
  std::snprintf(box, sizeof box, "x %.6g .. %.6g, y %.6g .. %.6g, z %.6g .. %.6g m", lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z());
  return what + ": " + std::to_string(onFace) + " of its " + std::to_string(ok) + " estimates lie on a face of the calibrated box (" +
         box + "), where the localiser holds them because the model does not extrapolate: their readings may come from outside "
         "the calibration sweep";
}

std::vector<Vec3> sensorNormals(const scenes::SceneDesc& d) {
  std::vector<Vec3> n;
  for (const auto& s : d.sensors) n.push_back(s.normal);
  return n;
}

double bestCommonGain(const scenes::SceneDesc& d, optics::IdealModel model, const Vec3& p,
                      const std::function<double(std::size_t, std::size_t)>& power) {
  double s = 0;
  std::size_t c = 0;
  for (std::size_t e = 0; e < d.sensors.size(); ++e)
    for (std::size_t r = 0; r < d.sensors.size(); ++r) {
      if (!d.measured(e, r)) continue;
      const double P = power(e, r);
      if (P > 0) s += std::log(P / raytrace::idealPower(d, model, p, e, r)), ++c;
    }
  return c ? std::exp(s / double(c)) : std::nan("");
}

SceneIdentifiability identifiabilityOf(const scenes::SceneDesc& d, optics::IdealModel model) {
  const scenes::PositionSet& sweep = d.gapSweep();
  constexpr std::size_t kMax = 4096;
  std::vector<Vec3> pts;
  const std::size_t n = sweep.size(), stride = n > kMax ? (n + kMax - 1) / kMax : 1;
  for (std::size_t i = 0; i < n; i += stride) pts.push_back(sweep.at(i));
  const localizer::Array a = arrayOf(d);
  return {localizer::layoutIdentifiability(a, model, true, pts), localizer::layoutIdentifiability(a, model, false, pts)};
}

std::string identifiabilityLine(const localizer::LayoutIdentifiability& li) {
  if (li.identifiable) {
    char b[96];
    std::snprintf(b, sizeof b, "identifiable (%zu positions checked, smallest relative singular value %.3g)", li.checked,
                  li.worstRelativeSingularValue);
    return li.checked ? b : "identifiable";
  }
  return "NOT identifiable: " + li.reason;
}

std::vector<const localizer::Method*> chooseMethods(const std::string& flag, const std::vector<std::string>& names) {
  std::vector<const localizer::Method*> chosen;
  for (const std::string& name : names) {
    if (name == "all") {
      chosen.clear();
      for (const auto& m : localizer::methods()) chosen.push_back(&m);
      continue;
    }
    const localizer::Method* m = localizer::findMethod(name);
    if (!m) throw InputError(flag + ": unknown method \"" + name + "\" (methods: " + localizer::methodNames() + ", all)");
    chosen.push_back(m);
  }
  if (chosen.empty()) throw InputError(flag + ": no method given");
  return chosen;
}

localizer::CalibratedModel loadModelFor(const std::string& path, const localizer::Array& a) {
  localizer::CalibratedModel m = localizer::loadCalibratedModel(path);
  checkModelFor(m, a, path);
  return m;
}

void checkModelFor(const localizer::CalibratedModel& m, const localizer::Array& a, const std::string& label) {
  if (m.names != a.names) throw InputError(label + ": sensors: the model's sensors are not the scene's (names and order)");
  for (std::size_t i = 0; i < a.size(); ++i)
    if ((m.emitters[i] - a.emitters[i]).norm() > 1e-6 || (m.receivers[i] - a.receivers[i]).norm() > 1e-6)
      throw InputError(label + ": sensors[" + std::to_string(i) + "]: " + a.names[i] +
                       " is not where the scene puts it (the model was calibrated for another layout)");
}

std::map<std::string, std::string> physicsDigest(const scenes::SceneDesc& d) {
  std::map<std::string, std::string> out;
  for (const auto& [table, text] : d.physicsTables) out[table] = sha256Hex(text);
  out["files"] = sha256Hex(sceneFilesFingerprint(d));  // the meshes, BRDF tables and patterns it reads, by their bytes
  return out;
}

std::string modelSceneWarning(const localizer::CalibratedModel& m, const scenes::SceneDesc& d, const std::string& label) {
  if (m.sceneTables.empty()) return {};
  const std::map<std::string, std::string> mine = physicsDigest(d);
  std::vector<std::string> differ;
  for (const auto& [table, sha] : mine) {
    const auto it = m.sceneTables.find(table);
    if (it == m.sceneTables.end() || it->second != sha) differ.push_back(table);
  }
  for (const auto& [table, sha] : m.sceneTables)
    if (!mine.count(table)) differ.push_back(table);
  if (differ.empty()) return {};
  std::sort(differ.begin(), differ.end());
  std::string names;
  for (const auto& t : differ)
    names += (names.empty() ? "" : ", ") + (t == "files" ? std::string("files (meshes, BRDF tables, patterns)") : t);
  const bool plural = differ.size() > 1 || differ.front() == "files";
  return label + " was calibrated on a scene whose " + names + (plural ? " differ" : " differs") + " from " + d.path +
         "'s (tables compared as written, after --set; files by their bytes): its powers are the calibration's light, not this "
         "scene's (glint calibrate this scene for its own)";
}

namespace {

// Each finding, and what the user can do about it.
std::vector<std::pair<std::string, const char*>> clearanceSentences(const scenes::SceneDesc& d, const scenes::ObjectGeometry& g) {
  std::vector<std::pair<std::string, const char*>> out;
  const double u = scenes::toMetres(1.0, d.units);
  const std::string un = scenes::unitName(d.units);
  for (const auto& c : scenes::planeCuts(d, g)) {
    const std::string label = c.sweep == "positions" ? "sweep" : "[" + c.sweep + "]";
    const std::size_t total = (c.sweep == "gap" ? d.gapSweep() : c.sweep == "calibration" ? d.calibrationSweep() : d.positions).size();
    char t[512];
    std::snprintf(t, sizeof t, "%s: object: cuts the sensor plane at %s position %zu (%.6g, %.6g, %.6g) %s, reaching %.4g %s below it (%zu of the %zu %s positions do)",
                  d.path.c_str(), label.c_str(), c.index, c.position.x() / u, c.position.y() / u, c.position.z() / u, un.c_str(), c.depth_m / u,
                  un.c_str(), c.count, total, label.c_str());
    out.emplace_back(t, "raise the sweep");
  }
  for (const auto& c : scenes::fixedPlaneCuts(d, g)) {
    const auto& f = d.fixedObjects[g.fixed[c.fixed].index];
    char t[512];
    std::snprintf(t, sizeof t, "%s: objects[%zu]: the fixed object cuts the sensor plane, reaching %.4g %s below it", d.path.c_str(),
                  f.index, c.depth_m / u, un.c_str());
    out.emplace_back(t, "raise the fixed object");
  }
  for (const auto& c : scenes::objectCuts(d, g)) {
    const std::string label = c.sweep == "positions" ? "sweep" : "[" + c.sweep + "]";
    const std::size_t total = (c.sweep == "gap" ? d.gapSweep() : c.sweep == "calibration" ? d.calibrationSweep() : d.positions).size();
    char t[640];
    std::snprintf(t, sizeof t, "%s: objects[%zu]: the tracked object cuts the fixed objects[%zu] at %s position %zu (%.6g, %.6g, %.6g) %s (%zu of the %zu %s positions do)",
                  d.path.c_str(), d.trackedIndex, d.fixedObjects[g.fixed[c.fixed].index].index, label.c_str(), c.index, c.position.x() / u,
                  c.position.y() / u, c.position.z() / u, un.c_str(), c.count, total, label.c_str());
    out.emplace_back(t, "move the sweep or the fixed object");
  }
  return out;
}

}  // namespace

std::vector<std::string> sceneWarnings(const scenes::SceneDesc& d) {
  std::vector<std::string> w = d.warnings;
  const scenes::ObjectGeometry g = scenes::buildObject(d, 0);
  w.insert(w.end(), g.warnings.begin(), g.warnings.end());
  return w;
}

std::vector<std::string> checkClearance(const scenes::SceneDesc& d, bool allowOverlap) {
  const auto cuts = clearanceSentences(d, scenes::buildObject(d, 0));
  if (!cuts.empty() && !allowOverlap)
    throw InputError(cuts.front().first + "; " + cuts.front().second + ", or pass --allow-overlap to run it anyway");
  std::vector<std::string> out;
  for (const auto& c : cuts) out.push_back(c.first);
  return out;
}

}  // namespace glint::studies
