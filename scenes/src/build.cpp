#include "glint/scenes/build.h"

#include <algorithm>

#include <Eigen/Geometry>
#include <cmath>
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

TriangleMesh builtinShapeMesh(ShapeKind kind, double radius, int sphereLevel) {
  switch (kind) {
    case ShapeKind::Sphere: return icosphere(radius, sphereLevel);
    case ShapeKind::Disc: return discMesh(radius);
    case ShapeKind::TrapezoidalIcositetrahedron: return polyhedronMesh(Polyhedron::TrapezoidalIcositetrahedron, radius);
    case ShapeKind::PentagonalIcositetrahedron: return polyhedronMesh(Polyhedron::PentagonalIcositetrahedron, radius);
    case ShapeKind::Mesh: break;
  }
  GLINT_CHECK(false, "builtinShapeMesh(mesh)");
  return {};
}

ObjectGeometry buildObject(const SceneDesc& scene, int sphereLevel) {
  const ObjectDesc& o = scene.object;
  ObjectGeometry g;
  g.shape = o.shape;
  g.radius_m = o.radius_m;
  g.rotation = rotationFromIntrinsicXYZ(o.rotation_deg);
  if (o.shape == ShapeKind::Mesh) {
    MeshLoadReport rep;
    g.mesh = loadMesh(o.meshPath, o.meshWhere, &rep);
    const double s = o.meshUnit_m * o.scale;
    for (auto& v : g.mesh.vertices) v *= s;
    // Lengths glint can represent meaningfully: every vertex within 1e6 m (as scene lengths).
    double far = 0;
    for (const auto& v : g.mesh.vertices) far = std::max(far, v.cwiseAbs().maxCoeff());
    if (!(far <= 1e6))
      throw InputError(o.meshWhere + ": mesh \"" + o.meshPath + "\" is out of range (a vertex " + std::to_string(far) +
                       " m from its origin after mesh_units and scale; lengths must be within 1e6 m)");
    if (rep.droppedDegenerate > 0) {
      g.warnings.push_back(o.meshWhere + ": dropped " + std::to_string(rep.droppedDegenerate) +
                           " degenerate (zero-area) triangles of \"" + o.meshPath + "\"");
    }
    if (rep.droppedNonTriangles > 0) {
      g.warnings.push_back(o.meshWhere + ": ignored " + std::to_string(rep.droppedNonTriangles) +
                           " points/lines of \"" + o.meshPath + "\"");
    }
  } else {
    g.mesh = builtinShapeMesh(o.shape, o.radius_m, sphereLevel);
  }
  const double area = g.mesh.area();
  if (!(area > 0) || !std::isfinite(area)) {
    throw InputError((o.shape == ShapeKind::Mesh ? o.meshWhere : scene.path + ": object") +
                     ": the object's surface area is " + std::to_string(area) +
                     " m^2 after mesh_units and scale: out of range");
  }
  switch (o.anchor) {
    case Anchor::Centroid: g.anchorLocal_m = g.mesh.surfaceCentroid(); break;
    case Anchor::Origin: g.anchorLocal_m = Vec3::Zero(); break;
    case Anchor::BBoxCenter: g.anchorLocal_m = 0.5 * (g.mesh.bboxMin() + g.mesh.bboxMax()); break;
  }
  // Analytic shapes are centred by construction: snap the anchor to the exact centre.
  if (o.shape != ShapeKind::Mesh) g.anchorLocal_m = Vec3::Zero();
  for (auto& v : g.mesh.vertices) v -= g.anchorLocal_m;
  return g;
}

TriangleMesh ObjectGeometry::placed(const Vec3& position) const {
  TriangleMesh m = mesh;
  for (auto& v : m.vertices) v = position + rotation * v;
  for (auto& n : m.normals) n = rotation * n;
  return m;
}

std::vector<PlaneCut> planeCuts(const SceneDesc& scene, const ObjectGeometry& geometry) {
  const PlaneRect rect = sensorPlaneRect(scene);
  const Vec3 n = rect.normal;
  // The object's lowest point below its reference point, along n (placement is
  // position + R v: the height of a placed point is (position - origin).n + (R v).n).
  double low = 0;
  if (geometry.shape == ShapeKind::Sphere) {
    low = -geometry.radius_m;
  } else {
    low = std::numeric_limits<double>::infinity();
    for (const Vec3& v : geometry.mesh.vertices) low = std::min(low, (geometry.rotation * v).dot(n));
    if (!std::isfinite(low)) return {};
  }
  std::vector<PlaneCut> out;
  std::vector<const PositionSet*> seen;
  const std::pair<const char*, const PositionSet*> sweeps[] = {
      {"positions", &scene.positions}, {"gap", &scene.gapSweep()}, {"calibration", &scene.calibrationSweep()}};
  for (const auto& [name, ps] : sweeps) {
    if (std::find(seen.begin(), seen.end(), ps) != seen.end()) continue;
    seen.push_back(ps);
    PlaneCut c;
    c.sweep = name;
    double deepest = 0;
    for (std::size_t i = 0; i < ps->size(); ++i) {
      const Vec3 p = ps->at(i);
      const double h = (p - rect.origin).dot(n) + low;
      if (h >= -1e-9) continue;
      ++c.count;
      if (-h > deepest) deepest = -h, c.index = i, c.position = p;
    }
    c.depth_m = deepest;
    if (c.count) out.push_back(c);
  }
  return out;
}

}  // namespace glint::scenes
