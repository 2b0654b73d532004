#include "embree.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace glint::raytrace {

Device::Device() : m_error(std::make_unique<std::string>()) {
  m_device = rtcNewDevice(nullptr);
  if (!m_device) throw std::runtime_error("Embree: cannot create a device (" + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceErrorFunction(m_device, &Device::onError, m_error.get());
}

Device::~Device() {
  if (m_device) rtcReleaseDevice(m_device);
}

Device::Device(Device&& o) noexcept : m_device(o.m_device), m_error(std::move(o.m_error)) { o.m_device = nullptr; }

Device& Device::operator=(Device&& o) noexcept {
  if (this != &o) {
    if (m_device) rtcReleaseDevice(m_device);
    m_device = o.m_device;
    m_error = std::move(o.m_error);
    o.m_device = nullptr;
  }
  return *this;
}

void Device::onError(void* user, RTCError code, const char* message) {
  auto* s = static_cast<std::string*>(user);
  if (s->empty()) *s = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

void Device::check(const char* what) const {
  if (m_error && !m_error->empty()) {
    const std::string msg = std::string(what) + ": " + *m_error;
    m_error->clear();
    throw std::runtime_error(msg);
  }
}

namespace {

// Ray-sphere in double: the smallest t in (tmin, tmax), or NaN.
double sphereHit(const Vec3& c, double r, const Vec3& o, const Vec3& d, double tmin, double tmax) {
  const Vec3 oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r, a = d.squaredNorm();
  const double disc = b * b - a * cc;
  if (disc < 0) return std::nan("");
  const double sq = std::sqrt(disc);
  // Numerically stable pair of roots.
  const double q = -(b + std::copysign(sq, b));
  double t0 = q / a, t1 = cc / q;
  if (t0 > t1) std::swap(t0, t1);
  if (t0 > tmin && t0 < tmax) return t0;
  if (t1 > tmin && t1 < tmax) return t1;
  return std::nan("");
}

// The hit at distance t of ray (o, d) on sphere s: its point put exactly on the sphere, and the
// outward normal.
void onSphere(Hit& h, const Scene::SphereData& s, const Vec3& o, const Vec3& d, double t) {
  h.t = t;
  h.normal = (o + t * d - s.centre).normalized();
  h.point = s.centre + s.radius * h.normal;
}

void sphereBounds(const RTCBoundsFunctionArguments* args) {
  const auto* s = static_cast<const Scene::SphereData*>(args->geometryUserPtr);
  const float pad = static_cast<float>(s->radius * 1e-6);
  args->bounds_o->lower_x = float(s->centre.x() - s->radius) - pad;
  args->bounds_o->lower_y = float(s->centre.y() - s->radius) - pad;
  args->bounds_o->lower_z = float(s->centre.z() - s->radius) - pad;
  args->bounds_o->upper_x = float(s->centre.x() + s->radius) + pad;
  args->bounds_o->upper_y = float(s->centre.y() + s->radius) + pad;
  args->bounds_o->upper_z = float(s->centre.z() + s->radius) + pad;
}

void sphereIntersect(const RTCIntersectFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* s = static_cast<const Scene::SphereData*>(args->geometryUserPtr);
  RTCRayHit* rh = reinterpret_cast<RTCRayHit*>(args->rayhit);
  const Vec3 o(rh->ray.org_x, rh->ray.org_y, rh->ray.org_z), d(rh->ray.dir_x, rh->ray.dir_y, rh->ray.dir_z);
  const double t = sphereHit(s->centre, s->radius, o, d, rh->ray.tnear, rh->ray.tfar);
  if (!std::isfinite(t)) return;
  const Vec3 n = (o + t * d - s->centre) / s->radius;
  rh->ray.tfar = float(t);
  rh->hit.Ng_x = float(n.x());
  rh->hit.Ng_y = float(n.y());
  rh->hit.Ng_z = float(n.z());
  rh->hit.u = rh->hit.v = 0;
  rh->hit.primID = args->primID;
  rh->hit.geomID = args->geomID;
  rh->hit.instID[0] = args->context->instID[0];
}

void sphereOccluded(const RTCOccludedFunctionNArguments* args) {
  if (!args->valid[0]) return;
  const auto* s = static_cast<const Scene::SphereData*>(args->geometryUserPtr);
  RTCRay* ray = reinterpret_cast<RTCRay*>(args->ray);
  const Vec3 o(ray->org_x, ray->org_y, ray->org_z), d(ray->dir_x, ray->dir_y, ray->dir_z);
  if (std::isfinite(sphereHit(s->centre, s->radius, o, d, ray->tnear, ray->tfar))) ray->tfar = -std::numeric_limits<float>::infinity();
}

// The hit distance, point and geometric normal recomputed in double on triangle h.primID of
// mesh m (moved by `offset`): the intersection with the triangle's plane (Embree's float t
// when the ray is parallel to it).
void refineOnTriangle(Hit& h, const scenes::TriangleMesh& m, const Vec3& offset, const Vec3& o, const Vec3& d,
                      float embreeT) {
  const auto& tri = m.triangles[h.primID];
  const Vec3 a = m.vertices[tri[0]] + offset, b = m.vertices[tri[1]] + offset, c = m.vertices[tri[2]] + offset;
  const Vec3 n = (b - a).cross(c - a).normalized();
  const double den = n.dot(d);
  const double t = std::abs(den) > 0 ? n.dot(a - o) / den : double(embreeT);
  h.t = std::isfinite(t) ? t : double(embreeT);
  h.point = o + h.t * d;
  h.normal = n;
}

RTCRay makeRay(const Vec3& o, const Vec3& d, double tmin, double tmax) {
  RTCRay r{};
  r.org_x = float(o.x());
  r.org_y = float(o.y());
  r.org_z = float(o.z());
  r.dir_x = float(d.x());
  r.dir_y = float(d.y());
  r.dir_z = float(d.z());
  r.tnear = float(tmin);
  r.tfar = std::isfinite(tmax) ? float(tmax) : std::numeric_limits<float>::infinity();
  r.mask = 0xffffffffu;
  r.flags = 0;
  r.time = 0;
  return r;
}

}  // namespace

Scene::Scene(const Device& device) : m_device(&device) {
  m_scene = rtcNewScene(device.get());
  device.check("rtcNewScene");
  rtcSetSceneBuildQuality(m_scene, RTC_BUILD_QUALITY_HIGH);
}

Scene::~Scene() {
  if (m_scene) rtcReleaseScene(m_scene);
}

Scene::Scene(Scene&& o) noexcept
    : m_device(o.m_device), m_scene(o.m_scene), m_meshes(std::move(o.m_meshes)), m_triangles(o.m_triangles), m_spheres(std::move(o.m_spheres)),
      m_kind(std::move(o.m_kind)), m_instances(std::move(o.m_instances)), m_instanceOf(std::move(o.m_instanceOf)), m_log(o.m_log) {
  o.m_scene = nullptr;
}

Scene& Scene::operator=(Scene&& o) noexcept {
  if (this != &o) {
    if (m_scene) rtcReleaseScene(m_scene);
    m_device = o.m_device;
    m_scene = o.m_scene;
    m_meshes = std::move(o.m_meshes);
    m_triangles = o.m_triangles;
    m_spheres = std::move(o.m_spheres);
    m_kind = std::move(o.m_kind);
    m_instances = std::move(o.m_instances);
    m_instanceOf = std::move(o.m_instanceOf);
    m_log = o.m_log;
    o.m_scene = nullptr;
  }
  return *this;
}

unsigned Scene::addMesh(std::shared_ptr<const scenes::TriangleMesh> mesh) {
  RTCGeometry g = rtcNewGeometry(m_device->get(), RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh->vertices.size()));
  static_assert(sizeof(std::array<std::uint32_t, 3>) == 3 * sizeof(unsigned), "triangles are packed index triples");
  rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh->triangles.data(), 0, 3 * sizeof(unsigned),
                             mesh->triangles.size());
  m_device->check("rtcSetGeometryBuffer");
  for (std::size_t i = 0; i < mesh->vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + std::size_t(k)] = float(mesh->vertices[i][k]);
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(m_scene, g);
  rtcReleaseGeometry(g);
  m_device->check("rtcAttachGeometry");
  if (m_kind.size() <= id) m_kind.resize(id + 1, 0);
  m_kind[id] = int(m_meshes.size());
  m_triangles += mesh->triangles.size();
  m_meshes.push_back(std::move(mesh));
  return id;
}

