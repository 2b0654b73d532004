// Posed hands (pose.h): linear blend skinning of the WebXR hand against its own definitions.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "glint/optics/error.h"
#include "glint/scenes/mesh_io.h"
#include "glint/scenes/pose.h"
#include "glint/scenes/shapes.h"

using namespace glint;
using namespace glint::scenes;

namespace {

const SkinnedMesh& hand(const std::string& side = "left") {
  static std::map<std::string, SkinnedMesh> cache;
  auto it = cache.find(side);
  if (it == cache.end()) it = cache.emplace(side, loadSkinnedMesh(builtinHandPath(side), "")).first;
  return it->second;
}

Vec3 joint(const SkinnedMesh& s, const std::string& name, const std::vector<Eigen::Matrix4d>* d = nullptr) {
  const int j = s.jointIndex(name);
  EXPECT_GE(j, 0) << name;
  const Eigen::Matrix4d m = d ? Eigen::Matrix4d((*d)[std::size_t(j)] * s.bind[std::size_t(j)]) : s.bind[std::size_t(j)];
  return m.block<3, 1>(0, 3);
}

// The palm's centre: the mean of the wrist and the four proximal knuckles (which no named pose moves).
Vec3 palm(const SkinnedMesh& s) {
  Vec3 c = joint(s, "wrist");
  for (const char* f : {"index", "middle", "ring", "pinky"}) c += joint(s, std::string(f) + "-finger-phalanx-proximal");
  return c / 5.0;
}

const char* const kTips[] = {"thumb-tip", "index-finger-tip", "middle-finger-tip", "ring-finger-tip", "pinky-finger-tip"};

}  // namespace

TEST(Pose, TheSkinIsTheRestMeshsAndIdentityPosesItBitForBit) {
  for (const char* side : {"left", "right"}) {
    const SkinnedMesh& s = hand(side);
    EXPECT_EQ(s.joints.size(), 25u) << side;
    EXPECT_EQ(s.rest.triangles.size(), loadMesh(builtinHandPath(side), "").triangles.size());
    Pose zero;
    zero.name = "custom";
    for (const auto& j : s.joints) zero.rotations_deg.push_back({j, Vec3::Zero()});
    std::vector<std::string> moved;
    const TriangleMesh m = posedMesh(s, zero, &moved);
    EXPECT_TRUE(moved.empty());
    ASSERT_EQ(m.vertices.size(), s.rest.vertices.size());
    for (std::size_t v = 0; v < m.vertices.size(); ++v) ASSERT_EQ(m.vertices[v], s.rest.vertices[v]) << v;
    EXPECT_EQ(m.normals, s.rest.normals);
    EXPECT_EQ(m.triangles, s.rest.triangles);
  }
}

TEST(Pose, FistCurlsEveryFingertipTowardsThePalm) {
  const SkinnedMesh& s = hand();
  const auto fist = namedPose("fist", &s);
  ASSERT_TRUE(fist);
  const auto d = jointDeltas(s, *fist);
  const Vec3 c = palm(s);
  for (const char* tip : kTips) {
    const double before = (joint(s, tip) - c).norm(), after = (joint(s, tip, &d) - c).norm();
    std::cout << tip << ": " << before * 100 << " cm -> " << after * 100 << " cm from the palm's centre\n";
    EXPECT_LT(after, 0.5 * before) << tip;
  }
}

TEST(Pose, OnlyVerticesWeightedOnMovedJointsMove) {
  const SkinnedMesh& s = hand();
  for (const std::string& name : namedPoses()) {
    std::vector<std::string> moved;
    const TriangleMesh m = posedMesh(s, *namedPose(name, &s), &moved);
    std::set<int> movedJ;
    for (const auto& j : moved) movedJ.insert(s.jointIndex(j));
    std::size_t still = 0, changed = 0;
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
      bool weighted = false;
      for (std::uint32_t k = s.weightStart[v]; k < s.weightStart[v + 1]; ++k) weighted = weighted || movedJ.count(int(s.weightJoint[k]));
      if (!weighted) {
        ASSERT_EQ(m.vertices[v], s.rest.vertices[v]) << name << " vertex " << v;
        ++still;
      } else {
        changed += m.vertices[v] != s.rest.vertices[v];
      }
    }
    std::cout << name << ": " << moved.size() << " joints moved, " << changed << " vertices moved, " << still << " untouched\n";
    if (name == "open") {
      EXPECT_EQ(changed, 0u);
    } else {
      EXPECT_GT(changed, 100u) << name;
    }
  }
}

