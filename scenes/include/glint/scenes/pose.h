#pragma once
// Posed hands: linear blend skinning (LBS) of a skinned mesh, the WebXR hand glb, on the CPU.
//
// The WebXR hand's 25 joints are siblings in the file (each has its own pose); glint chains
// them by their names as the WebXR Hand Input spec orders them: wrist -> thumb-metacarpal ->
// thumb-phalanx-proximal -> thumb-phalanx-distal -> thumb-tip, and for each finger F of
// index, middle, ring, pinky: wrist -> F-finger-metacarpal -> F-finger-phalanx-proximal ->
// F-finger-phalanx-intermediate -> F-finger-phalanx-distal -> F-finger-tip. Joint frames
// (WebXR): -Z along the bone towards the tip, +Y out of the back of the finger; flexion
// towards the palm is a negative rotation about the joint's X.
//
// A joint rotation R_j (degrees, intrinsic X then Y then Z in the joint's bind frame T_j, as
// object.rotation_deg) moves the joint's subtree: W_j = T_j R_j T_j^-1 (about the joint),
// D_j = D_parent(j) W_j (forward kinematics in the bind frames), and a vertex with weights
// w_b goes to v' = sum_b w_b D_b v / sum_b w_b, its normal to the normalised sum of the linear
// parts. A vertex whose joints all have D = I keeps its rest position and normal bit for bit.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "glint/scenes/mesh.h"
#include "glint/scenes/mesh_io.h"

namespace glint::scenes {

struct SkinnedMesh {
  TriangleMesh rest;                      // the bind pose, exactly as loadMesh reads the file
  std::vector<std::string> joints;
  std::vector<Eigen::Matrix4d> bind;      // per joint: its bind-pose global transform (world)
  // Per rest vertex: the joints and weights (compressed rows, weightStart has size + 1).
  std::vector<std::uint32_t> weightStart, weightJoint;
  std::vector<double> weightValue;
  int jointIndex(const std::string& name) const;  // -1 when absent
};

// Reads the mesh (as loadMesh, with its report) and its skin; InputError (prefixed by `where`)
// when the file has no skin or a rest vertex has no skinned counterpart.
SkinnedMesh loadSkinnedMesh(const std::string& path, const std::string& where, MeshLoadReport* report = nullptr);

struct Pose {
  std::string name = "open";                               // a named pose, or "custom"
  std::vector<std::pair<std::string, Vec3>> rotations_deg; // joint -> (x, y, z) in its frame
  bool isRest() const;
};

// The named poses: open (the rest pose), fist, point (index straight, the rest curled),
// pinch (thumb and index tips together), flat (fingers straightened along the metacarpals).
const std::vector<std::string>& namedPoses();
std::string namedPoseList();  // "open, fist, point, pinch, flat", for messages
std::optional<Pose> namedPose(const std::string& name, const SkinnedMesh* skeleton = nullptr);
// The kinematic parent of a WebXR hand joint ("" for the wrist or an unknown name).
std::string jointParent(const std::string& joint);

// D_j for every joint of `s` (identity where neither the joint nor an ancestor turns).
// InputError naming an unknown joint, with the valid names.
std::vector<Eigen::Matrix4d> jointDeltas(const SkinnedMesh& s, const Pose& p, const std::string& where = "");
// The posed mesh; `moved` receives the joints whose D is not the identity.
TriangleMesh posedMesh(const SkinnedMesh& s, const Pose& p, std::vector<std::string>* moved = nullptr,
                       const std::string& where = "");

}  // namespace glint::scenes
