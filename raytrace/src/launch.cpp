#include "launch.h"

#include <algorithm>
#include <cmath>

namespace glint::raytrace {

double coneRadius(const Placed& pl, const Vec3& e, const Vec3& c, double r) {
  if (!pl.hasCover) return r;
  const Vec3 toC = c - e;
  const double dc = toC.norm();
  if (!(dc > r)) return r;
  const double cosC = std::min(1.0, std::abs(toC.dot(pl.coverN)) / dc);
  const double theta = std::min(std::acos(cosC) + std::asin(r / dc), 85.0 * kPi / 180.0);
  const double st = std::min(0.999, std::sin(theta) / pl.coverIndex);  // sin theta_t
  return r + std::max(0.0, pl.coverT * (std::tan(theta) - st / std::sqrt(1.0 - st * st)));
}

LaunchCone launchCone(const Placed& pl, const Vec3& e) {
  LaunchCone c;
  const Vec3 toC = pl.centre - e;
  const double dc = toC.norm();
  const double rc = coneRadius(pl, e, pl.centre, pl.radius);
  c.outside = dc > rc * (1 + 1e-12);
  if (!c.outside) return c;
  c.cosMax = std::sqrt(std::max(0.0, 1.0 - (rc / dc) * (rc / dc)));
  c.frame = Frame(toC / dc);
  c.pdf = optics::uniformConePdf(c.cosMax);
  return c;
}

namespace {
// (A window bends rays: straight lines in the cone no longer cover the object.)
bool coneAlone(const Placed& pl) { return !pl.others() && !pl.hasCover; }
}  // namespace

double launchAroundPdf(const Placed& pl, const scenes::SensorDesc& em, const LaunchCone& cone, const Vec3& w) {
  if (!cone.outside) return em.emitterPdf(w);
  const double inCone = cone.frame.toLocal(w).z() >= cone.cosMax ? cone.pdf : 0.0;
  return coneAlone(pl) ? inCone : 0.5 * inCone + 0.5 * em.emitterPdf(w);
}

std::pair<Vec3, double> launchAround(const Placed& pl, const scenes::SensorDesc& em, const Frame& emFrame, const LaunchCone& cone,
                                     double u1, double u2, optics::SampleStream& rng) {
  if (!cone.outside) return {emFrame.toWorld(em.emitter.sampleDirection(u1, u2).direction), em.emitter.totalFlux_W()};
  if (coneAlone(pl)) {
    const Vec3 w = cone.frame.toWorld(optics::sampleUniformCone(u1, u2, cone.cosMax));
    return {w, em.emitterIntensity(w) / cone.pdf};
  }
  // Keep the full cone where the board can be reached: the one-sample mixture of the cone
  // towards the object and the emitter's own distribution (balance heuristic).
  const Vec3 w = rng.uniform() < 0.5 ? cone.frame.toWorld(optics::sampleUniformCone(u1, u2, cone.cosMax))
                                     : emFrame.toWorld(em.emitter.sampleDirection(u1, u2).direction);
  const double pdf = launchAroundPdf(pl, em, cone, w);
  return {w, pdf > 0 ? em.emitterIntensity(w) / pdf : 0.0};
}

namespace {
bool withEmitterDistribution(const Placed& pl) { return pl.hasBoard || pl.hasCover; }

void towardsCones(const Placed& pl, const scenes::SensorDesc& em, const Vec3& e, std::vector<TowardsCone>& cones) {
  cones.clear();
  for (const auto& [c, r0] : pl.bounds) {
    const double r = coneRadius(pl, e, c, r0);
    const Vec3 toC = c - e;
    const double dc = toC.norm();
    const bool inside = !(dc > r * (1 + 1e-12));
    cones.push_back({inside, Frame(inside ? em.normal : Vec3(toC / dc)), inside ? -1.0 : std::sqrt(std::max(0.0, 1.0 - (r / dc) * (r / dc)))});
  }
}

double towardsPdf(const Placed& pl, const scenes::SensorDesc& em, const std::vector<TowardsCone>& cones, const Vec3& w) {
  const bool withEmitter = withEmitterDistribution(pl);
  double pdf = withEmitter ? em.emitterPdf(w) : 0.0;
  for (const TowardsCone& c : cones) {
    if (c.inside) pdf += em.emitterPdf(w);
    else if (c.frame.toLocal(w).z() >= c.cosMax) pdf += optics::uniformConePdf(c.cosMax);
  }
  return pdf / double(cones.size() + (withEmitter ? 1 : 0));
}
}  // namespace

std::pair<Vec3, double> launchTowards(const Placed& pl, const scenes::SensorDesc& em, const Frame& emFrame, const Vec3& e, double u1,
                                      double u2, double u3, std::vector<TowardsCone>& cones) {
  towardsCones(pl, em, e, cones);
  const std::size_t nc = cones.size() + (withEmitterDistribution(pl) ? 1 : 0);
  const std::size_t pick = std::min(nc - 1, std::size_t(u3 * double(nc)));
  Vec3 w;
  if (pick < cones.size() && !cones[pick].inside) w = cones[pick].frame.toWorld(optics::sampleUniformCone(u1, u2, cones[pick].cosMax));
  else w = emFrame.toWorld(em.emitter.sampleDirection(u1, u2).direction);
  const double pdf = towardsPdf(pl, em, cones, w);
  return {w, pdf > 0 ? em.emitterIntensity(w) / pdf : 0.0};
}

double launchTowardsPdf(const Placed& pl, const scenes::SensorDesc& em, const Vec3& e, const Vec3& w) {
  std::vector<TowardsCone> cones;
  towardsCones(pl, em, e, cones);
  return towardsPdf(pl, em, cones, w);
}

double launchPdf(const Placed& pl, const Vec3& e, const Vec3& w, double ownPdf) {
  const LaunchCone cone = launchCone(pl, e);
  if (!cone.outside) return ownPdf;
  const Vec3 toC = pl.centre - e;
  const double inCone = toC.dot(w) >= cone.cosMax * toC.norm() ? cone.pdf : 0.0;
  return pl.others() ? 0.5 * inCone + 0.5 * ownPdf : inCone;
}

}  // namespace glint::raytrace