unsigned Scene::addSphere(const Vec3& centre, double radius) {
  m_spheres.push_back(std::make_unique<SphereData>(SphereData{centre, radius}));
  RTCGeometry g = rtcNewGeometry(m_device->get(), RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, 1);
  rtcSetGeometryUserData(g, m_spheres.back().get());
  rtcSetGeometryBoundsFunction(g, &sphereBounds, nullptr);
  rtcSetGeometryIntersectFunction(g, &sphereIntersect);
  rtcSetGeometryOccludedFunction(g, &sphereOccluded);
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(m_scene, g);
  rtcReleaseGeometry(g);
  m_device->check("rtcAttachGeometry(sphere)");
  if (m_kind.size() <= id) m_kind.resize(id + 1, 0);
  m_kind[id] = -int(m_spheres.size());
  return id;
}

unsigned Scene::addInstance(const Scene& prototype, const Vec3& t) {
  RTCGeometry g = rtcNewGeometry(m_device->get(), RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(g, prototype.m_scene);
  const float xfm[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, float(t.x()), float(t.y()), float(t.z())};
  rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(m_scene, g);
  rtcReleaseGeometry(g);
  m_device->check("rtcAttachGeometry(instance)");
  if (m_kind.size() <= id) m_kind.resize(id + 1, 0);
  if (m_instanceOf.size() <= id) m_instanceOf.resize(id + 1, -1);
  m_instanceOf[id] = int(m_instances.size());
  m_instances.push_back({&prototype, t});
  return id;
}

void Scene::commit() {
  if (m_triangles >= kCompactTriangles) {
    rtcSetSceneFlags(m_scene, rtcGetSceneFlags(m_scene) | RTC_SCENE_FLAG_COMPACT);
    rtcSetSceneBuildQuality(m_scene, RTC_BUILD_QUALITY_MEDIUM);
  }
  rtcCommitScene(m_scene);
  m_device->check("rtcCommitScene");
}

bool Scene::isSphere(unsigned geomID) const { return m_kind[geomID] < 0; }
const Scene::SphereData& Scene::sphere(unsigned geomID) const { return *m_spheres[std::size_t(-m_kind[geomID] - 1)]; }

bool Scene::intersectRaw(RTCRayHit& rh) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(m_scene, &ctx, &rh);
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

std::optional<Hit> Scene::intersect(const Vec3& o, const Vec3& d, double tmin, double tmax) const {
  RTCRayHit rh{};
  rh.ray = makeRay(o, d, tmin, tmax);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  if (m_log) m_log->push_back({rh.ray, false, false});
  if (!intersectRaw(rh)) return std::nullopt;
  if (m_log) m_log->back().hit = true;
  Hit h;
  h.geomID = rh.hit.geomID;
  h.primID = rh.hit.primID;
  const unsigned inst = rh.hit.instID[0];
  if (inst != RTC_INVALID_GEOMETRY_ID && inst < m_instanceOf.size() && m_instanceOf[inst] >= 0) {
    // A hit in an instance: refine on the prototype's triangle, moved by the translation.
    const Instance& in = m_instances[std::size_t(m_instanceOf[inst])];
    const scenes::TriangleMesh& m = *in.prototype->m_meshes[std::size_t(in.prototype->m_kind[h.geomID])];
    refineOnTriangle(h, m, in.translation, o, d, rh.ray.tfar);
    h.geomID = inst;  // report the instance as the hit geometry of this scene
    return h;
  }
  if (isSphere(h.geomID)) {
    const SphereData& s = sphere(h.geomID);
    // Recompute in double; accept a float-boundary miss by falling back to Embree's t.
    double t = sphereHit(s.centre, s.radius, o, d, tmin * 0.5, std::isfinite(tmax) ? tmax * (1 + 1e-6) : tmax);
    if (!std::isfinite(t)) t = rh.ray.tfar;
    onSphere(h, s, o, d, t);
  } else {
    refineOnTriangle(h, *m_meshes[std::size_t(m_kind[h.geomID])], Vec3::Zero(), o, d, rh.ray.tfar);
  }
  return h;
}

std::optional<Hit> Scene::intersectSphere(unsigned geomID, const Vec3& o, const Vec3& d, double tmin, double tmax) const {
  const SphereData& s = sphere(geomID);
  const double t = sphereHit(s.centre, s.radius, o, d, tmin, tmax);
  if (m_log) m_log->push_back({makeRay(o, d, tmin, tmax), false, std::isfinite(t)});
  if (!std::isfinite(t)) return std::nullopt;
  Hit h;
  h.geomID = geomID;
  h.primID = 0;
  onSphere(h, s, o, d, t);
  return h;
}

RTCScene Scene::nativeCopy() const {
  std::unique_ptr<RTCSceneTy, void (*)(RTCScene)> owned(rtcNewScene(m_device->get()), &rtcReleaseScene);
  m_device->check("rtcNewScene(replay)");
  const RTCScene copy = owned.get();
  rtcSetSceneFlags(copy, rtcGetSceneFlags(m_scene));
  rtcSetSceneBuildQuality(copy, m_triangles >= kCompactTriangles ? RTC_BUILD_QUALITY_MEDIUM : RTC_BUILD_QUALITY_HIGH);
  for (unsigned id = 0; id < m_kind.size(); ++id) {
    if (!isSphere(id)) {
      rtcAttachGeometryByID(copy, rtcGetGeometry(m_scene, id), id);
      continue;
    }
    const SphereData& s = sphere(id);
    RTCGeometry g = rtcNewGeometry(m_device->get(), RTC_GEOMETRY_TYPE_SPHERE_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
    m_device->check("rtcSetNewGeometryBuffer(sphere point)");
    v[0] = float(s.centre.x());
    v[1] = float(s.centre.y());
    v[2] = float(s.centre.z());
    v[3] = float(s.radius);
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(copy, g, id);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(copy);
  m_device->check("rtcCommitScene(replay)");
  return owned.release();
}

std::size_t Scene::replay(const std::vector<RecordedQuery>& log, std::size_t& mismatches, double& seconds, int repeats) const {
  // Spheres as Embree's own primitive, so that every replayed query is Embree's work alone.
  const std::unique_ptr<RTCSceneTy, void (*)(RTCScene)> copy(m_spheres.empty() ? nullptr : nativeCopy(), &rtcReleaseScene);
  const RTCScene target = copy ? copy.get() : m_scene;
  std::size_t hits = 0;
  seconds = std::numeric_limits<double>::infinity();
  for (int rep = 0; rep < std::max(1, repeats); ++rep) {
    hits = 0;
    mismatches = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const RecordedQuery& q : log) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      if (q.occlusion) {
        RTCRay r = q.ray;
        rtcOccluded1(target, &ctx, &r);
        hits += r.tfar < 0;
        mismatches += (r.tfar < 0) != q.hit;
      } else {
        RTCRayHit rh{};
        rh.ray = q.ray;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(target, &ctx, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        mismatches += (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) != q.hit;
      }
    }
    seconds = std::min(seconds, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return hits;
}

bool Scene::occluded(const Vec3& o, const Vec3& d, double tmin, double tmax) const {
  RTCRay r = makeRay(o, d, tmin, tmax);
  if (m_log) m_log->push_back({r, true, false});
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(m_scene, &ctx, &r);
  if (m_log) m_log->back().hit = r.tfar < 0;
  return r.tfar < 0;
}

}  // namespace glint::raytrace
