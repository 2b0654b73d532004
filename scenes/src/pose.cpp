#include "glint/scenes/pose.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <unordered_map>

#include "assimp_io.h"
#include "glint/optics/error.h"
#include "glint/scenes/mesh_io.h"

namespace glint::scenes {

namespace {

const char* const kFingers[] = {"index-finger", "middle-finger", "ring-finger", "pinky-finger"};

Eigen::Matrix3d eulerXYZ(const Vec3& deg) {
  const double k = 3.14159265358979323846 / 180.0;
  return (Eigen::AngleAxisd(deg.x() * k, Vec3::UnitX()) * Eigen::AngleAxisd(deg.y() * k, Vec3::UnitY()) *
          Eigen::AngleAxisd(deg.z() * k, Vec3::UnitZ()))
      .toRotationMatrix();
}

Vec3 toEulerXYZ(const Eigen::Matrix3d& r) {
  const Vec3 a = r.eulerAngles(0, 1, 2);
  return a * (180.0 / 3.14159265358979323846);
}

Vec3 jointPosition(const SkinnedMesh& s, int j) { return s.bind[std::size_t(j)].block<3, 1>(0, 3); }

// Flexion (negative X) of each finger's phalanges and the thumb's.
Pose curled(const std::string& name, bool index, bool thumb, double scale) {
  Pose p;
  p.name = name;
  for (const char* f : kFingers) {
    if (!index && std::string(f) == "index-finger") continue;
    const std::string F(f);
    p.rotations_deg.push_back({F + "-phalanx-proximal", Vec3(-80.0 * scale, 0, 0)});
    p.rotations_deg.push_back({F + "-phalanx-intermediate", Vec3(-95.0 * scale, 0, 0)});
    p.rotations_deg.push_back({F + "-phalanx-distal", Vec3(-60.0 * scale, 0, 0)});
  }
  if (thumb) {
    p.rotations_deg.push_back({"thumb-metacarpal", Vec3(-20.0 * scale, 25.0 * scale, 0)});
    p.rotations_deg.push_back({"thumb-phalanx-proximal", Vec3(-45.0 * scale, 0, 0)});
    p.rotations_deg.push_back({"thumb-phalanx-distal", Vec3(-55.0 * scale, 0, 0)});
  }
  return p;
}

// Each finger's phalanges turned, root to tip, so that their bones continue the metacarpal's
// direction (the smallest rotation per joint, after the parents' turns).
Pose flat(const SkinnedMesh& s) {
  Pose p;
  p.name = "flat";
  for (const char* f : kFingers) {
    const std::string F(f);
    const std::string chain[] = {F + "-metacarpal", F + "-phalanx-proximal", F + "-phalanx-intermediate", F + "-phalanx-distal",
                                 F + "-tip"};
    int idx[5];
    for (int k = 0; k < 5; ++k) idx[k] = s.jointIndex(chain[k]);
    if (std::any_of(idx, idx + 5, [](int i) { return i < 0; })) continue;
    const Vec3 target = (jointPosition(s, idx[1]) - jointPosition(s, idx[0])).normalized();
    Eigen::Matrix3d acc = Eigen::Matrix3d::Identity();  // the parents' world rotation so far
    for (int k = 1; k < 4; ++k) {
      const Vec3 dir = acc * (jointPosition(s, idx[k + 1]) - jointPosition(s, idx[k])).normalized();
      const Eigen::Matrix3d q = Eigen::Quaterniond::FromTwoVectors(dir, target).toRotationMatrix();
      const Eigen::Matrix3d frame = acc * s.bind[std::size_t(idx[k])].block<3, 3>(0, 0);
      const Eigen::Matrix3d local = frame.inverse() * q * frame;
      p.rotations_deg.push_back({chain[k], toEulerXYZ(local)});
      acc = q * acc;
    }
  }
  return p;
}

// Thumb and index turned to meet: the thumb metacarpal's (x, y, z), the flexions of the thumb's
// proximal and distal phalanges and of the index's proximal and intermediate ones (starting at
// -35 and -40) that bring the two tips closest, by a 10-degree grid over the thumb's
// (x, y, proximal, distal) and then coordinate descent over all seven with steps of 8, 4, 2, 1
// and 0.5 degrees within +-90 (deterministic: ties keep the earlier candidate).
void opposeThumb(const SkinnedMesh& s, Pose& p) {
  const int tip = s.jointIndex("thumb-tip"), target = s.jointIndex("index-finger-tip");
  if (tip < 0 || target < 0) return;
  auto posed = [&](const std::array<double, 7>& a) {
    Pose q = p;
    q.rotations_deg.push_back({"thumb-metacarpal", Vec3(a[0], a[1], a[2])});
    q.rotations_deg.push_back({"thumb-phalanx-proximal", Vec3(a[3], 0, 0)});
    q.rotations_deg.push_back({"thumb-phalanx-distal", Vec3(a[4], 0, 0)});
    q.rotations_deg.push_back({"index-finger-phalanx-proximal", Vec3(a[5], 0, 0)});
    q.rotations_deg.push_back({"index-finger-phalanx-intermediate", Vec3(a[6], 0, 0)});
    return q;
  };
  auto gap = [&](const std::array<double, 7>& a) {
    const auto d = jointDeltas(s, posed(a));
    const Vec3 t = (d[std::size_t(tip)] * s.bind[std::size_t(tip)]).block<3, 1>(0, 3);
    const Vec3 i = (d[std::size_t(target)] * s.bind[std::size_t(target)]).block<3, 1>(0, 3);
    return (t - i).norm();
  };
  std::array<double, 7> best{0, 0, 0, 0, 0, -35, -40};
  double bestGap = gap(best);
  for (int mx = -40; mx <= 10; mx += 10)
    for (int my = -40; my <= 40; my += 10)
      for (int px = -60; px <= 0; px += 10)
        for (int dx = -60; dx <= 0; dx += 10) {
          const std::array<double, 7> a{double(mx), double(my), 0.0, double(px), double(dx), -35, -40};
          if (const double g = gap(a); g < bestGap) bestGap = g, best = a;
        }
  for (double step : {8.0, 4.0, 2.0, 1.0, 0.5})
    for (bool improved = true; improved;) {
      improved = false;
      for (std::size_t k = 0; k < 7; ++k)
        for (double sgn : {-1.0, 1.0}) {
          std::array<double, 7> a = best;
          a[k] += sgn * step;
          if (std::abs(a[k]) > 90.0) continue;
          if (const double g = gap(a); g < bestGap - 1e-12) bestGap = g, best = a, improved = true;
        }
    }
  p = posed(best);
}

}  // namespace

int SkinnedMesh::jointIndex(const std::string& name) const {
  const auto it = std::find(joints.begin(), joints.end(), name);
  return it == joints.end() ? -1 : int(it - joints.begin());
}

SkinnedMesh loadSkinnedMesh(const std::string& path, const std::string& where, MeshLoadReport* report) {
  const std::string prefix = where.empty() ? path : where;
  SkinnedMesh s;
  s.rest = loadMesh(path, where, report);
  assimp_io::SkinResult skin;
  assimp_io::plugin().readSkin(path, skin);
  if (skin.status != assimp_io::ReadResult::Ok) throw InputError(prefix + ": cannot read the skin of \"" + path + "\" (" + skin.error + ")");
  if (skin.jointNames.empty()) throw InputError(prefix + ": mesh \"" + path + "\" has no skeleton (no skin weights): it cannot be posed");
  s.joints = skin.jointNames;
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = skin.jointBind[16 * j + std::size_t(4 * r + c)];
    s.bind.push_back(m);
  }
  // The skin's vertices are the rest mesh's, by their exact positions (both are the file's
  // vertices under the same node transforms).
  struct Key {
    float x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return std::hash<float>()(k.x) * 73856093u ^ std::hash<float>()(k.y) * 19349663u ^ std::hash<float>()(k.z) * 83492791u;
    }
  };
  std::unordered_map<Key, std::uint32_t, Hash> byPosition;
  const std::size_t nv = skin.mesh.positions.size() / 3;
  for (std::size_t v = 0; v < nv; ++v)
    byPosition.emplace(Key{skin.mesh.positions[3 * v], skin.mesh.positions[3 * v + 1], skin.mesh.positions[3 * v + 2]}, std::uint32_t(v));
  s.weightStart.push_back(0);
  for (std::size_t v = 0; v < s.rest.vertices.size(); ++v) {
    const Vec3& p = s.rest.vertices[v];
    const auto it = byPosition.find(Key{float(p.x()), float(p.y()), float(p.z())});
    if (it == byPosition.end()) {
      throw InputError(prefix + ": mesh \"" + path + "\": rest vertex " + std::to_string(v) + " has no skinned counterpart");
    }
    for (std::uint32_t k = skin.weightStart[it->second]; k < skin.weightStart[it->second + 1]; ++k) {
      s.weightJoint.push_back(skin.weightJoint[k]);
      s.weightValue.push_back(double(skin.weightValue[k]));
    }
    s.weightStart.push_back(std::uint32_t(s.weightJoint.size()));
  }
  return s;
}

