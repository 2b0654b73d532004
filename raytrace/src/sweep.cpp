#include "glint/raytrace/sweep.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>

#include "glint/optics/error.h"
#include "glint/optics/ideal.h"
#include "glint/optics/rng.h"

namespace glint::raytrace {

double idealPower(const scenes::SceneDesc& scene, scenes::SimulationModel model, const Vec3& p,
                  std::size_t emitter, std::size_t receiver) {
  const Vec3 e = scene.sensors[emitter].emitterPosition();
  const Vec3 r = scene.sensors[receiver].receiverPosition();
  switch (model) {
    case scenes::SimulationModel::IdealSum: return optics::idealSumPower(p, e, r, scene.simulation.gain);
    case scenes::SimulationModel::IdealProduct: return optics::idealProductPower(p, e, r, scene.simulation.gain);
    case scenes::SimulationModel::Raytrace: break;
  }
  GLINT_CHECK(false, "idealPower called with model raytrace");
  return 0.0;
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
  // Its own stream per reading: (seed, position, emitter, 2^40 + receiver).
  optics::Rng rng(scene.simulation.seed, position, e, (1ull << 40) + r);
  const auto& rec = scene.sensors[r].receiver;
  return scene.noise->measure(rng, power, rec.area_m2(), rec.responsivity_A_W());
}

std::string rowText(const scenes::SceneDesc& scene, std::size_t position, const Vec3& p, std::size_t e, std::size_t r,
                    double power, double stderr_W) {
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

void writeRow(std::FILE* out, const scenes::SceneDesc& scene, std::size_t position, const Vec3& p, std::size_t e,
              std::size_t r, double power, double stderr_W) {
  std::fputs(rowText(scene, position, p, e, r, power, stderr_W).c_str(), out);
}

std::string idealRows(const scenes::SceneDesc& scene, scenes::SimulationModel model, std::size_t first, std::size_t count) {
  std::string out;
  const std::size_t n = scene.sensors.size();
  for (std::size_t i = first; i < first + count; ++i) {
    const Vec3 p = scene.positions.at(i);
    for (std::size_t e = 0; e < n; ++e)
      for (std::size_t r = 0; r < n; ++r) {
        const double power = idealPower(scene, model, p, e, r);
        // A position on top of a sensor makes the model singular: not a number to write.
        if (!std::isfinite(power)) {
          throw InputError(scene.path + ": position " + std::to_string(i) + " " + toString(p) +
                           " coincides with a sensor: the ideal model is singular there");
        }
        out += rowText(scene, i, p, e, r, power, 0.0);
      }
  }
  return out;
}

std::size_t writeIdealMeasurements(const scenes::SceneDesc& scene, scenes::SimulationModel model, std::FILE* out) {
  std::fprintf(out, "%s\n", measurementHeader(scene).c_str());
  const std::size_t total = scene.positions.size(), block = 4096;
  for (std::size_t b = 0; b < total; b += block) std::fputs(idealRows(scene, model, b, std::min(block, total - b)).c_str(), out);
  return total * scene.sensors.size() * scene.sensors.size();
}

}  // namespace glint::raytrace
