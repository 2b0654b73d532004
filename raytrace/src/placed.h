#pragma once
// One traced position's Embree scene: the tracked object where the sweep puts it, the fixed
// objects, the board and the window, with what the estimators need to know about each. The
// one placement of the transport, `glint bench trace` and the path pictures (paths.h).
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "embree.h"
#include "glint/optics/sampling.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_desc.h"

namespace glint::raytrace {

// The tracked object is geometry 0 of `scene`; the fixed objects follow (fixedOf), then the
// board and the window's faces.
struct Placed {
  Scene scene;
  Vec3 centre;         // bounding sphere
  double radius;
  bool analyticSphere;
  bool disc;
  Vec3 discCentre, discNormal;  // disc faces discNormal (-z rotated)
  double discRadius;
  std::shared_ptr<const scenes::TriangleMesh> mesh;  // placed mesh (for image sources), or null
  bool hasBoard = false;
  unsigned boardID = ~0u;
  Vec3 boardNormal = Vec3::UnitZ();
  // The fixed objects: geometry id -> index in ObjectGeometry::fixed (-1: not a fixed object).
  std::vector<int> fixedOf = {};
  bool hasFixed() const { return !fixedOf.empty(); }
  int fixedAt(unsigned geomID) const { return geomID < fixedOf.size() ? fixedOf[geomID] : -1; }
  // Something besides the tracked object and the window reflects: the board or a fixed object.
  bool others() const { return hasBoard || hasFixed(); }
  // The tracked object is an analytic sphere and nothing else is in the scene: a ray that
  // leaves its surface from outside into the outer half-space of the tangent plane hits
  // nothing (a convex body lies behind each of its tangent planes), so no query is needed.
  bool loneConvex() const { return analyticSphere && !others() && !hasCover; }
  // With fixed objects: the bounding spheres (centre, radius) of the tracked object, then of
  // each fixed object.
  std::vector<std::pair<Vec3, double>> bounds = {};
  // The cover: bottom face through coverBottom, top face through coverTop, normal coverN.
  bool hasCover = false;
  unsigned coverBottomID = ~0u, coverTopID = ~0u;
  Vec3 coverN = Vec3::UnitZ(), coverBottom = Vec3::Zero(), coverTop = Vec3::Zero();
  Vec3 coverU = Vec3::UnitX(), coverV = Vec3::UnitY();
  double coverHalfW = 0, coverHalfL = 0, coverT = 0, coverIndex = 1;
  bool insideCover(const Vec3& q) const {
    const Vec3 d = q - coverBottom;
    return std::abs(d.dot(coverU)) <= coverHalfW && std::abs(d.dot(coverV)) <= coverHalfL;
  }
};

// The tracked object's surface placed at `pos`: its vertices (position + R v) and triangles,
// what the ray tracer reads (no normals, no parts).
std::shared_ptr<const scenes::TriangleMesh> tracedSurface(const scenes::ObjectGeometry& g, const Vec3& pos);

// The scene of one position. A mesh object is an instance of `prototype` when given (its
// BVH is built once), else rebuilt here; the placed mesh is kept only when `needMesh`
// (image sources of mirror facets).
Placed place(const Device& dev, const scenes::ObjectGeometry& g, const Vec3& pos,
             const std::optional<scenes::BoardDesc>& board = std::nullopt,
             const std::optional<scenes::CoverDesc>& cover = std::nullopt, const Scene* prototype = nullptr,
             double prototypeRadius = 0, bool needMesh = true);

}  // namespace glint::raytrace