bool Pose::isRest() const {
  return std::all_of(rotations_deg.begin(), rotations_deg.end(), [](const auto& r) { return r.second == Vec3::Zero(); });
}

const std::vector<std::string>& namedPoses() {
  static const std::vector<std::string> k{"open", "fist", "point", "pinch", "flat"};
  return k;
}

std::string namedPoseList() {
  std::string s;
  for (const auto& k : namedPoses()) s += (s.empty() ? "" : ", ") + k;
  return s;
}

std::optional<Pose> namedPose(const std::string& name, const SkinnedMesh* skeleton) {
  if (name == "open") return Pose{};
  if (name == "fist") return curled("fist", true, true, 1.0);
  if (name == "point") return curled("point", false, true, 1.0);
  if (name == "pinch") {
    Pose p = curled("pinch", false, false, 1.0);
    p.rotations_deg.push_back({"index-finger-phalanx-distal", Vec3(-20, 0, 0)});
    if (skeleton) {
      opposeThumb(*skeleton, p);
    } else {
      p.rotations_deg.push_back({"index-finger-phalanx-proximal", Vec3(-35, 0, 0)});
      p.rotations_deg.push_back({"index-finger-phalanx-intermediate", Vec3(-40, 0, 0)});
    }
    return p;
  }
  if (name == "flat") {
    if (!skeleton) return Pose{"flat", {}};
    return flat(*skeleton);
  }
  return std::nullopt;
}

