#pragma once
// A sample of light paths for pictures (`glint render --show rays`). Not an
// estimator: it shows where the emitters' light goes, drawn the way the transport's Monte
// Carlo estimator starts (transport.h): emitter directions uniform over the cone that holds
// the object's bounding sphere, with flux weight I(w) / (pdf N) (from the emitter's own
// pattern, weight Phi / N, when the emitter is inside that sphere); at each object hit the
// material's BRDF is sampled (optics/brdf.h: the weight f cos / pdf multiplies the carried
// power; the mirror reflects exactly). A path ends when it misses the object (extended to
// the sensor plane when it heads down, else by `tail` metres), is absorbed, or after
// maxBounces. Only paths that hit the object are returned. Randomness: stream (seed,
// position, emitter, optics::streams::kPathsBatch), sample k: the same inputs give the same paths.
#include <cstdint>
#include <vector>

#include "glint/optics/vec.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_desc.h"

namespace glint::raytrace {

struct TracedPath {
  std::vector<Vec3> points;  // emitter, hit points, end
  double power = 0;          // W carried after the last bounce
  std::size_t emitter = 0;
  int bounces = 0;
};


std::vector<TracedPath> samplePaths(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry,
                                    std::size_t positionIndex, const Vec3& position, int perEmitter, double tail);

}  // namespace glint::raytrace
