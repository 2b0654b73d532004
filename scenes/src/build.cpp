#include "glint/scenes/build.h"
#include "glint/scenes/pose.h"

#include <algorithm>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>

#include "glint/optics/error.h"
#include "glint/scenes/mesh_io.h"
#include "glint/scenes/polyhedra.h"
#include "glint/scenes/shapes.h"

namespace glint::scenes {

Eigen::Matrix3d rotationFromIntrinsicXYZ(const Vec3& a) {
  using Eigen::AngleAxisd;
  return (AngleAxisd(degToRad(a.x()), Vec3::UnitX()) * AngleAxisd(degToRad(a.y()), Vec3::UnitY()) *
          AngleAxisd(degToRad(a.z()), Vec3::UnitZ()))
      .toRotationMatrix();
}

namespace {

// object.material_map applied: each part of the mesh file to its material; an unmapped part,
// or a map entry that names no part, is an input error listing the parts.
std::vector<std::uint32_t> partMaterials(const ObjectDesc& o, const TriangleMesh& mesh) {
  std::string parts;
  for (const auto& p : mesh.partNames) parts += (parts.empty() ? "\"" : ", \"") + p + "\"";
  std::vector<std::uint32_t> of(mesh.partNames.size());
  for (std::size_t k = 0; k < mesh.partNames.size(); ++k) {
    std::size_t m = 0;
    while (m < o.materialMap.size() && o.materialMap[m].first != mesh.partNames[k]) ++m;
    if (m == o.materialMap.size()) {
      throw InputError(o.materialMapWhere + ": the mesh part \"" + mesh.partNames[k] + "\" of \"" + o.meshPath +
                       "\" has no entry (the mesh's parts: " + parts + "; map each to a [materials.NAME] table)");
    }
    of[k] = std::uint32_t(m + 1);
  }
  for (const auto& [name, mat] : o.materialMap)
    if (std::find(mesh.partNames.begin(), mesh.partNames.end(), name) == mesh.partNames.end())
      throw InputError(o.materialMapWhere + ": \"" + name + "\" is not a part of the mesh \"" + o.meshPath + "\" (its parts: " + parts + ")");
  std::vector<std::uint32_t> t(mesh.triangles.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = of[mesh.part[i]];
  return t;
}

// The object's mesh in its pose: the named base pose, then the per-joint rotations.
TriangleMesh posedObjectMesh(const ObjectDesc& o, std::vector<std::string>& moved, MeshLoadReport& rep) {
  const SkinnedMesh skin = loadSkinnedMesh(o.meshPath, o.meshWhere, &rep);
  const auto base = namedPose(o.poseName, &skin);
  GLINT_CHECK(base, "pose " << o.poseName);
  Pose p = *base;
  if (!o.poseRotations_deg.empty()) p.name = "custom";
  for (const auto& r : o.poseRotations_deg) p.rotations_deg.push_back(r);
  return posedMesh(skin, p, &moved, o.poseWhere);
}

}  // namespace

ObjectGeometry buildObject(const SceneDesc& scene, int sphereLevel) {
  ObjectGeometry g = buildObject(scene.object, scene.path + ": object", sphereLevel);
  for (const FixedObjectDesc& f : scene.fixedObjects) {
    ObjectGeometry::Fixed x;
    x.index = g.fixed.size();
    x.geometry = std::make_shared<const ObjectGeometry>(buildObject(f.object, f.where, sphereLevel));
    x.position = f.object.position_m;
    x.mesh = x.geometry->placed(x.position);
    if (isAnalyticSphere(x.geometry->shape)) {
      x.boundCentre = x.position, x.boundRadius = x.geometry->radius_m();
    } else {
      x.boundCentre = 0.5 * (x.mesh.bboxMin() + x.mesh.bboxMax());
      for (const auto& v : x.mesh.vertices) x.boundRadius = std::max(x.boundRadius, (v - x.boundCentre).norm());
    }
    for (const auto& w : x.geometry->warnings) g.warnings.push_back(w);
    g.fixed.push_back(std::move(x));
  }
  return g;
}

ObjectGeometry buildObject(const ObjectDesc& o, const std::string& where, int sphereLevel) {
  ObjectGeometry g;
  g.shape = o.shape;
  g.rotation = rotationFromIntrinsicXYZ(o.rotation_deg);
  if (isMesh(o.shape)) {
    MeshLoadReport rep;
    g.mesh = o.posed() ? posedObjectMesh(o, g.poseMoved, rep) : loadMesh(o.meshPath, o.meshWhere, &rep);
    if (!o.materialMap.empty()) g.triangleMaterial = partMaterials(o, g.mesh);
    const double s = o.meshUnit_m * o.scale;
    for (auto& v : g.mesh.vertices) v *= s;
    // Lengths glint can represent meaningfully: every vertex within 1e6 m (as scene lengths).
    double far = 0;
    for (const auto& v : g.mesh.vertices) far = std::max(far, v.cwiseAbs().maxCoeff());
    if (!(far <= 1e6)) {
      char d[32];
      std::snprintf(d, sizeof d, "%.6g", far);
      throw InputError(o.meshWhere + ": mesh \"" + o.meshPath + "\" is out of range (a vertex " + d +
                       " m from its origin after mesh_units and scale; lengths must be within 1e6 m)");
    }
    if (rep.droppedDegenerate > 0) {
      g.warnings.push_back(o.meshWhere + ": dropped " + std::to_string(rep.droppedDegenerate) +
                           " degenerate (zero-area) triangles of \"" + o.meshPath + "\"");
    }
    if (rep.droppedNonTriangles > 0) {
      g.warnings.push_back(o.meshWhere + ": ignored " + std::to_string(rep.droppedNonTriangles) +
                           " points/lines of \"" + o.meshPath + "\"");
    }
  } else {
    g.mesh = tessellate(o.shape, sphereLevel);
  }
  const double area = g.mesh.area();
  if (!(area > 0) || !std::isfinite(area)) {
    throw InputError((isMesh(o.shape) ? o.meshWhere : where) +
                     ": the object's surface area is " + std::to_string(area) +
                     " m^2 after mesh_units and scale: out of range");
  }
  switch (o.anchor) {
    case Anchor::Centroid: g.anchorLocal_m = g.mesh.surfaceCentroid(); break;
    case Anchor::Origin: g.anchorLocal_m = Vec3::Zero(); break;
    case Anchor::BBoxCenter: g.anchorLocal_m = 0.5 * (g.mesh.bboxMin() + g.mesh.bboxMax()); break;
  }
  // Analytic shapes are centred by construction: snap the anchor to the exact centre.
  if (!isMesh(o.shape)) g.anchorLocal_m = Vec3::Zero();
  for (auto& v : g.mesh.vertices) v -= g.anchorLocal_m;
  return g;
}

TriangleMesh ObjectGeometry::placed(const Vec3& position) const {
  TriangleMesh m = mesh;
  for (auto& v : m.vertices) v = position + rotation * v;
  for (auto& n : m.normals) n = rotation * n;
  return m;
}

namespace {

constexpr double kCutTolerance = 1e-9;  // metres below the plane

// A list sweep: every position.
PlaneCut listCut(const PositionSet& ps, const Vec3& origin, const Vec3& n, double low) {
  PlaneCut c;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 p = ps.at(i);
    const double h = (p - origin).dot(n) + low;
    if (h >= -kCutTolerance) continue;
    ++c.count;
    if (-h > c.depth_m) c.depth_m = -h, c.index = i, c.position = p;
  }
  return c;
}

// A grid sweep without visiting its nodes: the height is affine in the node, so the deepest
// node is a corner (the lowest index among equally deep corners is the lowest among all the
// equally deep nodes: they form a sub-grid face), and along each x row the nodes below the
// plane are a run counted in closed form. O(ny nz) for an nx x ny x nz grid.
PlaneCut gridCut(const PositionSet& ps, const Vec3& origin, const Vec3& n, double low) {
  PlaneCut c;
  const auto& st = ps.gridSteps();
  const std::size_t nx = std::size_t(st[0]), ny = std::size_t(st[1]), nz = std::size_t(st[2]);
  auto height = [&](const Vec3& p) { return (p - origin).dot(n) + low; };
  for (int k = 0; k < 8; ++k) {
    const std::size_t i = ((k & 1) ? nx - 1 : 0) + nx * (((k & 2) ? ny - 1 : 0) + ny * ((k & 4) ? nz - 1 : 0));
    const Vec3 p = ps.at(i);
    const double h = height(p);
    if (h < -kCutTolerance && (-h > c.depth_m || (-h == c.depth_m && i < c.index))) c.depth_m = -h, c.index = i, c.position = p;
  }
  if (c.depth_m == 0) return c;
  const double dx = nx > 1 ? (ps.gridMax_m().x() - ps.gridMin_m().x()) / double(nx - 1) * n.x() : 0.0;
  for (std::size_t iz = 0; iz < nz; ++iz)
    for (std::size_t iy = 0; iy < ny; ++iy) {
      const double h0 = height(ps.at(nx * (iy + ny * iz)));  // the row's first node; node ix: h0 + ix dx
      const double t = (-kCutTolerance - h0);                 // below the plane: ix dx < t
      double k = 0;
      if (dx == 0) k = t > 0 ? double(nx) : 0.0;
      else if (dx > 0) k = std::ceil(t / dx);                      // ix < t / dx
      else k = double(nx) - (std::floor(t / dx) + 1);              // ix > t / dx
      c.count += std::size_t(std::clamp(k, 0.0, double(nx)));
    }
  return c;
}

}  // namespace

std::vector<PlaneCut> planeCuts(const SceneDesc& scene, const ObjectGeometry& geometry) {
  const PlaneRect rect = sensorPlaneRect(scene);
  const Vec3 n = rect.normal;
  // The object's lowest point below its reference point, along n (placement is
  // position + R v: the height of a placed point is (position - origin).n + (R v).n).
  const double low = -reachAlong(geometry.shape, geometry.mesh, geometry.rotation, -n);
  if (!std::isfinite(low)) return {};
  std::vector<PlaneCut> out;
  for (const auto& [name, ps] : scene.distinctSweeps()) {
    PlaneCut c = ps->isGrid() ? gridCut(*ps, rect.origin, n, low) : listCut(*ps, rect.origin, n, low);
    c.sweep = name;
    if (c.count) out.push_back(c);
  }
  return out;
}

}  // namespace glint::scenes