TEST(Pose, BoneSpacePositionsFollowTheForwardKinematics) {
  // An independent forward kinematics: G'_j = G'_parent (G_parent^-1 G_j) R_j, chained from the
  // wrist; a vertex bound wholly to joint j keeps its position in j's frame: G'_j^-1 v' = G_j^-1 v.
  const SkinnedMesh& s = hand();
  const Pose p = *namedPose("fist", &s);
  const auto d = jointDeltas(s, p);
  const TriangleMesh m = posedMesh(s, p);
  std::map<std::string, Eigen::Matrix3d> rot;
  for (const auto& [j, deg] : p.rotations_deg) {
    const double k = 3.14159265358979323846 / 180;
    rot[j] = (Eigen::AngleAxisd(deg.x() * k, Vec3::UnitX()) * Eigen::AngleAxisd(deg.y() * k, Vec3::UnitY()) *
              Eigen::AngleAxisd(deg.z() * k, Vec3::UnitZ())).toRotationMatrix();
  }
  std::map<std::string, Eigen::Matrix4d> posed;
  std::function<Eigen::Matrix4d(const std::string&)> G = [&](const std::string& j) -> Eigen::Matrix4d {
    if (auto it = posed.find(j); it != posed.end()) return it->second;
    const Eigen::Matrix4d& g = s.bind[std::size_t(s.jointIndex(j))];
    Eigen::Matrix4d r = Eigen::Matrix4d::Identity();
    if (rot.count(j)) r.block<3, 3>(0, 0) = rot[j];
    const std::string parent = jointParent(j);
    const Eigen::Matrix4d out = parent.empty() ? Eigen::Matrix4d(g * r)
                                               : Eigen::Matrix4d(G(parent) * (s.bind[std::size_t(s.jointIndex(parent))].inverse() * g) * r);
    return posed[j] = out;
  };
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const Eigen::Matrix4d fk = G(s.joints[j]);
    EXPECT_LT((fk - d[j] * s.bind[j]).norm(), 1e-12) << s.joints[j];
  }
  std::size_t checked = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (s.weightStart[v + 1] - s.weightStart[v] != 1) continue;
    const std::size_t j = s.weightJoint[s.weightStart[v]];
    const Eigen::Vector4d a = G(s.joints[j]).inverse() * m.vertices[v].homogeneous();
    const Eigen::Vector4d b = s.bind[j].inverse() * s.rest.vertices[v].homogeneous();
    EXPECT_LT((a - b).norm(), 1e-9) << v;
    ++checked;
  }
  EXPECT_GT(checked, 10u);
}

TEST(Pose, UnknownJointsAreNamed) {
  Pose p;
  p.name = "custom";
  p.rotations_deg.push_back({"index-finger-phalanx-proximall", Vec3(0, 40, 0)});
  try {
    jointDeltas(hand(), p, "scene.toml:3:1: object.");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.toml:3:1: object.pose names an unknown joint \"index-finger-phalanx-proximall\""),
              std::string::npos) << e.what();
  }
}

TEST(Pose, PinchBringsTheThumbTipToTheIndexTip) {
  const SkinnedMesh& s = hand();
  const auto d = jointDeltas(s, *namedPose("pinch", &s));
  const double before = (joint(s, "thumb-tip") - joint(s, "index-finger-tip")).norm();
  const double after = (joint(s, "thumb-tip", &d) - joint(s, "index-finger-tip", &d)).norm();
  std::cout << "pinch: thumb tip to index tip " << before * 100 << " cm -> " << after * 100 << " cm\n";
  EXPECT_LT(after, 0.015);
}

TEST(Pose, FlatStraightensEveryFinger) {
  // Each phalanx continues its metacarpal's direction.
  const SkinnedMesh& s = hand();
  const auto d = jointDeltas(s, *namedPose("flat", &s));
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    const std::string F = std::string(f) + "-finger";
    const Vec3 m = (joint(s, F + "-phalanx-proximal") - joint(s, F + "-metacarpal")).normalized();
    const Vec3 t = (joint(s, F + "-tip", &d) - joint(s, F + "-phalanx-proximal", &d)).normalized();
    EXPECT_GT(m.dot(t), std::cos(1e-6)) << F;
  }
}
