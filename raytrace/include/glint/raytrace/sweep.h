#pragma once
// The measurement file's rows (docs/measurements.md; written by studies/simulate.h) and the
// ideal and noisy readings of a scene's pairs.
//
// measurements.csv, long format, header exactly
//     position,x,y,z,emitter,receiver,power,stderr
// one row per (position, emitter, receiver), emitters outer and receivers inner, both in
// the scene's sensor order, every ordered pair including self pairs (N^2 rows a position).
// x, y, z: the object's reference point in metres (%.15g); power in W times the receiver's
// responsivity (%.14e: 15 significant digits); stderr: the standard error of power (0 for
// the ideal models).
#include <cstdio>
#include <string>

#include "glint/optics/ideal.h"
#include "glint/scenes/scene_desc.h"

namespace glint::raytrace {

inline constexpr const char* kMeasurementHeader = "position,x,y,z,emitter,receiver,power,stderr";

// The header for this scene: kMeasurementHeader, plus ",measured" when the scene has [noise].
std::string measurementHeader(const scenes::SceneDesc& scene);
// One row (and its noisy reading when the scene has [noise]) with its newline.
std::string rowText(const scenes::SceneDesc& scene, std::size_t position, const Vec3& p, std::size_t e, std::size_t r,
                    double power, double stderr_W);

// The scene's [noise] reading of `power` for (position, emitter e, receiver r): a pure function
// of (seed, position, e, r), the `measured` column of the measurement file.
double noisyReading(const scenes::SceneDesc& scene, std::size_t position, std::size_t e, std::size_t r, double power);
// The standard deviation of that reading for receiver r (optics::NoiseModel::sigma).
double noisySigma(const scenes::SceneDesc& scene, std::size_t r, double power);

// One formatted row (no newline), as written to the file.
std::string formatMeasurementRow(std::size_t position, const Vec3& p, const std::string& emitter,
                                 const std::string& receiver, double power, double stderr_W);

// Ideal-model power of one pair (000 eq. 1 or eq. 2, optics/ideal.h) with the scene's gain.
double idealPower(const scenes::SceneDesc& scene, optics::IdealModel model, const Vec3& p, std::size_t emitter,
                  std::size_t receiver);

}  // namespace glint::raytrace
