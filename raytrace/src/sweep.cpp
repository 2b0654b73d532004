#include "glint/raytrace/sweep.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>

#include "glint/optics/error.h"
#include "glint/optics/ideal.h"
#include "glint/optics/rng.h"
#include "glint/optics/streams.h"

namespace glint::raytrace {

double idealPower(const scenes::SceneDesc& scene, optics::IdealModel model, const Vec3& p, std::size_t emitter,
                  std::size_t receiver) {
  return optics::idealPower(model, p, scene.sensors[emitter].emitterPosition(), scene.sensors[receiver].receiverPosition(),
                            scene.simulation.gain);
}

std::string formatMeasurementRow(std::size_t position, const Vec3& p, const std::string& emitter,
                                 const std::string& receiver, double power, double stderr_W) {
  char buf[512];
  char se[64];
  if (stderr_W == 0.0) std::snprintf(se, sizeof se, "0");
  else std::snprintf(se, sizeof se, "%.14e", stderr_W);
  std::snprintf(buf, sizeof buf, "%zu,%.15g,%.15g,%.15g,%s,%s,%.14e,%s", position, p.x(), p.y(), p.z(), emitter.c_str(),
                receiver.c_str(), power, se);
  return buf;
}

std::string measurementHeader(const scenes::SceneDesc& scene) {
  return std::string(kMeasurementHeader) + (scene.noise ? ",measured" : "");
}

double noisyReading(const scenes::SceneDesc& scene, std::size_t position, std::size_t e, std::size_t r, double power) {
  GLINT_CHECK(scene.noise.has_value(), "noisyReading without [noise]");
  // Its own stream per reading (optics/streams.h).
  optics::Rng rng(scene.simulation.seed, position, e, optics::streams::kNoiseBatchBase + r);
  const auto& rec = scene.sensors[r].receiver;
  const double m = scene.noise->measure(rng, power, rec.area_m2(), rec.responsivity_A_W());
  // Finite only while the electron count is: extreme [noise] and receiver values together
  // can overflow it (bad input: the same scene fails again).
  if (!std::isfinite(m) && std::isfinite(power))
    throw InputError(scene.path + ": [noise]: the reading of " + scene.sensors[e].name + " -> " + scene.sensors[r].name + " at position " +
                     std::to_string(position) + " is not a finite number (its electron count overflows a double): lower " +
                     "noise.integration_time_s or noise.responsivity, or raise receiver.responsivity");
  return m;
}

double noisySigma(const scenes::SceneDesc& scene, std::size_t r, double power) {
  GLINT_CHECK(scene.noise.has_value(), "noisySigma without [noise]");
  const auto& rec = scene.sensors[r].receiver;
  return scene.noise->sigma(power, rec.area_m2(), rec.responsivity_A_W());
}

std::string rowText(const scenes::SceneDesc& scene, std::size_t position, const Vec3& p, std::size_t e, std::size_t r,
                    double power, double stderr_W) {
  if (!scene.measured(e, r)) return {};  // a pair the electronics do not measure has no row
  std::string row = formatMeasurementRow(position, p, scene.sensors[e].name, scene.sensors[r].name, power, stderr_W);
  if (scene.noise) {
    const double m = noisyReading(scene, position, e, r, power);
    char b[64];
    std::snprintf(b, sizeof b, ",%.14e", m);
    row += b;
  }
  row += '\n';
  return row;
}

}  // namespace glint::raytrace
