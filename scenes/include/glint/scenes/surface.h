#pragma once
// Geometric queries on the object's surface at one sweep position (the gap study):
// the surface point nearest to a point, and the glint point of an emitter/receiver pair.
//
// Glint point of a pair (e, r): the surface point x minimising the range sum |x - e| + |x - r|,
// i.e. where the growing prolate spheroid with foci e and r (000, Section III: the
// iso-intensity surfaces of eq. 1) first touches the object. On a smooth convex surface this
// is the specular point (Fermat: the gradient (x-e)/|x-e| + (x-r)/|x-r| is along the normal,
// so the reflection law holds there); on a mesh it is the exact minimiser over the triangles
// (the range sum is convex, so each triangle's minimum is the in-plane image-source point
// when that lies inside, else on an edge). It is the point the ideal model's range sum
// refers to, so it is the natural "what did the localiser find" reference for a reflector.
// All lengths in metres.
#include <optional>

#include "glint/scenes/build.h"

namespace glint::scenes {

class SurfaceQuery {
public:
  // The object placed with its reference point at `position` (the analytic sphere stays
  // analytic; every other shape uses its triangles).
  SurfaceQuery(const ObjectGeometry& geometry, const Vec3& position);
  // The surface point nearest to q.
  Vec3 closestPoint(const Vec3& q) const;
  // argmin over the surface of |x - e| + |x - r| (both points outside the object).
  Vec3 glintPoint(const Vec3& e, const Vec3& r) const;

private:
  bool m_sphere = false;
  Vec3 m_centre = Vec3::Zero();
  double m_radius = 0;
  TriangleMesh m_mesh;
};

// The glint point on a sphere (centre c, radius R) for a source at e and an observer at y,
// both outside: the point g with the reflection law at g (bracketed bisection on the arc in
// the plane of c, e and y). nullopt when it does not exist (a point inside, or g not seen
// from both). The transport's mirror glint and SurfaceQuery share it.
std::optional<Vec3> sphereGlintPoint(const Vec3& c, double R, const Vec3& e, const Vec3& y);

// Closest point to q on triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closestPointOnTriangle(const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c);
// argmin of |x - e| + |x - r| over triangle (a, b, c).
Vec3 rangeSumMinimumOnTriangle(const Vec3& e, const Vec3& r, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace glint::scenes
