#pragma once
// Move-only RAII wrappers for Embree 3 (STYLE.md: "Embree's C handles live in move-only RAII
// types; the device's error callback records, the wrapper throws after the call returns").
//
// Geometry: triangle meshes (glint::scenes::TriangleMesh, metres) and analytic spheres (a
// user geometry). Queries take and return double precision: Embree finds the primitive in
// float, then the hit distance and point are recomputed in double on the exact primitive
// (the sphere's exact normal; the triangle's plane), so analytic tests hold to ~1e-12.
#include <embree3/rtcore.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "glint/optics/vec.h"
#include "glint/raytrace/transport.h"
#include "glint/scenes/mesh.h"

namespace glint::raytrace {

class Device {
public:
  Device();
  ~Device();
  Device(Device&& o) noexcept;
  Device& operator=(Device&& o) noexcept;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  RTCDevice get() const { return m_device; }
  // Throws std::runtime_error naming `what` if the error callback recorded an error since the
  // last check.
  void check(const char* what) const;

private:
  static void onError(void* user, RTCError code, const char* message);
  RTCDevice m_device = nullptr;
  std::unique_ptr<std::string> m_error;  // stable address for the callback
};

struct Hit {
  double t;
  Vec3 point;
  Vec3 normal;   // unit geometric normal as wound (not flipped towards the ray)
  unsigned geomID, primID;
};

// One Embree query of the transport, as it was made (for the replay benchmark).
struct RecordedQuery {
  RTCRay ray;
  bool occlusion;  // rtcOccluded1; otherwise rtcIntersect1
  bool hit;        // what the transport's query returned
};

class Scene {
public:
  explicit Scene(const Device& device);
  ~Scene();
  Scene(Scene&& o) noexcept;
  Scene& operator=(Scene&& o) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // A triangle mesh (its vertices and triangles; normals and parts are not read), shared
  // with the scene: hits are refined on it in double precision, Embree gets a float copy of
  // the vertices and reads the triangles' indices in place. Returns the geometry id.
  unsigned addMesh(std::shared_ptr<const scenes::TriangleMesh> mesh);
  unsigned addMesh(scenes::TriangleMesh mesh) { return addMesh(std::make_shared<const scenes::TriangleMesh>(std::move(mesh))); }
  // The same for a mesh the caller keeps alive for as long as this scene (not copied).
  unsigned addMeshRef(const scenes::TriangleMesh& mesh) { return addMesh(std::shared_ptr<const scenes::TriangleMesh>(std::shared_ptr<const void>(), &mesh)); }
  unsigned addSphere(const Vec3& centre, double radius);
  // An instance of a committed `prototype` (triangle meshes only) moved by `translation`:
  // the prototype's acceleration structure is built once and shared by every position.
  // \warning the prototype must outlive this scene.
  unsigned addInstance(const Scene& prototype, const Vec3& translation);
  // Builds the BVH. At kCompactTriangles triangles or more, with Embree's compact layout
  // (RTC_SCENE_FLAG_COMPACT) and medium build quality (no spatial splits), so that a mesh
  // costs at most ~150 bytes per triangle: on a 1.3 M-triangle icosphere 0.70 of the peak
  // memory of the high-quality build, a quarter of its build time, and 1.25x its tracing time
  // (bench/mesh_memory.sh; docs/physics.md, "Instancing and mesh memory"). Below, high quality.
  void commit();
  static constexpr std::size_t kCompactTriangles = InstancingCost::kCompactTriangles;

  std::optional<Hit> intersect(const Vec3& origin, const Vec3& dir, double tmin, double tmax) const;
  // Analytic sphere geomID alone, in double precision and without Embree (for a scene that
  // holds nothing else): the smallest t in (tmin, tmax), the point put exactly on the sphere,
  // its outward normal, primID 0. intersect() reports the same hit, except where Embree's
  // float copy of the ray classifies a grazing ray differently (within float rounding of the
  // tangent). recordQueries logs it as the rtcIntersect1 query it stands for.
  std::optional<Hit> intersectSphere(unsigned geomID, const Vec3& origin, const Vec3& dir, double tmin, double tmax) const;
  bool occluded(const Vec3& origin, const Vec3& dir, double tmin, double tmax) const;

  // Raw single-ray query (for the bare-throughput benchmark): true on a hit.
  bool intersectRaw(RTCRayHit& rh) const;
  // Benchmarks: every later intersect and occluded call appends its ray to `log` (nullptr
  // stops). Only for a scene queried by one thread.
  void recordQueries(std::vector<RecordedQuery>* log) const { m_log = log; }
  // The logged queries again, through bare rtcIntersect1 / rtcOccluded1 in order, on this
  // scene with each analytic sphere as Embree's own sphere primitive
  // (RTC_GEOMETRY_TYPE_SPHERE_POINT, float) instead of glint's double-precision user geometry,
  // so that the replay is Embree's work alone. Returns how many hit; `mismatches`: how many did
  // not do what they did when recorded (0 for a faithful replay; a float sphere may class a
  // ray within float rounding of its tangent differently); `seconds`: the loop's time, the
  // least of `repeats` loops over the same copy (its build excluded).
  std::size_t replay(const std::vector<RecordedQuery>& log, std::size_t& mismatches, double& seconds, int repeats = 1) const;

  struct SphereData {
    Vec3 centre;
    double radius;
  };
  bool isSphere(unsigned geomID) const;
  const SphereData& sphere(unsigned geomID) const;

private:
  // A new committed scene holding this one's meshes and instances, and its spheres as
  // RTC_GEOMETRY_TYPE_SPHERE_POINT, under the same geometry ids (the caller releases it).
  RTCScene nativeCopy() const;
  const Device* m_device;
  RTCScene m_scene = nullptr;
  std::vector<std::shared_ptr<const scenes::TriangleMesh>> m_meshes;  // by mesh index
  std::size_t m_triangles = 0;                       // in m_meshes
  std::vector<std::unique_ptr<SphereData>> m_spheres;
  std::vector<int> m_kind;                           // per geomID: mesh index >= 0, sphere -(index+1)
  struct Instance {
    const Scene* prototype;
    Vec3 translation;
  };
  std::vector<Instance> m_instances;                 // by instance geomID (sparse)
  std::vector<int> m_instanceOf;                     // per geomID: index into m_instances, or -1
  mutable std::vector<RecordedQuery>* m_log = nullptr;
};

}  // namespace glint::raytrace