std::string jointParent(const std::string& j) {
  if (j == "wrist") return "";
  if (j == "thumb-metacarpal") return "wrist";
  if (j == "thumb-phalanx-proximal") return "thumb-metacarpal";
  if (j == "thumb-phalanx-distal") return "thumb-phalanx-proximal";
  if (j == "thumb-tip") return "thumb-phalanx-distal";
  for (const char* f : kFingers) {
    const std::string F(f);
    if (j == F + "-metacarpal") return "wrist";
    if (j == F + "-phalanx-proximal") return F + "-metacarpal";
    if (j == F + "-phalanx-intermediate") return F + "-phalanx-proximal";
    if (j == F + "-phalanx-distal") return F + "-phalanx-intermediate";
    if (j == F + "-tip") return F + "-phalanx-distal";
  }
  return "";
}

std::vector<Eigen::Matrix4d> jointDeltas(const SkinnedMesh& s, const Pose& p, const std::string& where) {
  const std::size_t n = s.joints.size();
  std::vector<Eigen::Matrix4d> own(n, Eigen::Matrix4d::Identity());
  std::vector<bool> turns(n, false);
  for (const auto& [name, deg] : p.rotations_deg) {
    const int j = s.jointIndex(name);
    if (j < 0) {
      std::string known;
      for (const auto& k : s.joints) known += (known.empty() ? "" : ", ") + k;
      throw InputError(where + "pose names an unknown joint \"" + name + "\" (joints: " + known + ")");
    }
    if (deg == Vec3::Zero()) continue;
    Eigen::Matrix4d r = Eigen::Matrix4d::Identity();
    r.block<3, 3>(0, 0) = eulerXYZ(deg);
    const Eigen::Matrix4d& t = s.bind[std::size_t(j)];
    own[std::size_t(j)] = own[std::size_t(j)] * (t * r * t.inverse());
    turns[std::size_t(j)] = true;
  }
  std::vector<Eigen::Matrix4d> d(n, Eigen::Matrix4d::Identity());
  std::vector<int> state(n, 0);  // 0 unvisited, 1 done
  std::vector<bool> moved(n, false);
  std::function<void(std::size_t)> resolve = [&](std::size_t j) {
    if (state[j]) return;
    const int parent = s.jointIndex(jointParent(s.joints[j]));
    if (parent >= 0) {
      resolve(std::size_t(parent));
      if (moved[std::size_t(parent)]) d[j] = d[std::size_t(parent)], moved[j] = true;
    }
    if (turns[j]) d[j] = moved[j] ? Eigen::Matrix4d(d[j] * own[j]) : own[j], moved[j] = true;
    state[j] = 1;
  };
  for (std::size_t j = 0; j < n; ++j) resolve(j);
  return d;
}

TriangleMesh posedMesh(const SkinnedMesh& s, const Pose& p, std::vector<std::string>* movedOut, const std::string& where) {
  const std::vector<Eigen::Matrix4d> d = jointDeltas(s, p, where);
  std::vector<bool> moved(d.size());
  for (std::size_t j = 0; j < d.size(); ++j) moved[j] = !d[j].isIdentity(0.0);
  if (movedOut) {
    movedOut->clear();
    for (std::size_t j = 0; j < d.size(); ++j)
      if (moved[j]) movedOut->push_back(s.joints[j]);
  }
  TriangleMesh out = s.rest;
  for (std::size_t v = 0; v < out.vertices.size(); ++v) {
    bool any = false;
    for (std::uint32_t k = s.weightStart[v]; k < s.weightStart[v + 1]; ++k) any = any || moved[s.weightJoint[k]];
    if (!any) continue;
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    Eigen::Matrix3d lin = Eigen::Matrix3d::Zero();
    double wsum = 0;
    const Eigen::Vector4d h(out.vertices[v].x(), out.vertices[v].y(), out.vertices[v].z(), 1.0);
    for (std::uint32_t k = s.weightStart[v]; k < s.weightStart[v + 1]; ++k) {
      const double w = s.weightValue[k];
      acc += w * (d[s.weightJoint[k]] * h);
      lin += w * d[s.weightJoint[k]].block<3, 3>(0, 0);
      wsum += w;
    }
    out.vertices[v] = acc.head<3>() / wsum;
    if (!out.normals.empty()) out.normals[v] = (lin * out.normals[v]).normalized();
  }
  return out;
}

}  // namespace glint::scenes
