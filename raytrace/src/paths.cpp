#include "glint/raytrace/paths.h"

#include <algorithm>
#include <cmath>

#include "glint/optics/brdf.h"
#include "glint/optics/rng.h"
#include "glint/optics/streams.h"
#include "glint/optics/sampling.h"
#include "embree.h"
#include "launch.h"
#include "placed.h"

namespace glint::raytrace {

std::vector<TracedPath> samplePaths(const scenes::SceneDesc& scene, const scenes::ObjectGeometry& geometry,
                                    std::size_t positionIndex, const Vec3& position, int perEmitter, double tail) {
  std::vector<TracedPath> out;
  if (perEmitter <= 0) return out;
  Device device;
  // The transport's placement: the tracked object and the fixed objects (the board and the
  // window are not drawn as path ends: paths that miss the objects end on the sensor plane).
  const Placed pl = place(device, geometry, position);
  const Scene& es = pl.scene;
  device.check("samplePaths");
  // The materials by geometry: the tracked object's (its first), then each fixed object's.
  std::vector<optics::Brdf> fixedBrdfs;
  for (const auto& fx : geometry.fixed) fixedBrdfs.push_back(scene.fixedObjects[fx.index].material.brdf());
  const optics::Brdf tracked = scene.material.brdf();
  auto brdfOf = [&](unsigned geomID) -> const optics::Brdf& {
    const int f = pl.fixedAt(geomID);
    return f >= 0 ? fixedBrdfs[std::size_t(f)] : tracked;
  };
  const scenes::PlaneRect plane = scenes::sensorPlaneRect(scene);
  const int maxBounces = int(std::max<std::int64_t>(1, scene.simulation.maxBounces));
  for (std::size_t k = 0; k < scene.sensors.size(); ++k) {
    const auto& s = scene.sensors[k];
    if (!s.emits()) continue;
    const Vec3 e = s.emitterPosition();
    // The cone towards the tracked object; inside its bounding sphere (a large mesh close to
    // the board) the emitter's own pattern instead (flux weight Phi / N).
    const LaunchCone cone = launchCone(pl, e);
    const optics::Frame ef(s.normal);
    optics::Rng rng(scene.simulation.seed, positionIndex, k, optics::streams::kPathsBatch);
    for (int i = 0; i < perEmitter; ++i) {
      TracedPath p;
      p.emitter = k;
      p.points.push_back(e);
      const double u1 = rng.uniform(), u2 = rng.uniform();
      Vec3 w0;
      double beta;
      if (cone.outside) {
        w0 = cone.frame.toWorld(optics::sampleUniformCone(u1, u2, cone.cosMax));
        beta = s.emitterIntensity(w0) / cone.pdf / perEmitter;
      } else {
        w0 = ef.toWorld(s.emitter.sampleDirection(u1, u2).direction);
        beta = s.emitter.totalFlux_W() / perEmitter;
      }
      Vec3 o = e, w = w0;
      bool alive = beta > 0;
      while (alive) {
        const auto hit = es.intersect(o, w, 1e-9, 1e30);
        if (!hit) {
          // Leaves the object: to the sensor plane when heading down, else a tail.
          const double dn = w.dot(plane.normal);
          const double t = dn < -1e-9 ? (plane.origin - o).dot(plane.normal) / dn : tail;
          p.points.push_back(o + std::min(t, 4 * tail) * w);
          break;
        }
        p.points.push_back(hit->point);
        if (p.bounces >= maxBounces) break;
        Vec3 nrm = hit->normal;
        if (nrm.dot(w) > 0) nrm = -nrm;
        const optics::Frame f(nrm);
        const auto bs = optics::sample(brdfOf(hit->geomID), f.toLocal(-w), rng.uniform(), rng.uniform());
        ++p.bounces;
        if (!bs || !(bs->weight > 0)) {
          alive = false;
          beta = 0;
          break;
        }
        beta *= bs->weight;
        w = f.toWorld(bs->wo).normalized();
        o = hit->point + 1e-9 * std::max(1.0, hit->point.norm()) * nrm;
      }
      p.power = beta;
      if (p.points.size() >= 3) out.push_back(std::move(p));  // only paths that met the object
    }
  }
  return out;
}

}  // namespace glint::raytrace
