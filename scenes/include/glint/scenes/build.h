#pragma once
// Building a scene from its description: meshes loaded and scaled, the reference point
// fixed, the pose of each sweep position computed. All lengths in metres.
//
// Placement contract (docs/scene-format.md): a point v of the object's local geometry (in
// metres, scale applied) goes to
//     world = position + R (v - anchor),   R = Rx(rx) Ry(ry) Rz(rz)
// (intrinsic rotations: first about X, then about the new Y, then the new Z), where anchor
// is the reference point (centroid of the surface, the mesh origin, or the bounding-box
// centre) and position is object.position or the sweep position.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "glint/scenes/mesh.h"
#include "glint/scenes/scene_desc.h"

namespace glint::scenes {

Eigen::Matrix3d rotationFromIntrinsicXYZ(const Vec3& angles_deg);

struct ObjectGeometry {
  Shape shape = Sphere{};    // the description's shape (shape.h)
  double radius_m() const { return radiusOf(shape); }
  TriangleMesh mesh;         // local frame, metres, anchor at the origin
  Vec3 anchorLocal_m = Vec3::Zero();  // the anchor in the shape's own frame (before the shift)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  std::vector<std::string> warnings;
  std::vector<std::string> poseMoved;  // the joints object.pose moved (empty: the rest pose)
  // Per triangle of `mesh`: 0 = the object's material, k + 1 = object.materialMap[k]; empty
  // when the whole object has the object's material.
  std::vector<std::uint32_t> triangleMaterial;

  // Mesh placed with its reference point at `position`.
  TriangleMesh placed(const Vec3& position) const;

  // The scene's fixed objects (SceneDesc::fixedObjects, in order), placed in the world. Set
  // on the tracked object's geometry by buildObject; empty on each fixed object's own.
  struct Fixed {
    std::size_t index = 0;                           // in SceneDesc::fixedObjects
    std::shared_ptr<const ObjectGeometry> geometry;  // its local geometry (as above)
    Vec3 position = Vec3::Zero();                    // where its reference point stands
    TriangleMesh mesh;                               // geometry->placed(position)
    // Its bounding sphere in the world: an analytic sphere itself, a mesh the sphere about its
    // box's centre through its farthest vertex.
    Vec3 boundCentre = Vec3::Zero();
    double boundRadius = 0;
  };
  std::vector<Fixed> fixed;
};

// The sweeps' clearance of the sensor plane (the plane of sensorPlaneRect, the side its
// normal points to above it): per sweep ("positions", "gap", "calibration", each checked
// once when they are the same set) the positions at which the placed object reaches below the
// plane by more than 1e-9 m, i.e. cuts through the sensor plane and the board under it. The
// sphere by its analytic radius, every other shape by its mesh's vertices (exact for a
// triangle mesh: a height is linear over a triangle). Empty: every position is clear. A grid
// sweep costs 8 corner checks when it is clear and one closed-form count per x row when it
// is not; a list, one check per position.
struct PlaneCut {
  std::string sweep;
  std::size_t count = 0;    // positions of this sweep that cut the plane
  std::size_t index = 0;    // the deepest of them
  Vec3 position = Vec3::Zero();
  double depth_m = 0;       // how far below the plane its lowest point is
};
std::vector<PlaneCut> planeCuts(const SceneDesc& scene, const ObjectGeometry& geometry);

// Fixed objects that reach below the sensor plane by more than 1e-9 m (they stand there for
// the whole sweep): per fixed object (index in ObjectGeometry::fixed), how deep.
struct FixedPlaneCut {
  std::size_t fixed = 0;
  double depth_m = 0;
};
std::vector<FixedPlaneCut> fixedPlaneCuts(const SceneDesc& scene, const ObjectGeometry& geometry);

// The sweeps' overlaps of the tracked object with the fixed objects: per sweep (as planeCuts)
// and fixed object, the positions at which their surfaces meet, the first of them by index.
// Two analytic spheres by their radii; a sphere and a mesh by the distance from the centre to
// the mesh's triangles; two meshes by exact segment-triangle tests of every edge of each
// against the triangles of the other (two triangles that are not coplanar meet exactly when
// an edge of one crosses the other). Surfaces that meet count; an object wholly inside
// another does not (it cuts nothing). Positions whose bounding spheres are apart cost one test.
struct ObjectCut {
  std::string sweep;
  std::size_t fixed = 0;
  std::size_t count = 0;
  std::size_t index = 0;
  Vec3 position = Vec3::Zero();
};
std::vector<ObjectCut> objectCuts(const SceneDesc& scene, const ObjectGeometry& geometry);

// `sphereLevel`: icosphere subdivision of the sphere's tessellation (analytic users ignore it).
// The tracked object, with the fixed objects in ObjectGeometry::fixed.
ObjectGeometry buildObject(const SceneDesc& scene, int sphereLevel = 4);
// One object's own geometry (no fixed objects); `where` names it in errors about its surface.
ObjectGeometry buildObject(const ObjectDesc& object, const std::string& where, int sphereLevel = 4);


}  // namespace glint::scenes
