#pragma once
// The first direction of a path from an emitter point or a receiver aperture point, drawn
// towards the objects, with the solid-angle density of each sampler (the weights are the
// emitter's intensity, or the receiver's response, over it). Each sampler is checked against
// its density by a chi-square test (tests/raytrace/test_launch.cpp).
#include <utility>
#include <vector>

#include "glint/optics/sampling.h"
#include "glint/optics/sobol.h"
#include "glint/scenes/scene_desc.h"
#include "placed.h"

namespace glint::raytrace {

using optics::Frame;

// The radius of a cone's target, the bounding sphere (c, r) seen from the point e, with the
// window taken into account: a plane-parallel slab of thickness t and index n shifts a ray
// that crosses it at angle theta to its normal sideways by t (tan theta - tan theta_t), so the
// directions from e that reach the sphere through the window are those of a sphere wider by
// that shift at the cone's edge (theta capped at 85 degrees). Only the variance depends on it:
// the emitter's own distribution in the mixtures covers every direction.
double coneRadius(const Placed& pl, const Vec3& e, const Vec3& c, double r);

// The cone from point e around the tracked object's bounding sphere (widened under a window,
// coneRadius): its half-angle's cosine, frame and uniform pdf; `outside`: e is outside the
// sphere (otherwise the emitter's own distribution is sampled).
struct LaunchCone {
  bool outside = false;
  double cosMax = 1, pdf = 0;
  Frame frame;
};
LaunchCone launchCone(const Placed& pl, const Vec3& e);

// An emitter sample from point e (cone = launchCone(pl, e)) in a scene without fixed objects:
// the cone alone when nothing but the object can be hit; with a board or a window, the
// one-sample mixture (rng.uniform() < 1/2: the cone) of the cone and the emitter's own
// distribution (emFrame: the emitter's frame), weighted by the balance heuristic; with e
// inside the bounding sphere, the own distribution alone. Returns the direction and its weight
// I(w) / pdf(w) (the total flux for the own distribution). launchAroundPdf is pdf(w).
std::pair<Vec3, double> launchAround(const Placed& pl, const scenes::SensorDesc& em, const Frame& emFrame, const LaunchCone& cone,
                                     double u1, double u2, optics::SampleStream& rng);
double launchAroundPdf(const Placed& pl, const scenes::SensorDesc& em, const LaunchCone& cone, const Vec3& w);

// An emitter sample from point e when fixed objects are present: a one-sample mixture, chosen
// by u3, of a uniform cone towards each bounding sphere (widened under a window, coneRadius;
// the emitter's own distribution when e is inside it) and, when the board or a window can be
// reached, the emitter's own distribution; weighted by the balance heuristic, beta = I(w) /
// (mean of the components' pdfs), so every direction in which the emitter shines and something
// can be hit is covered. `cones` is the caller's buffer (no allocation per sample once it has
// grown). launchTowardsPdf is the mixture's density at w.
struct TowardsCone {
  bool inside;
  Frame frame;
  double cosMax;
};
std::pair<Vec3, double> launchTowards(const Placed& pl, const scenes::SensorDesc& em, const Frame& emFrame, const Vec3& e, double u1,
                                      double u2, double u3, std::vector<TowardsCone>& cones);
double launchTowardsPdf(const Placed& pl, const scenes::SensorDesc& em, const Vec3& e, const Vec3& w);

// The launch of a receiver path from aperture point e in scenes without fixed objects or a
// window (ReceiverSampler): when e is outside the object's bounding sphere, a uniform cone
// towards it, in a one-sample mixture (rng.uniform() < 1/2: the cone) with the part's own
// distribution when the board can be reached; inside it, the own distribution alone. `own`
// draws from that distribution (a local direction of `frame`). The selector makes the
// integrand discontinuous in the selecting draw, which costs the scrambled Sobol' points much
// of their gain: mixing the cone with the response for a receiver alone in the scene made the
// Lambert sphere's time to precision ~400x worse (independent draws were unaffected), so the
// mixture is kept to where the board needs it. launchPdf is its density at w, `ownPdf` the own
// distribution's there.
template <class Own>
Vec3 launchDirection(const Placed& pl, const Vec3& e, const Frame& frame, double u1, double u2, optics::SampleStream& rng, Own&& own) {
  const LaunchCone cone = launchCone(pl, e);
  if (!cone.outside) return frame.toWorld(own(u1, u2));
  if (!pl.others() || rng.uniform() < 0.5) return cone.frame.toWorld(optics::sampleUniformCone(u1, u2, cone.cosMax));
  return frame.toWorld(own(u1, u2));
}
double launchPdf(const Placed& pl, const Vec3& e, const Vec3& w, double ownPdf);

}  // namespace glint::raytrace
