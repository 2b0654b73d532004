#include "glint/raytrace/transport.h"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <memory>
#include <tuple>

#include "glint/optics/brdf.h"
#include "glint/optics/error.h"
#include "glint/optics/fresnel.h"
#include "glint/optics/rng.h"
#include "glint/optics/sobol.h"
#include "glint/optics/streams.h"
#include "glint/optics/sampling.h"
#include "embree.h"
#include "launch.h"
#include "placed.h"
#include "glint/raytrace/sweep.h"

namespace glint::raytrace {

using optics::Frame;
using optics::refractDirection;


MapGrid MapGrid::of(const scenes::SceneDesc& scene, int res) {
  const scenes::PlaneRect r = scenes::sensorPlaneRect(scene);
  MapGrid g;
  g.res = res;
  g.origin = r.origin, g.u = r.u, g.v = r.v, g.normal = r.normal, g.width = r.width, g.height = r.height;
  return g;
}

SlabPath slabPath(double a, double b, double tg, double D, double n) {
  SlabPath sp;
  const double h = a + b;
  auto Dof = [&](double th) {
    const double st = std::sin(th) / n;
    return h * std::tan(th) + tg * st / std::sqrt(1 - st * st);
  };
  if (D <= 1e-15 * (h + tg)) {
    sp.theta = 0;
    const double L = h + tg / n;  // the apparent distance along the normal
    sp.g = 1.0 / (L * L);
    return sp;
  }
  auto dDof = [&](double th) {
    const double c = std::cos(th), st = std::sin(th) / n, ctt = std::sqrt(1 - st * st);
    return h / (c * c) + tg * c / (n * ctt * ctt * ctt);
  };
  // Newton from the paraxial angle, kept inside a bisection bracket (D(theta) is increasing
  // and convex, so this converges in a few steps).
  double lo = 0, hi = 0.5 * kPi, th = std::atan2(D, h + tg / n);
  for (int it = 0; it < 100; ++it) {
    const double f = Dof(th) - D;
    (f < 0 ? lo : hi) = th;
    double next = th - f / dDof(th);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - th) <= 1e-15 * std::max(1.0, th)) {
      th = next;
      break;
    }
    th = next;
  }
  const double ct = std::cos(th);
  const double st = std::sin(th) / n, ctt = std::sqrt(1 - st * st);
  const double dD = h / (ct * ct) + tg * ct / (n * ctt * ctt * ctt);
  sp.theta = th;
  sp.g = std::sin(th) / (D * dD * ct);
  return sp;
}

struct Transport::Impl {
  const scenes::SceneDesc& desc;
  const scenes::ObjectGeometry& geom;
  TraceOptions opt;
  // The object's materials: [0] the object's, [k + 1] object.materialMap[k]; triangle t of a
  // mesh has brdfs[geom.triangleMaterial[t]] (brdfs[0] when that is empty).
  std::vector<optics::Brdf> brdfs;
  Device device;
  const optics::Brdf& objectBrdf(unsigned primID) const {
    return geom.triangleMaterial.empty() ? brdfs[0] : brdfs[geom.triangleMaterial[primID]];
  }
  bool mirrorTriangle(std::size_t t) const {
    return std::holds_alternative<optics::MirrorBrdf>(objectBrdf(unsigned(t)));
  }
  // Mesh objects: one prototype (rotated, anchor at the origin) instanced at every position.
  std::unique_ptr<Scene> prototype;
  double prototypeRadius = 0;
  std::unique_ptr<tbb::task_arena> arena;  // `threads` wide
  // Some part of the object is a mirror: its single-bounce glints are deterministic (image
  // sources), and the Monte Carlo leaves them out.
  bool anyMirror = false;
  // The fixed objects (geom.fixed): their materials as above, and whether any is a mirror.
  std::vector<std::vector<optics::Brdf>> fixedBrdfs = {};
  bool fixedMirror = false;
  double fixedExtent = 0;  // the largest |x| of a fixed object's point, m
  const optics::Brdf& fixedBrdf(std::size_t f, unsigned primID) const {
    const auto& tm = geom.fixed[f].geometry->triangleMaterial;
    return tm.empty() ? fixedBrdfs[f][0] : fixedBrdfs[f][tm[primID]];
  }
  // The bidirectional estimator: per element, its receiver's response as a source
  // (optics::responseAsSource), and the pdf of its draws for a unit world direction w.
  std::vector<optics::EmitterModel> responseSources = {};
  double responsePdf(std::size_t j, const Vec3& w) const {
    const scenes::SensorDesc& s = desc.sensors[j];
    const optics::EmitterModel& src = responseSources[j];
    return src.asymmetric() ? src.pdfDirectionLocal(Frame(s.normal).toLocal(w)) : src.pdfDirection(s.normal.dot(w));
  }
};

namespace {
std::vector<optics::Brdf> objectBrdfs(const scenes::ObjectDesc& o, const scenes::MaterialDesc& material) {
  std::vector<optics::Brdf> b{material.brdf()};
  for (const auto& [part, m] : o.materialMap) b.push_back(m.brdf());
  return b;
}
bool anyMirrorOf(const std::vector<std::uint32_t>& tm, const std::vector<optics::Brdf>& b) {
  auto isMirror = [](const optics::Brdf& x) { return std::holds_alternative<optics::MirrorBrdf>(x); };
  return tm.empty() ? isMirror(b[0]) : std::any_of(tm.begin(), tm.end(), [&](std::uint32_t m) { return isMirror(b[m]); });
}

// The sensors' centroid rounded to whole metres (Transport::m_origin).
Vec3 tracingOrigin(const scenes::SceneDesc& d) {
  Vec3 c = Vec3::Zero();
  for (const auto& s : d.sensors) c += s.position_m;
  if (!d.sensors.empty()) c /= double(d.sensors.size());
  return Vec3(std::round(c.x()), std::round(c.y()), std::round(c.z()));
}

std::shared_ptr<const scenes::SceneDesc> movedScene(const scenes::SceneDesc& d, const Vec3& o) {
  if (o.isZero()) return nullptr;
  auto m = std::make_shared<scenes::SceneDesc>(d);
  for (auto& s : m->sensors) s.position_m -= o;
  if (m->board) m->board->center_m -= o;
  if (m->cover) m->cover->center_m -= o;
  m->object.position_m -= o;
  for (auto& f : m->fixedObjects) f.object.position_m -= o;
  return m;
}

std::shared_ptr<const scenes::ObjectGeometry> movedGeometry(const scenes::ObjectGeometry& g, const Vec3& o) {
  if (o.isZero()) return nullptr;
  auto m = std::make_shared<scenes::ObjectGeometry>(g);  // the tracked object's mesh is in its own frame
  for (auto& f : m->fixed) {
    f.position -= o, f.boundCentre -= o;
    for (auto& v : f.mesh.vertices) v -= o;
  }
  return m;
}
}  // namespace

Transport::Transport(const scenes::SceneDesc& sceneDesc, const scenes::ObjectGeometry& sceneGeometry, TraceOptions options)
    : m_origin(tracingOrigin(sceneDesc)), m_desc(movedScene(sceneDesc, m_origin)), m_geom(movedGeometry(sceneGeometry, m_origin)),
      m_impl(std::make_unique<Impl>(Impl{m_desc ? *m_desc : sceneDesc, m_geom ? *m_geom : sceneGeometry, options,
                                         objectBrdfs(sceneDesc.object, sceneDesc.material), Device(), nullptr, 0.0,
                                         std::make_unique<tbb::task_arena>(options.threads > 0 ? options.threads
                                                                           : tbb::this_task_arena::max_concurrency())})) {
  const scenes::SceneDesc& desc = m_impl->desc;
  const scenes::ObjectGeometry& geometry = m_impl->geom;
  m_impl->anyMirror = anyMirrorOf(geometry.triangleMaterial, m_impl->brdfs);
  GLINT_CHECK(geometry.fixed.size() == desc.fixedObjects.size(), "the geometry's fixed objects are the scene's");
  for (const auto& f : geometry.fixed) {
    const scenes::FixedObjectDesc& fd = desc.fixedObjects[f.index];
    m_impl->fixedBrdfs.push_back(objectBrdfs(fd.object, fd.material));
    m_impl->fixedMirror = m_impl->fixedMirror || anyMirrorOf(f.geometry->triangleMaterial, m_impl->fixedBrdfs.back());
    for (const auto& v : f.mesh.vertices) m_impl->fixedExtent = std::max(m_impl->fixedExtent, v.norm());
    if (scenes::isAnalyticSphere(f.geometry->shape)) m_impl->fixedExtent = std::max(m_impl->fixedExtent, f.position.norm() + f.geometry->radius_m());
  }
  if (options.bidirectional) {
    const std::string why = scenes::bidirectionalObstacle(desc);
    GLINT_CHECK(why.empty() && !options.objectMaps, "the bidirectional estimator cannot trace this scene: " +
                                                        (why.empty() ? std::string("object maps are per emitter") : why));
    for (const auto& s : desc.sensors) m_impl->responseSources.push_back(optics::responseAsSource(s.receiver));
  }
  std::size_t emitters = 0;
  for (const auto& s : desc.sensors) emitters += s.emits();
  const bool instance = options.instancing == TraceOptions::Instancing::On ||
                        (options.instancing == TraceOptions::Instancing::Auto &&
                         instancingPays(geometry.mesh.triangles.size(), options.samples, emitters));
  if (!scenes::isAnalyticSphere(geometry.shape) && instance) {
    m_impl->prototype = std::make_unique<Scene>(m_impl->device);
    const auto local = tracedSurface(geometry, Vec3::Zero());
    for (const auto& v : local->vertices) m_impl->prototypeRadius = std::max(m_impl->prototypeRadius, v.norm());
    m_impl->prototype->addMesh(local);
    m_impl->prototype->commit();
  }
}

double studentFactor95(std::int64_t dof) {
  // t_(nu, 0.975): the table for nu <= 30, above it the expansion of Abramowitz and Stegun
  // 26.7.5 in 1/nu (error below 1e-5 at nu = 31).
  static constexpr double kT[31] = {0,     12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                    2.201, 2.179,  2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080,
                                    2.074, 2.069,  2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  constexpr double z = 1.959963984540054;
  if (dof < 1) return 1.0;
  if (dof <= 30) return kT[dof] / z;
  const double n = double(dof), z2 = z * z;
  const double t = z + z * (z2 + 1) / (4 * n) + z * ((5 * z2 + 16) * z2 + 3) / (96 * n * n) +
                   z * (((3 * z2 + 19) * z2 + 17) * z2 - 15) / (384 * n * n * n) +
                   z * ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) / (92160 * n * n * n * n);
  return t / z;
}

BatchPlan BatchPlan::of(const TraceOptions& o) {
  BatchPlan p;
  p.budget = std::max<std::int64_t>(1, o.samples);
  p.batchSize = std::max<std::int64_t>(1, o.batchSize);
  if (o.sampler == optics::SampleStream::Kind::Independent) return p;
  const std::int64_t per = std::clamp<std::int64_t>((p.budget + kMinBatches - 1) / kMinBatches, 1, p.batchSize);
  p.equal = true;
  p.count = (p.budget + per - 1) / per;
  p.base = p.budget / p.count, p.extra = p.budget % p.count;
  p.minBatchesToStop = std::min(kMinBatches, p.count);
  return p;
}

bool instancingPays(std::size_t triangles, std::int64_t samples, std::size_t emitters) {
  using C = InstancingCost;
  const double beta = triangles >= C::kCompactTriangles ? C::kCompactBuildSecondsPerTriangle : C::kBuildSecondsPerTriangle;
  return beta * double(triangles) >= C::kInstanceSecondsPerEmitterSample * double(samples) * double(emitters);
}

std::vector<PositionPowers> Transport::simulateBlock(std::size_t first, const std::vector<Vec3>& positions) const {
  std::vector<PositionPowers> out(positions.size());
  // Positions and, inside each, emitters in parallel in this transport's arena; every result
  // goes to its own slot, so the order of work does not matter.
  m_impl->arena->execute([&] {
    tbb::parallel_for(std::size_t(0), positions.size(),
                      [&](std::size_t i) { out[i] = simulateHere(first + i, positions[i] - m_origin); });
  });
  return out;
}

Transport::~Transport() = default;

ObjectCells ObjectCells::of(const scenes::ObjectGeometry& g, int nTheta, int nPhi) {
  ObjectCells c;
  c.sphere = scenes::isAnalyticSphere(g.shape);
  if (c.sphere) c.nTheta = nTheta, c.nPhi = nPhi, c.count = std::size_t(nTheta) * std::size_t(nPhi);
  else c.count = g.mesh.triangles.size();
  return c;
}

std::size_t ObjectCells::cellOf(const Vec3& d) const {
  const double r = d.norm();
  const double theta = std::acos(std::clamp(r > 0 ? d.z() / r : 1.0, -1.0, 1.0));
  double phi = std::atan2(d.y(), d.x());
  if (phi < 0) phi += 2 * kPi;
  const int i = std::min(nTheta - 1, int(theta / kPi * nTheta)), j = std::min(nPhi - 1, int(phi / (2 * kPi) * nPhi));
  return std::size_t(i) * std::size_t(nPhi) + std::size_t(j);
}

double ObjectCells::area(std::size_t cell, double r, const scenes::TriangleMesh& mesh) const {
  if (sphere) {
    const int i = int(cell / std::size_t(nPhi));
    return r * r * (std::cos(kPi * i / nTheta) - std::cos(kPi * (i + 1) / nTheta)) * 2 * kPi / nPhi;
  }
  const auto& t = mesh.triangles.at(cell);
  return 0.5 * (mesh.vertices[std::size_t(t[1])] - mesh.vertices[std::size_t(t[0])])
                   .cross(mesh.vertices[std::size_t(t[2])] - mesh.vertices[std::size_t(t[0])])
                   .norm();
}

namespace {

// Power of the connection from point x (outgoing direction towards y) into receiver j,
// excluding the source term: resp A cos^n(phi) / d^2.
double receiverFactor(const scenes::SensorDesc& s, const Vec3& x) {
  const Vec3 y = s.receiverPosition();
  const Vec3 v = x - y;
  const double d2 = v.squaredNorm();
  return s.receiver.responsivity_A_W() * s.receiver.area_m2() * s.receiverResponse(v / std::sqrt(d2)) / d2;
}

// Russian roulette with survival 1/2: a survivor's weight doubles. The budget books the killed
// flux, and the survivor's gain negatively, as absorbed (zero in expectation).
bool survivesRoulette(optics::SampleStream& rng, double& beta, double& absorbed) {
  if (rng.uniform() >= 0.5) {
    absorbed += beta;
    return false;
  }
  absorbed -= beta;
  beta *= 2.0;
  return true;
}

double emitterIntensity(const scenes::SensorDesc& s, const Vec3& dirFromEmitter) {
  return s.emitterIntensity(dirFromEmitter);
}

// The glint of a mirror sphere (centre c, radius R) for emitter `em` at e seen from y: the
// normal irradiance E_n of the astigmatic ray tube (transport.h), 0 when there is none; the
// glint point in *g.
double glintIrradiance(const Vec3& c, double R, const scenes::SensorDesc& em, const Vec3& e, const Vec3& y, double rho,
                       Vec3* gOut) {
  const auto g = sphereGlintPoint(c, R, e, y);
  if (!g) return 0.0;
  const double d1 = (*g - e).norm(), d2 = (y - *g).norm();
  const double cosi = std::clamp(((*g - c) / R).dot((e - *g) / d1), 0.0, 1.0);
  const double I0 = emitterIntensity(em, (*g - e) / d1);
  if (!(I0 > 0) || !(cosi > 0)) return 0.0;
  const double dt = 1.0 / (1.0 / d1 + 2.0 / (R * cosi));
  const double ds = 1.0 / (1.0 / d1 + 2.0 * cosi / R);
  if (gOut) *gOut = *g;
  return rho * I0 / (d1 * d1) * dt * ds / ((dt + d2) * (ds + d2));
}

// The point g of triangle ABC's plane (unit normal nrm) lies in the triangle, edges inclusive.
bool insideTriangle(const Vec3& A, const Vec3& B, const Vec3& C, const Vec3& nrm, const Vec3& g) {
  const Vec3 n0 = (B - A).cross(g - A), n1 = (C - B).cross(g - B), n2 = (A - C).cross(g - C);
  return n0.dot(nrm) >= 0 && n1.dot(nrm) >= 0 && n2.dot(nrm) >= 0;
}

// Both legs of a reflection at g (from e, to y) are unoccluded; they end on the reflector, so
// they stop eps short of it (Embree is float).
bool clearPath(const Scene& scene, const Vec3& e, const Vec3& g, const Vec3& y, double eps, std::int64_t& nrays) {
  const double d1 = (g - e).norm(), d2 = (y - g).norm();
  nrays += 2;
  return !scene.occluded(e, (g - e) / d1, eps, d1 - eps) && !scene.occluded(y, (g - y) / d2, eps, d2 - eps);
}

// The image source of emitter point e in the plane (a, nrm) seen from y: the reflection point
// g on the plane and the factor 1 / |y - e'|^2 relative to 1 / |y - g|^2 (transport.h).
std::optional<std::pair<Vec3, double>> imagePoint(const Vec3& e, const Vec3& y, const Vec3& a, const Vec3& nrm) {
  const double he = (e - a).dot(nrm), hy = (y - a).dot(nrm);
  if (he <= 0 || hy <= 0) return std::nullopt;
  const Vec3 ei = e - 2 * he * nrm;
  const Vec3 g = ei + ((a - ei).dot(nrm) / (y - ei).dot(nrm)) * (y - ei);
  return std::pair{g, (y - g).squaredNorm() / (y - ei).squaredNorm()};
}

// The deterministic terms of one (position, emitter), per receiver: a NaN or an infinity is
// dropped and counted (EnergyBudget::nonFinite), never summed. `poison` (fault injection,
// TraceOptions::faultNonFiniteTerms) replaces every term by NaN before the check.
struct Terms {
  std::vector<double> v;
  std::int64_t dropped = 0;
  bool poison = false;
  Terms(std::size_t n, bool poison) : v(n, 0.0), poison(poison) {}
  void add(std::size_t j, double x) {
    if (poison) x = std::nan("");
    if (std::isfinite(x)) v[j] += x;
    else ++dropped;
  }
  double operator[](std::size_t j) const { return v[j]; }
};

// The single-bounce glints of the fixed objects' mirror parts, added to det: an analytic
// sphere by its glint point and astigmatic ray tube, every mirror triangle of a mesh by its
// image source; both legs shadow-tested against the whole scene.
void fixedMirrorGlints(const scenes::ObjectGeometry& geom, const std::vector<std::vector<optics::Brdf>>& brdfs, const Placed& pl,
                       const std::vector<scenes::SensorDesc>& sensors, std::size_t k, const std::vector<std::size_t>& rx,
                       double eps, Terms& det, std::int64_t& nrays) {
  const scenes::SensorDesc& em = sensors[k];
  const Vec3 e = em.emitterPosition();
  for (std::size_t f = 0; f < geom.fixed.size(); ++f) {
    const auto& fx = geom.fixed[f];
    const auto& tm = fx.geometry->triangleMaterial;
    auto brdfOf = [&](std::size_t t) -> const optics::Brdf& { return tm.empty() ? brdfs[f][0] : brdfs[f][tm[t]]; };
    for (const std::size_t j : rx) {
      const auto& rs = sensors[j];
      const Vec3 y = rs.receiverPosition();
      if (scenes::isAnalyticSphere(fx.geometry->shape)) {
        if (!std::holds_alternative<optics::MirrorBrdf>(brdfs[f][0])) continue;
        Vec3 g;
        const double En = glintIrradiance(fx.position, fx.geometry->radius_m(), em, e, y, optics::reflectance(brdfs[f][0]), &g);
        if (En > 0 && clearPath(pl.scene, e, g, y, eps, nrays))
          det.add(j, rs.receiver.responsivity_A_W() * rs.receiver.area_m2() * En * rs.receiverResponse((g - y).normalized()));
        continue;
      }
      const auto& m = fx.mesh;
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        if (!std::holds_alternative<optics::MirrorBrdf>(brdfOf(t))) continue;
        const Vec3 &A = m.vertices[m.triangles[t][0]], &B = m.vertices[m.triangles[t][1]], &C = m.vertices[m.triangles[t][2]];
        const Vec3 nrm = (B - A).cross(C - A).normalized();
        // A disc reflects on its front (its wound normal) only; the other shapes on both sides.
        for (const double side : {1.0, -1.0}) {
          if (side < 0 && scenes::isOneSided(fx.geometry->shape)) break;
          const auto ip = imagePoint(e, y, A, side * nrm);
          if (!ip) continue;
          const Vec3& g = ip->first;
          if (!insideTriangle(A, B, C, nrm, g)) continue;
          const double I0 = emitterIntensity(em, (g - e).normalized());
          const double fr = receiverFactor(rs, g) * ip->second;
          if (I0 > 0 && fr > 0 && clearPath(pl.scene, e, g, y, eps, nrays)) det.add(j, optics::reflectance(brdfOf(t)) * I0 * fr);
        }
      }
    }
  }
}

}  // namespace

PositionPowers Transport::simulate(std::size_t positionIndex, const Vec3& position) const {
  PositionPowers out;
  m_impl->arena->execute([&] { out = simulateHere(positionIndex, position - m_origin); });
  return out;
}

namespace {

// The inputs one traced position shares between its emitters' runs.
struct PositionInputs {
  const Transport::Impl& I;
  const Placed& pl;
  const std::vector<std::size_t>& rx;  // the elements with a receiver
  std::size_t positionIndex = 0, n = 0;
  optics::Brdf boardBrdf;
  bool mirror = false;   // some part of the tracked object is a mirror
  double rho = 0;        // analytic shapes: the one material's reflectance
  double eps = 0;        // ray offsets off surfaces
  MapGrid grid;
  int res = 0;
  ObjectCells cells;
  double pixelArea = 1;
  // Pixel centre (i, j) on the sensor plane.
  Vec3 pixelCentre(int i, int j) const {
    return grid.origin + (j + 0.5) / res * grid.width * grid.u + (i + 0.5) / res * grid.height * grid.v;
  }
};

// The surface a ray met: its BRDF, whether only its front reflects (the board and discs: their
// backs absorb), and its normal as wound (the board's: its plane's).
struct SurfaceAt {
  const optics::Brdf& bsdf;
  bool oneSided, onBoard;
  int fixed;  // Placed::fixedAt: the fixed object's index, -1 when it is not one
  Vec3 nrm;
};
SurfaceAt surfaceAt(const PositionInputs& P, const Hit& hit) {
  const Placed& pl = P.pl;
  const bool onBoard = pl.hasBoard && hit.geomID == pl.boardID;
  const int fx = pl.fixedAt(hit.geomID);
  const optics::Brdf& bsdf = onBoard ? P.boardBrdf : fx >= 0 ? P.I.fixedBrdf(std::size_t(fx), hit.primID) : P.I.objectBrdf(hit.primID);
  const bool oneSided = onBoard || (fx >= 0 ? scenes::isOneSided(P.I.geom.fixed[std::size_t(fx)].geometry->shape) : pl.disc);
  return {bsdf, oneSided, onBoard, fx, onBoard ? pl.boardNormal : hit.normal};
}

// A surface vertex of a path as the bidirectional estimator's weights need it: the point (off
// the surface, as traced), the normal on the path's side, the BRDF.
struct PathVertex {
  Vec3 x, nrm;
  const optics::Brdf* bsdf;
};

// The BRDF pdf (solid angle) at v of drawing the direction towards `to` when the path arrived
// from `from`.
double bsdfPdf(const PathVertex& v, const Vec3& from, const Vec3& to) {
  const Vec3 wo = (to - v.x).normalized();
  if (std::holds_alternative<optics::LambertBrdf>(*v.bsdf)) {  // cos(theta_o) / pi, optics/brdf.h
    const double ci = v.nrm.dot(from - v.x), co = v.nrm.dot(wo);
    return ci > 0 && co > 0 ? co * kInvPi : 0.0;
  }
  const Frame f(v.nrm);
  return optics::pdf(*v.bsdf, f.toLocal((from - v.x).normalized()), f.toLocal(wo));
}

// The balance-heuristic weights (transport.h, bidirectional) of the three strategies that make
// the path e, at(0)..at(m - 1), y (emitter k's point e, the vertices from the emitter on, y on
// receiver j's aperture): the emitter's next-event connection, its BRDF-sampled ray hitting the
// aperture, the receiver's connection to the emitter. Each density is taken per unit area of
// e, x_1..x_m and y; the factors every strategy shares (1 / A_e, 1 / A_j, the interior edges'
// 1 / d^2, the roulette) are left out. All 0 when no strategy makes the path.
struct Strategies {
  double nee = 0, hit = 0, rev = 0;
};
template <class At>
Strategies strategies(const PositionInputs& P, std::size_t k, const Vec3& e, At&& at, std::size_t m, std::size_t j, const Vec3& y) {
  const scenes::SensorDesc& rs = P.I.desc.sensors[j];
  const PathVertex& x1 = at(0);
  const PathVertex& xm = at(m - 1);
  Vec3 d0 = x1.x - e, dy = xm.x - y;
  const double l0 = d0.squaredNorm(), ly = dy.squaredNorm();
  d0 /= std::sqrt(l0), dy /= std::sqrt(ly);
  const double cosY = rs.normal.dot(dy);
  if (!(cosY > 0)) return {};
  const double ownE = P.I.desc.sensors[k].emitterPdf(d0), ownR = P.I.responsePdf(j, dy);
  double pe = launchPdf(P.pl, e, d0, ownE) * std::max(0.0, -d0.dot(x1.nrm)) / l0;  // x_1 from e
  double pr = launchPdf(P.pl, y, dy, ownR) * std::max(0.0, -dy.dot(xm.nrm)) / ly;  // x_m from y
  for (std::size_t i = 0; i + 1 < m; ++i) {
    const PathVertex& a = at(i);
    const PathVertex& c = at(i + 1);
    const Vec3 ac = (c.x - a.x).normalized();
    pe *= bsdfPdf(a, i == 0 ? e : at(i - 1).x, c.x) * std::max(0.0, -ac.dot(c.nrm));
    pr *= bsdfPdf(c, i + 2 < m ? at(i + 2).x : y, a.x) * std::max(0.0, ac.dot(a.nrm));
  }
  const double pL = ly / (rs.receiver.area_m2() * cosY);  // the connection's solid-angle density at x_m
  const double hit = pe * bsdfPdf(xm, m >= 2 ? at(m - 2).x : e, y) / pL;
  if (P.I.opt.receiverSideOnly) return {0.0, 0.0, pr > 0 ? 1.0 : 0.0};
  const double total = pe + hit + pr;
  if (!(total > 0) || !std::isfinite(total)) return {};
  return {pe / total, hit / total, pr / total};
}

// The Monte Carlo sums of one run (an emitter's paths over its receivers, or a receiver's over
// its emitters), index by index, and over its batches (BatchPlan), batch b drawing from the
// stream (seed, position, stream, batchBase + b).
struct BatchSums {
  std::vector<double> sum, sum2;
  std::vector<double> batchMean, batchM2;  // over the batches: the mean of the batch means, their squared deviations
  std::int64_t N = 0;                      // samples drawn so far
  std::int64_t batches = 0;
  explicit BatchSums(std::size_t n) : sum(n, 0.0), sum2(n, 0.0), batchMean(n, 0.0), batchM2(n, 0.0) {}
  // The standard error of index j's mean: of the samples (Independent), or of the batch means
  // (Sobol: the batches are independent randomisations).
  double stderrOf(std::size_t j, optics::SampleStream::Kind kind) const;
  // Runs `one(draws)` for the samples of batch after batch until the budget is spent or every
  // index of `idx` with a positive mean has a standard error at or below targetRelError times
  // (mean + floor(j)); one(draws) adds the sample's contributions into sum/sum2, and each
  // batch's mean is booked into batchMean/batchM2.
  template <class One, class Floor>
  void run(const TraceOptions& opt, std::uint64_t position, std::uint64_t stream, std::uint64_t batchBase,
           const std::vector<std::size_t>& idx, Floor&& floor, One&& one);
};

// One (position, emitter): the estimators in turn (transport.h), each adding to `det` (the
// deterministic terms) or to `mc.sum`/`mc.sum2` (per-sample Monte Carlo contributions), then the
// pair powers, the maps and the energy budget of the emitter's row of `out`.
class EmitterRun {
public:
  EmitterRun(const PositionInputs& P, std::size_t k, PositionPowers& out)
      : P(P), I(P.I), pl(P.pl), sensors(P.I.desc.sensors), em(sensors[k]), k(k), e0(em.emitterPosition()), emFrame(em.normal),
        out(out), mc(P.n), det(P.n, P.I.opt.faultNonFiniteTerms) {}
  // Every estimator the scene needs; `rays` gets the Embree queries made.
  void run(EnergyBudget& budget, std::int64_t& rays);

private:
  void directLink();
  void coverCrosstalk();
  void mirrorMap();
  // The tracked mirror's deterministic terms; false when they are the whole answer (the pair
  // powers are then written), true when the Monte Carlo still has paths to trace.
  bool mirrorTerms();
  bool sphereGlint();
  void facetImageSources();
  // BatchSums::run on the emitter's streams, the deterministic terms as the floor.
  template <class One>
  void runBatches(One&& one) {
    mc.run(I.opt, P.positionIndex, k, optics::streams::kTransportBatchBase, P.rx, [&](std::size_t j) { return det[j]; }, one);
    out.samplesUsed[k] = mc.N;
  }
  void monteCarlo(EnergyBudget& budget);
  void writePairs();

  friend class PathSampler;
  const PositionInputs& P;
  const Transport::Impl& I;
  const Placed& pl;
  const std::vector<scenes::SensorDesc>& sensors;
  const scenes::SensorDesc& em;
  const std::size_t k;
  const Vec3 e0;
  const Frame emFrame;
  PositionPowers& out;
  double stderrOf(std::size_t j) const { return mc.stderrOf(j, I.opt.sampler); }
  BatchSums mc;
  Terms det;
  std::int64_t nrays = 0;  // a local counter, stored once at the end
};

void EmitterRun::run(EnergyBudget& budget, std::int64_t& rays) {
  directLink();
  coverCrosstalk();
  // The fixed mirrors' single-bounce glints (deterministic; under a window on the apertures).
  if (I.fixedMirror && !pl.hasCover) fixedMirrorGlints(I.geom, I.fixedBrdfs, pl, sensors, k, P.rx, P.eps, det, nrays);
  if (P.res > 0 && P.mirror && !pl.hasCover) mirrorMap();
  // Under a window a mirror's paths bend: they are all counted on the apertures instead.
  if (!(P.mirror && !pl.hasCover) || mirrorTerms()) monteCarlo(budget);
  if (det.dropped > 0) {
    budget.nonFinite.resize(std::max(budget.nonFinite.size(), P.n), 0);
    budget.nonFinite[k] += det.dropped;
  }
  rays = nrays;
}

void EmitterRun::directLink() {
  for (const std::size_t j : P.rx) {
    const Vec3 y = sensors[j].receiverPosition();
    const Vec3 v = y - e0;
    const double d = v.norm();
    if (d <= 0) continue;
    const double I0 = emitterIntensity(em, v / d);
    if (I0 <= 0) continue;
    const double f = receiverFactor(sensors[j], e0);
    if (f <= 0) continue;
    ++nrays;
    if (pl.scene.occluded(e0, v / d, P.eps, d - P.eps)) continue;
    det.add(j, I0 * f);
  }
}

// The cover's crosstalk: the emitter's light reflected back by the window's bottom face (an
// image source with the Fresnel reflectance) and by its top face from inside, with up to
// three internal round trips (plane-parallel slab paths, slabPath).
void EmitterRun::coverCrosstalk() {
  if (!pl.hasCover) return;
  const double nc = pl.coverIndex;
  const double he = (pl.coverBottom - e0).dot(pl.coverN);
  for (const std::size_t j : P.rx) {
    if (!(he > 0)) break;
    const Vec3 y = sensors[j].receiverPosition();
    const double hy = (pl.coverBottom - y).dot(pl.coverN);
    if (hy <= 0) continue;
    const Vec3 ei = e0 + 2 * he * pl.coverN;
    const Vec3 g = ei + (he / (he + hy)) * (y - ei);
    const double d1 = (g - e0).norm();
    if (pl.insideCover(g)) {
      const double R = optics::fresnelDielectric(he / d1, 1.0, nc);
      const double I0 = emitterIntensity(em, (g - e0) / d1);
      const double f = receiverFactor(sensors[j], g) * (y - g).squaredNorm() / (y - ei).squaredNorm();
      det.add(j, R * I0 * f);
    }
    Vec3 Dv = (y - e0) - (y - e0).dot(pl.coverN) * pl.coverN;
    const double D = Dv.norm();
    const Vec3 Dh = D > 0 ? Vec3(Dv / D) : pl.coverU;
    for (int trip = 0; trip < 3; ++trip) {
      const SlabPath sp = slabPath(he, hy, 2.0 * (trip + 1) * pl.coverT, D, nc);
      const double ct = std::cos(sp.theta), st = std::sin(sp.theta);
      const Vec3 w0 = ct * pl.coverN + st * Dh;
      if (!pl.insideCover(e0 + (he / ct) * w0)) continue;
      const double R = optics::fresnelDielectric(ct, 1.0, nc);
      const double T = (1 - R) * (1 - R) * std::pow(R, 2 * trip + 1);
      const double I0 = emitterIntensity(em, w0);
      const auto& rs = sensors[j];
      det.add(j, I0 * T * sp.g * rs.receiver.responsivity_A_W() * rs.receiver.area_m2() * rs.receiverResponse(ct * pl.coverN - st * Dh));
    }
  }
}

// Deterministic reflected irradiance of the tracked mirror on the plane: E = E_n cos(incidence).
void EmitterRun::mirrorMap() {
  const int res = P.res;
  const MapGrid& grid = P.grid;
  std::vector<double>& map = out.maps[k];
  for (int i = 0; i < res; ++i)
    for (int j = 0; j < res; ++j) {
      const Vec3 y = P.pixelCentre(i, j);
      double E = 0;
      if (pl.analyticSphere) {
        Vec3 g;
        const double En = glintIrradiance(pl.centre, pl.radius, em, e0, y, P.rho, &g);
        if (En > 0 && (!pl.hasFixed() || clearPath(pl.scene, e0, g, y, P.eps, nrays)))
          E = En * std::max(0.0, grid.normal.dot((g - y).normalized()));
      } else if (pl.disc) {
        const double he = (e0 - pl.discCentre).dot(pl.discNormal), hy = (y - pl.discCentre).dot(pl.discNormal);
        if (he > 0 && hy > 0) {
          const Vec3 ei = e0 - 2 * he * pl.discNormal;
          const double sp = (pl.discCentre - ei).dot(pl.discNormal) / (y - ei).dot(pl.discNormal);
          const Vec3 g = ei + sp * (y - ei);
          if ((g - pl.discCentre).norm() <= pl.discRadius && (!pl.hasFixed() || clearPath(pl.scene, e0, g, y, P.eps, nrays))) {
            const double L = (y - ei).norm();
            E = P.rho * emitterIntensity(em, (g - e0).normalized()) / (L * L) * std::max(0.0, grid.normal.dot((ei - y) / L));
          }
        }
      }
      map[std::size_t(i * res + j)] = E;
    }
}

bool EmitterRun::mirrorTerms() {
  if (pl.analyticSphere) return sphereGlint();
  facetImageSources();
  // Convex shapes (disc, polyhedra) have no two-bounce chains; meshes may.
  if (!pl.others() && !scenes::isMesh(I.geom.shape)) {
    for (const std::size_t j : P.rx) out.pairs[k * P.n + j].power = det[j];
    return false;
  }
  return true;
}

// The mirror sphere's glint; an emitter disc is averaged over sampled points (with a board or
// fixed objects the Monte Carlo needs the samples, and the glint uses the emitter's centre).
bool EmitterRun::sphereGlint() {
  const bool disc = em.emitter.radius_m() > 0;
  auto glintSample = [&](const Vec3& e, bool accumulate) {
    for (const std::size_t j : P.rx) {
      const Vec3 y = sensors[j].receiverPosition();
      Vec3 g;
      double c = 0;
      const double En = glintIrradiance(pl.centre, pl.radius, em, e, y, P.rho, &g);
      // Fixed objects may shadow either leg (nothing else can: the board is below).
      if (En > 0 && pl.hasFixed() && !clearPath(pl.scene, e, g, y, P.eps, nrays)) continue;
      if (En > 0) {
        c = sensors[j].receiver.responsivity_A_W() * sensors[j].receiver.area_m2() * En * sensors[j].receiverResponse((g - y).normalized());
      }
      if (accumulate) {
        if (!std::isfinite(c)) ++det.dropped, c = 0;
        mc.sum[j] += c;
        mc.sum2[j] += c * c;
      } else {
        det.add(j, c);
      }
    }
  };
  if (disc && !pl.others()) {
    runBatches([&](optics::SampleStream& rng) {
      const Vec2 q = em.emitter.samplePoint(rng.uniform(), rng.uniform());
      glintSample(e0 + emFrame.toWorld(Vec3(q.x(), q.y(), 0)), true);
    });
  } else {
    glintSample(e0, false);
  }
  if (pl.others()) return true;
  for (const std::size_t j : P.rx) {
    PairPower& pp = out.pairs[k * P.n + j];
    if (disc) {
      pp.power = det[j] + mc.sum[j] / double(mc.N);
      pp.stderr_W = stderrOf(j);
    } else {
      pp.power = det[j];
    }
  }
  return false;
}

// Planar mirror facets: image sources (the disc analytic; meshes per mirror triangle).
void EmitterRun::facetImageSources() {
  for (const std::size_t j : P.rx) {
    const Vec3 y = sensors[j].receiverPosition();
    auto facet = [&](const Vec3& nrm, const Vec3& a, double rhoF, const auto& inside) {
      const double he = (e0 - a).dot(nrm), hy = (y - a).dot(nrm);
      if (he <= 0 || hy <= 0) return;
      const Vec3 ei = e0 - 2 * he * nrm;
      const double s = (a - ei).dot(nrm) / (y - ei).dot(nrm);
      const Vec3 g = ei + s * (y - ei);
      if (!inside(g)) return;
      const double d1 = (g - e0).norm();
      const double I0 = emitterIntensity(em, (g - e0) / d1);
      if (I0 <= 0) return;
      const double f = receiverFactor(sensors[j], g) * (y - g).squaredNorm() / (y - ei).squaredNorm();
      if (f <= 0) return;
      if ((!pl.disc || pl.hasFixed()) && !clearPath(pl.scene, e0, g, y, P.eps, nrays)) return;
      det.add(j, rhoF * I0 * f);
    };
    if (pl.disc) {
      facet(pl.discNormal, pl.discCentre, P.rho, [&](const Vec3& g) { return (g - pl.discCentre).norm() <= pl.discRadius; });
      continue;
    }
    const auto& m = *pl.mesh;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      if (!I.mirrorTriangle(t)) continue;  // the mesh's other parts: in the Monte Carlo
      const Vec3 &A = m.vertices[m.triangles[t][0]], &B = m.vertices[m.triangles[t][1]], &C = m.vertices[m.triangles[t][2]];
      const Vec3 nrm = (B - A).cross(C - A).normalized();
      facet(nrm, A, optics::reflectance(I.objectBrdf(unsigned(t))), [&](const Vec3& g) { return insideTriangle(A, B, C, nrm, g); });
    }
  }
}

template <class One, class Floor>
void BatchSums::run(const TraceOptions& opt, std::uint64_t position, std::uint64_t stream, std::uint64_t batchBase,
                    const std::vector<std::size_t>& idx, Floor&& floor, One&& one) {
  const BatchPlan plan = BatchPlan::of(opt);
  std::vector<double> start(sum.size(), 0.0);
  for (std::uint64_t b = 0; N < plan.budget; ++b) {
    optics::Rng rng(opt.seed, position, stream, batchBase + b);
    optics::SampleStream draws(rng, opt.sampler);
    const std::int64_t m = plan.size(b, N);
    for (const std::size_t j : idx) start[j] = sum[j];
    for (std::int64_t s = 0; s < m; ++s) {
      draws.startSample(std::uint32_t(s));
      one(draws);
    }
    N += m;
    ++batches;
    for (const std::size_t j : idx) {  // Welford's update: no cancellation when the means agree closely
      const double mb = (sum[j] - start[j]) / double(m), delta = mb - batchMean[j];
      batchMean[j] += delta / double(batches);
      batchM2[j] += delta * (mb - batchMean[j]);
    }
    if (opt.targetRelError > 0 && N > 1 && batches >= plan.minBatchesToStop) {
      bool reached = true;
      for (const std::size_t j : idx) {
        if (!reached) break;
        const double mean = sum[j] / double(N);
        if (mean > 0 && stderrOf(j, opt.sampler) > opt.targetRelError * (mean + floor(j))) reached = false;
      }
      if (reached) break;
    }
  }
}

double BatchSums::stderrOf(std::size_t j, optics::SampleStream::Kind kind) const {
  if (kind == optics::SampleStream::Kind::Independent) {
    const double mean = sum[j] / double(N), var = std::max(0.0, sum2[j] / double(N) - mean * mean);
    return N > 1 ? std::sqrt(var / double(N - 1)) : 0.0;
  }
  if (batches < 2) return 0.0;
  const double K = double(batches);
  return std::sqrt(std::max(0.0, batchM2[j]) / (K - 1) / K) * studentFactor95(batches - 1);
}

// The Monte Carlo of one (position, emitter): paths from the emitter, traced with Embree, with
// next-event connections at every diffuse vertex (multiple importance sampling against the
// BRDF-sampled rays that hit an aperture), specular chains counted on the apertures, the
// sensor-plane map splats, the window's faces as Fresnel vertices, and the object map and
// energy budget bookkeeping (transport.h).
class PathSampler {
public:
  explicit PathSampler(EmitterRun& r)
      : R(r), P(r.P), I(r.I), pl(r.pl), sensors(r.sensors), em(r.em), eps(r.P.eps), contrib(r.P.n), cellSum(r.P.cells.count, 0.0),
        cellSum2(r.P.cells.count, 0.0), detSum(r.I.opt.objectMaps ? r.P.n * r.P.cells.count : 0, 0.0) {
    rxFrame.reserve(sensors.size());
    for (const auto& s : sensors) rxFrame.emplace_back(s.normal), rxRadius.push_back(s.receiver.radius_m());
    aims.resize(r.P.rx.size());
  }
  void sample(optics::SampleStream& rng);
  void finish(EnergyBudget& budget);

private:
  void launch(optics::SampleStream& rng);
  void apertureHits(const std::optional<Hit>& hit);
  void misApertureHits(const std::optional<Hit>& hit);
  void splat(const std::optional<Hit>& hit);
  // A window face: Fresnel reflection or refraction; false when the path ends (roulette).
  bool windowFace(const Hit& hit, int bounce, optics::SampleStream& rng);
  // A surface vertex: its connections and the next direction; false when the path ends.
  bool surface(const Hit& hit, int bounce, optics::SampleStream& rng);
  struct Vertex {
    Vec3 x, nrm;
    Frame f;
    Vec3 wi;
    const optics::Brdf& bsdf;
    bool clear;  // a ray from x into nrm's half-space hits nothing (Placed::loneConvex, hit from outside)
  };
  void connect(std::size_t j, const Vertex& v, optics::SampleStream& rng);
  bool throughCover(std::size_t j, const Vertex& v, double a, double b);
  void offCover(std::size_t j, const Vertex& v, double b);
  void straight(std::size_t j, const Vertex& v, optics::SampleStream& rng);
  // The straight connection in two steps: aim draws the aperture point and its direction,
  // land weighs it, tests the occlusion and adds it. straightAll does every receiver's aim
  // before any land: the same draws in the same order and the same arithmetic as straight()
  // for one receiver after the other, with the receivers' square roots and divisions free
  // to overlap.
  struct Aim {
    Vec3 yd, wo;
    double d = 0;
  };
  Aim aim(std::size_t j, const Vertex& v, optics::SampleStream& rng) const;
  void land(std::size_t j, const Vertex& v, const Aim& a);
  void straightAll(const Vertex& v, optics::SampleStream& rng);
  // v when finite; otherwise the sample is marked and false.
  bool finite(double v) {
    if (std::isfinite(v)) return true;
    bad = true;
    return false;
  }
  void addContrib(std::size_t j, double v, long cell) {
    if (!finite(v)) return;
    contrib[j] += v;
    if (cell >= 0 && !detSum.empty()) detSum[j * P.cells.count + std::size_t(cell)] += v;
  }

  EmitterRun& R;
  const PositionInputs& P;
  const Transport::Impl& I;
  const Placed& pl;
  const std::vector<scenes::SensorDesc>& sensors;
  const scenes::SensorDesc& em;
  const double eps;
  const bool lone = pl.loneConvex();  // the analytic sphere alone: rays meet it without Embree
  const LaunchCone coneFromE0 = launchCone(pl, R.e0);  // a point emitter's, the same for every sample
  std::vector<TowardsCone> towards;  // launchTowards' buffer
  std::vector<Frame> rxFrame;    // per element: the frame of its normal (its aperture disc's plane)
  std::vector<double> rxRadius;  // and its aperture's radius
  std::vector<Aim> aims;         // straightAll's, one per receiver
  // Over the samples.
  std::vector<double> contrib;
  double coneFlux = 0, absorbed = 0, escaped = 0, detected = 0;
  std::int64_t drawn = 0, nonFinite = 0;  // samples, and those that met a non-finite value
  bool bad = false;                       // the current sample did
  // The object map: the flux arriving at each cell in this sample (cells touched), and the
  // sums over the samples; where the detected light last reflected, per receiver and cell.
  std::vector<std::pair<std::size_t, double>> arrivals;
  std::vector<double> cellSum, cellSum2;
  double objAbsorbed = 0, objReflected = 0;
  std::vector<double> detSum;
  // The current path.
  long prevCell = -1, curCell = -1;  // the object cells of the previous and the current vertex (-1: not the object)
  Vec3 o = Vec3::Zero(), w = Vec3::UnitZ();
  double beta = 0;
  bool hadDiffuse = false, lastSpecular = false;
  bool escapes = false;  // the current segment provably hits nothing (Vertex::clear): no query
  int specularCount = 0, specSinceDiffuse = 0;  // mirror vertices of the object or board
  double lastPdf = 0;  // BRDF pdf of the current segment when it left a diffuse vertex
  // The bidirectional estimator: the path's emitter point and vertices, for the weights.
  const bool bidir = I.opt.bidirectional;
  Vec3 eAt = Vec3::Zero();
  std::vector<PathVertex> verts;
  Strategies strategiesTo(std::size_t j, const Vec3& y) const {
    return strategies(P, R.k, eAt, [&](std::size_t i) -> const PathVertex& { return verts[i]; }, verts.size(), j, y);
  }
};

void PathSampler::launch(optics::SampleStream& rng) {
  const Vec3 e0 = R.e0;
  Vec3 e = e0;
  if (em.emitter.radius_m() > 0) {
    const Vec2 q = em.emitter.samplePoint(rng.uniform(), rng.uniform());
    e = e0 + R.emFrame.toWorld(Vec3(q.x(), q.y(), 0));
  }
  const double u1 = rng.uniform(), u2 = rng.uniform();
  if (pl.hasFixed()) std::tie(w, beta) = launchTowards(pl, em, R.emFrame, e, u1, u2, rng.uniform(), towards);
  else std::tie(w, beta) = launchAround(pl, em, R.emFrame, em.emitter.radius_m() > 0 ? launchCone(pl, e) : coneFromE0, u1, u2, rng);
  if (I.opt.faultNonFiniteEvery > 0 && drawn % I.opt.faultNonFiniteEvery == 0) beta = std::nan("");
  if (!finite(beta)) beta = 0;
  o = e;
  eAt = e;
  coneFlux += beta;
}

void PathSampler::sample(optics::SampleStream& rng) {
  std::fill(contrib.begin(), contrib.end(), 0.0);
  arrivals.clear();
  verts.clear();
  prevCell = -1, curCell = -1;
  launch(rng);
  hadDiffuse = false, lastSpecular = false, escapes = false;
  specularCount = 0, specSinceDiffuse = 0;
  lastPdf = 0;
  for (int bounce = 0; beta > 0; ++bounce) {
    std::optional<Hit> hit;
    if (!escapes) {
      ++R.nrays;
      const double tmin = bounce == 0 ? 0.0 : eps, tmax = std::numeric_limits<double>::infinity();
      hit = lone ? pl.scene.intersectSphere(0, o, w, tmin, tmax) : pl.scene.intersect(o, w, tmin, tmax);
    }
    apertureHits(hit);
    if (bounce > 0 && !lastSpecular && lastPdf > 0) misApertureHits(hit);
    if (P.res > 0 && bounce > 0 && (!P.mirror || hadDiffuse || pl.hasCover)) splat(hit);
    if (!hit) {
      escaped += beta;
      break;
    }
    if (pl.hasCover && (hit->geomID == pl.coverBottomID || hit->geomID == pl.coverTopID)) {
      if (!windowFace(*hit, bounce, rng) || !finite(beta)) break;
      continue;
    }
    if (!surface(*hit, bounce, rng) || !finite(beta)) break;
  }
  ++drawn;
  if (bad) ++nonFinite, bad = false;
  for (const std::size_t j : P.rx) {
    R.mc.sum[j] += contrib[j];
    R.mc.sum2[j] += contrib[j] * contrib[j];
    detected += contrib[j] / sensors[j].receiver.responsivity_A_W();
  }
  // A path can arrive at one cell more than once: the sample's value per cell first.
  std::sort(arrivals.begin(), arrivals.end());
  for (std::size_t a = 0; a < arrivals.size();) {
    double v = 0;
    const std::size_t c = arrivals[a].first;
    for (; a < arrivals.size() && arrivals[a].first == c; ++a) v += arrivals[a].second;
    cellSum[c] += v, cellSum2[c] += v * v;
  }
}

// Specular chains after a diffuse vertex reach the receivers only by hitting their apertures
// (discs of area A): P = resp * flux * cos^(n-1)(phi). (Purely specular one-bounce paths are
// the deterministic terms.) Window-only chains after a diffuse vertex are next-event
// connections (through or off the window), so a hit needs a mirror vertex since the last
// diffuse one.
void PathSampler::apertureHits(const std::optional<Hit>& hit) {
  if (!(lastSpecular && (hadDiffuse ? specSinceDiffuse >= 1 : specularCount >= ((P.mirror || I.fixedMirror) && pl.hasCover ? 1 : 2))))
    return;
  const double tmax = hit ? hit->t : std::numeric_limits<double>::infinity();
  for (const std::size_t j : P.rx) {
    const auto& rs = sensors[j];
    const Vec3 y = rs.receiverPosition();
    const double den = rs.normal.dot(w);
    if (den >= 0) continue;  // arriving from behind
    const double t = rs.normal.dot(y - o) / den;
    if (!(t > eps && t < tmax)) continue;
    if ((o + t * w - y).squaredNorm() > rs.receiver.area_m2() / kPi) continue;
    const double cosPhi = -den;
    addContrib(j, beta * rs.receiver.responsivity_A_W() * rs.receiverResponse(-w) / cosPhi, prevCell);
  }
}

// The BRDF-sampled ray from the diffuse vertex o hits an aperture before anything else: the
// MIS partner of the next-event connection, weight pB / (pB + pL).
void PathSampler::misApertureHits(const std::optional<Hit>& hit) {
  const double tmax = hit ? hit->t : std::numeric_limits<double>::infinity();
  for (const std::size_t j : P.rx) {
    const auto& rs = sensors[j];
    const double den = rs.normal.dot(w);
    if (den >= 0) continue;
    const double t = rs.normal.dot(rs.receiverPosition() - o) / den;
    if (!(t > eps && t < tmax)) continue;
    if ((o + t * w - rs.receiverPosition()).squaredNorm() > rs.receiver.area_m2() / kPi) continue;
    if (pl.hasCover && (o - pl.coverTop).dot(pl.coverN) > 0 && (pl.coverBottom - rs.receiverPosition()).dot(pl.coverN) > 0)
      continue;  // through the window: its connection has no MIS partner
    const double cosPhi = -den;
    const double pL = t * t / (rs.receiver.area_m2() * cosPhi);
    const double wB = bidir ? strategiesTo(j, o + t * w).hit : lastPdf / (lastPdf + pL);
    addContrib(j, wB * beta * rs.receiver.responsivity_A_W() * rs.receiverResponse(-w) / cosPhi, prevCell);
  }
}

// Reflected light crossing the sensor plane before it hits anything: splat it.
void PathSampler::splat(const std::optional<Hit>& hit) {
  const MapGrid& grid = P.grid;
  const double den = grid.normal.dot(w);
  if (den >= 0) return;
  const double t = grid.normal.dot(grid.origin - o) / den;
  if (!(t > 0 && (!hit || hit->t >= t - eps))) return;
  const Vec3 q = o + t * w - grid.origin;
  const double a = q.dot(grid.u) / grid.width, b = q.dot(grid.v) / grid.height;
  if (a >= 0 && a < 1 && b >= 0 && b < 1) {
    const std::size_t idx = std::size_t(int(b * P.res)) * std::size_t(P.res) + std::size_t(int(a * P.res));
    R.out.maps[R.k][idx] += beta;  // normalised by N and the pixel area in finish()
  }
}

// A window face: Fresnel reflection or refraction, chosen with probability R (weight 1).
bool PathSampler::windowFace(const Hit& hit, int bounce, optics::SampleStream& rng) {
  const Vec3 nf = hit.geomID == pl.coverTopID ? pl.coverN : Vec3(-pl.coverN);  // outward
  const bool entering = w.dot(nf) < 0;
  const double nI = entering ? 1.0 : pl.coverIndex, nT = entering ? pl.coverIndex : 1.0;
  const double Rf = optics::fresnelDielectric(w.dot(nf), nI, nT);
  const auto t = refractDirection(w, nf, nI, nT);
  if (!t || rng.uniform() < Rf) w = w - 2 * w.dot(nf) * nf;
  else w = t->normalized();
  o = hit.point + eps * (w.dot(nf) > 0 ? nf : Vec3(-nf));
  lastSpecular = true;
  // Window vertices get four bounces of grace before the roulette.
  return !(bounce + 1 >= I.opt.maxBounces + 4 && !survivesRoulette(rng, beta, absorbed));
}

bool PathSampler::surface(const Hit& hit, int bounce, optics::SampleStream& rng) {
  const SurfaceAt sa = surfaceAt(P, hit);
  const optics::Brdf& bsdf = sa.bsdf;
  const bool onObject = P.cells.count > 0 && !sa.onBoard && sa.fixed < 0;
  curCell = -1;
  if (onObject) {
    const std::size_t c = pl.analyticSphere ? P.cells.cellOf(hit.point - pl.centre) : std::size_t(hit.primID);
    arrivals.push_back({c, beta});
    curCell = long(c);
  }
  Vec3 nrm = sa.nrm;
  const bool fromOutside = nrm.dot(w) <= 0;
  if (!fromOutside) {
    if (sa.oneSided) {
      absorbed += beta;
      if (onObject) objAbsorbed += beta;
      return false;
    }
    nrm = -nrm;
  }
  const bool specular = optics::isDelta(bsdf);
  hadDiffuse = hadDiffuse || !specular;
  lastSpecular = specular;
  specularCount += specular;
  specSinceDiffuse = specular ? specSinceDiffuse + 1 : 0;
  const Frame f(nrm);
  const Vertex v{hit.point + eps * nrm, nrm, f, f.toLocal(-w), bsdf, fromOutside && lone};
  if (bidir) verts.push_back({v.x, nrm, &bsdf});
  if (!specular) {
    if (pl.hasCover)
      for (const std::size_t j : P.rx) connect(j, v, rng);
    else
      straightAll(v, rng);  // connect() without a window
  }
  const double v1 = rng.uniform(), v2 = rng.uniform();
  const auto smp = optics::sample(bsdf, v.wi, v1, v2);
  if (!smp) {
    absorbed += beta;
    if (onObject) objAbsorbed += beta;
    return false;
  }
  if (!finite(smp->weight)) return false;
  absorbed += beta * (1.0 - smp->weight);
  if (onObject) objAbsorbed += beta * (1.0 - smp->weight), objReflected += beta * smp->weight;
  beta *= smp->weight;
  w = f.toWorld(smp->wo);
  o = v.x;
  escapes = v.clear && smp->wo.z() > 0;
  prevCell = curCell;
  lastPdf = smp->pdf;  // 0 for a mirror: no MIS partner
  return !(bounce + 1 >= I.opt.maxBounces && !survivesRoulette(rng, beta, absorbed));
}

// The next-event connections of diffuse vertex v to receiver j: through the window when v is
// above its top face and the receiver below its bottom face (beside the window: the straight
// line), or the straight line plus, below the window, its reflections.
void PathSampler::connect(std::size_t j, const Vertex& v, optics::SampleStream& rng) {
  const Vec3 y = sensors[j].receiverPosition();
  const double a = pl.hasCover ? (v.x - pl.coverTop).dot(pl.coverN) : -1.0;
  const double b = pl.hasCover ? (pl.coverBottom - y).dot(pl.coverN) : -1.0;
  if (a > 0 && b > 0) {
    if (throughCover(j, v, a, b)) return;
  } else if (pl.hasCover && b > 0) {
    offCover(j, v, b);
  }
  straight(j, v, rng);
}

// The refracted paths through the window with 0, 1, 2 internal round trips; false when the
// first of them enters beside the window (the straight line is then the connection).
bool PathSampler::throughCover(std::size_t j, const Vertex& v, double a, double b) {
  const auto& rs = sensors[j];
  const Vec3 y = rs.receiverPosition();
  const Vec3 Dv = (y - v.x) - (y - v.x).dot(pl.coverN) * pl.coverN;
  const double D = Dv.norm();
  const Vec3 Dh = D > 0 ? Vec3(Dv / D) : pl.coverU;
  for (int trip = 0; trip < 3; ++trip) {
    const SlabPath sp = slabPath(a, b, (2 * trip + 1) * pl.coverT, D, pl.coverIndex);
    const double ct = std::cos(sp.theta), st = std::sin(sp.theta);
    const Vec3 wo = -ct * pl.coverN + st * Dh;  // from x down to the window
    if (wo.dot(v.nrm) <= 0) continue;
    const Vec3 entry = v.x + (a / ct) * wo;
    if (!pl.insideCover(entry)) {
      if (trip == 0) return false;
      continue;
    }
    const double fr = optics::eval(v.bsdf, v.wi, v.f.toLocal(wo));
    if (fr <= 0) continue;
    const double Rf = optics::fresnelDielectric(ct, 1.0, pl.coverIndex);
    const double T = (1 - Rf) * (1 - Rf) * std::pow(Rf, 2 * trip);
    const double resp = rs.receiver.responsivity_A_W() * rs.receiver.area_m2() * rs.receiverResponse(-wo);
    if (resp <= 0) continue;
    const Vec3 exitPt = y - (b / ct) * wo;
    R.nrays += 2;
    if (pl.scene.occluded(v.x, wo, eps, (entry - v.x).norm() - eps)) continue;
    if (pl.scene.occluded(y, -wo, eps, (exitPt - y).norm() - eps)) continue;
    addContrib(j, beta * fr * wo.dot(v.nrm) * T * sp.g * resp, curCell);
  }
  return true;
}

// Below the window: its reflections, as for the emitter's crosstalk (the bottom face as a
// Fresnel image source, the top face from inside with internal round trips).
void PathSampler::offCover(std::size_t j, const Vertex& v, double b) {
  const auto& rs = sensors[j];
  const Vec3 y = rs.receiverPosition();
  const Vec3& x = v.x;
  const double hx = (pl.coverBottom - x).dot(pl.coverN);
  if (!(hx > 0)) return;
  const Vec3 xi = x + 2 * hx * pl.coverN;
  const Vec3 g = xi + (hx / (hx + b)) * (y - xi);
  const Vec3 wo = (g - x).normalized();
  if (pl.insideCover(g) && wo.dot(v.nrm) > 0) {
    const double fr = optics::eval(v.bsdf, v.wi, v.f.toLocal(wo));
    const double Rf = optics::fresnelDielectric(wo.dot(pl.coverN), 1.0, pl.coverIndex);
    const double rf = receiverFactor(rs, g) * (y - g).squaredNorm() / (y - xi).squaredNorm();
    if (fr > 0 && rf > 0) addContrib(j, beta * fr * wo.dot(v.nrm) * Rf * rf, curCell);
  }
  const Vec3 Dv = (y - x) - (y - x).dot(pl.coverN) * pl.coverN;
  const double D = Dv.norm();
  const Vec3 Dh = D > 0 ? Vec3(Dv / D) : pl.coverU;
  for (int trip = 0; trip < 3; ++trip) {
    const SlabPath sp = slabPath(hx, b, 2.0 * (trip + 1) * pl.coverT, D, pl.coverIndex);
    const double ct = std::cos(sp.theta), st = std::sin(sp.theta);
    const Vec3 up = ct * pl.coverN + st * Dh;
    if (up.dot(v.nrm) <= 0 || !pl.insideCover(x + (hx / ct) * up)) continue;
    const double fr = optics::eval(v.bsdf, v.wi, v.f.toLocal(up));
    if (fr <= 0) continue;
    const double Rf = optics::fresnelDielectric(ct, 1.0, pl.coverIndex);
    const double T = (1 - Rf) * (1 - Rf) * std::pow(Rf, 2 * trip + 1);
    addContrib(j, beta * fr * up.dot(v.nrm) * T * sp.g * rs.receiver.responsivity_A_W() * rs.receiver.area_m2() *
                      rs.receiverResponse(ct * pl.coverN - st * Dh),
               curCell);
  }
}

// A point drawn uniformly on the receiver's aperture disc (pdf 1/A), weighted against BRDF
// sampling by the balance heuristic (the BRDF-sampled rays that hit the aperture carry the
// complementary weight, misApertureHits).
void PathSampler::straight(std::size_t j, const Vertex& v, optics::SampleStream& rng) { land(j, v, aim(j, v, rng)); }

PathSampler::Aim PathSampler::aim(std::size_t j, const Vertex& v, optics::SampleStream& rng) const {
  const Vec2 q = optics::sampleUniformDiscConcentric(rng.uniform(), rng.uniform()) * rxRadius[j];
  Aim a;
  a.yd = sensors[j].receiverPosition() + rxFrame[j].toWorld(Vec3(q.x(), q.y(), 0));
  const Vec3 dv = a.yd - v.x;
  a.d = dv.norm();
  a.wo = dv / a.d;
  return a;
}

void PathSampler::land(std::size_t j, const Vertex& v, const Aim& a) {
  const auto& rs = sensors[j];
  const Vec3& wo = a.wo;
  const double d = a.d;
  if (wo.dot(v.nrm) <= 0) return;
  const double fr = optics::eval(v.bsdf, v.wi, v.f.toLocal(wo));
  if (fr <= 0) return;
  const double cosPhi = rs.normal.dot(-wo);
  const double resp = rs.receiverResponse(-wo);
  if (resp <= 0) return;
  if (!v.clear) {
    ++R.nrays;
    if (pl.scene.occluded(v.x, wo, eps, d - eps)) return;
  }
  const double pL = d * d / (rs.receiver.area_m2() * cosPhi);
  const double pB = optics::pdf(v.bsdf, v.wi, v.f.toLocal(wo));
  const double wL = bidir ? strategiesTo(j, a.yd).nee : pL / (pL + pB);
  addContrib(j, wL * beta * fr * wo.dot(v.nrm) * rs.receiver.responsivity_A_W() * rs.receiver.area_m2() * resp / (d * d), curCell);
}

void PathSampler::straightAll(const Vertex& v, optics::SampleStream& rng) {
  for (std::size_t i = 0; i < P.rx.size(); ++i) aims[i] = aim(P.rx[i], v, rng);
  for (std::size_t i = 0; i < P.rx.size(); ++i) land(P.rx[i], v, aims[i]);
}

// The object map, the sensor-plane maps' normalisation and the energy budget.
void PathSampler::finish(EnergyBudget& b) {
  const std::int64_t N = R.mc.N;
  const std::size_t count = P.cells.count;
  if (!R.out.objectMaps.empty()) {
    ObjectMap& om = R.out.objectMaps[R.k];
    const double Nn = double(N);
    om.samples = N;
    om.incident.resize(count), om.incident2.resize(count);
    for (std::size_t c = 0; c < count; ++c) om.incident[c] = cellSum[c] / Nn, om.incident2[c] = cellSum2[c] / Nn;
    om.absorbed = objAbsorbed / Nn, om.reflected = objReflected / Nn;
    om.detected.assign(P.n, {});
    for (const std::size_t j : P.rx) {
      om.detected[j].resize(count);
      for (std::size_t c = 0; c < count; ++c) om.detected[j][c] = detSum[j * count + c] / Nn;
    }
  }
  if (P.res > 0)
    for (double& m : R.out.maps[R.k]) m /= double(N) * P.pixelArea;
  const double Phi = em.emitter.totalFlux_W(), Nn = double(N);
  b.valid = true;
  if (nonFinite > 0) b.nonFinite.assign(P.n, 0), b.nonFinite[R.k] = nonFinite;
  b.emitted = Phi;
  b.detected = detected / Nn;
  b.absorbed = absorbed / Nn;
  b.escaped = escaped / Nn + (Phi - coneFlux / Nn) - b.detected;
}

// Diffuse lobes (and, with a board or fixed objects, every path with a diffuse vertex): the
// path sampler, then the pairs' powers and standard errors.
void EmitterRun::monteCarlo(EnergyBudget& budget) {
  if (I.opt.receiverSideOnly) {  // the emitter side's weights are all 0: its paths would add nothing
    for (const std::size_t j : P.rx) out.pairs[k * P.n + j] = {det[j], 0.0};
    return;
  }
  PathSampler ps(*this);
  runBatches([&](optics::SampleStream& rng) { ps.sample(rng); });
  ps.finish(budget);
  writePairs();
}

void EmitterRun::writePairs() {
  for (const std::size_t j : P.rx) {
    PairPower& pp = out.pairs[k * P.n + j];
    pp.power = det[j] + mc.sum[j] / double(mc.N);
    pp.stderr_W = stderrOf(j);
  }
}

// The receiver-side paths of receiver j (transport.h, bidirectional): a point uniform on the
// aperture, a direction in proportion to the response, BRDF sampling with the emitter side's
// roulette, and at every vertex a connection to each emitter weighted by Strategies::rev.
class ReceiverSampler {
public:
  ReceiverSampler(const PositionInputs& P, std::size_t j, const std::vector<std::size_t>& emitters)
      : P(P), pl(P.pl), sensors(P.I.desc.sensors), rs(sensors[j]), j(j), emitters(emitters), rxFrame(rs.normal),
        contrib(P.n, 0.0) {
    for (const auto& s : sensors) emFrame.emplace_back(s.normal);
  }
  // One sample: its contribution to each emitter's pair added into sums.sum / sums.sum2.
  void sample(optics::SampleStream& rng, BatchSums& sums);
  std::int64_t nrays = 0, nonFinite = 0;

private:
  // The connection of the last vertex (its frame f, wPrev the local direction back along the
  // path) to emitter k; `clear`: nothing can block it (Placed::loneConvex, hit from outside).
  void connect(std::size_t k, const Frame& f, const Vec3& wPrev, bool clear, optics::SampleStream& rng);
  const PositionInputs& P;
  const Placed& pl;
  const std::vector<scenes::SensorDesc>& sensors;
  const scenes::SensorDesc& rs;
  const std::size_t j;
  const std::vector<std::size_t>& emitters;
  const Frame rxFrame;
  std::vector<Frame> emFrame;
  const bool lone = pl.loneConvex();
  std::vector<double> contrib;
  std::vector<PathVertex> verts;  // from the receiver on
  Vec3 y = Vec3::Zero();
  double T = 0;  // the throughput: what the receiver reports per unit radiance along the path
  bool bad = false;
  std::int64_t drawn = 0;
};

void ReceiverSampler::sample(optics::SampleStream& rng, BatchSums& sums) {
  std::fill(contrib.begin(), contrib.end(), 0.0);
  verts.clear();
  const Vec2 q = optics::sampleUniformDiscConcentric(rng.uniform(), rng.uniform()) * rs.receiver.radius_m();
  y = rs.receiverPosition() + rxFrame.toWorld(Vec3(q.x(), q.y(), 0));
  const double u1 = rng.uniform(), u2 = rng.uniform();
  const optics::EmitterModel& src = P.I.responseSources[j];
  Vec3 w = launchDirection(pl, y, rxFrame, u1, u2, rng, [&](double a, double b) { return src.sampleDirection(a, b).direction; });
  Vec3 o = y;
  const double pdf = launchPdf(pl, y, w, P.I.responsePdf(j, w));
  T = pdf > 0 ? rs.receiver.responsivity_A_W() * rs.receiver.area_m2() * rs.receiverResponse(w) / pdf : 0.0;
  if (P.I.opt.faultNonFiniteEvery > 0 && drawn % P.I.opt.faultNonFiniteEvery == 0) T = std::nan("");
  ++drawn;
  if (!std::isfinite(T)) bad = true, T = 0;
  double roulette = 0;  // the roulette's balance (the receiver side keeps no energy budget)
  for (int bounce = 0; T > 0; ++bounce) {
    ++nrays;
    const double inf = std::numeric_limits<double>::infinity();
    const auto hit = lone ? pl.scene.intersectSphere(0, o, w, P.eps, inf) : pl.scene.intersect(o, w, P.eps, inf);
    if (!hit) break;
    const SurfaceAt sa = surfaceAt(P, *hit);
    Vec3 nrm = sa.nrm;
    const bool fromOutside = nrm.dot(w) <= 0;
    if (!fromOutside) {
      if (sa.oneSided) break;
      nrm = -nrm;
    }
    const Frame f(nrm);
    verts.push_back({hit->point + P.eps * nrm, nrm, &sa.bsdf});
    const Vec3 wPrev = f.toLocal(-w);
    for (const std::size_t k : emitters) connect(k, f, wPrev, fromOutside && lone, rng);
    const double v1 = rng.uniform(), v2 = rng.uniform();
    const auto smp = optics::sample(sa.bsdf, wPrev, v1, v2);
    if (!smp) break;
    if (!std::isfinite(smp->weight)) {
      bad = true;
      break;
    }
    T *= smp->weight;
    w = f.toWorld(smp->wo);
    o = verts.back().x;
    if (fromOutside && lone && smp->wo.z() > 0) break;  // leaves the lone convex object: nothing to hit
    if (bounce + 1 >= P.I.opt.maxBounces && !survivesRoulette(rng, T, roulette)) break;
  }
  if (bad) ++nonFinite, bad = false;
  for (const std::size_t k : emitters) sums.sum[k] += contrib[k], sums.sum2[k] += contrib[k] * contrib[k];
}

void ReceiverSampler::connect(std::size_t k, const Frame& f, const Vec3& wPrev, bool clear, optics::SampleStream& rng) {
  const scenes::SensorDesc& em = sensors[k];
  Vec3 e = em.emitterPosition();
  if (em.emitter.radius_m() > 0) {
    const Vec2 q = em.emitter.samplePoint(rng.uniform(), rng.uniform());
    e += emFrame[k].toWorld(Vec3(q.x(), q.y(), 0));
  }
  const PathVertex& v = verts.back();
  const Vec3 dv = e - v.x;
  const double d = dv.norm();
  const Vec3 we = dv / d;
  const double cosX = we.dot(v.nrm);
  if (!(cosX > 0)) return;
  const double fr = optics::eval(*v.bsdf, f.toLocal(we), wPrev);  // light from e, seen back along the path
  const double I = em.emitterIntensity(-we);
  if (!(fr > 0) || !(I > 0)) return;
  if (!clear) {
    ++nrays;
    if (pl.scene.occluded(v.x, we, P.eps, d - P.eps)) return;
  }
  const std::size_t m = verts.size();
  const Strategies st = strategies(P, k, e, [&](std::size_t i) -> const PathVertex& { return verts[m - 1 - i]; }, m, j, y);
  const double c = st.rev * T * fr * cosX * I / (d * d);
  if (std::isfinite(c)) contrib[k] += c;
  else bad = true;
}

// The bidirectional estimator's receiver side for one position: every receiver's paths on its
// own streams (seed, position, receiver, kReceiverBatchBase + b), their means added to the
// emitter side's pairs and their variances to the pairs' (independent streams), the detected
// flux moved from `escaped` to `detected` in the budget. `parallel`: receivers at once.
void addReceiverPaths(const PositionInputs& P, PositionPowers& out, bool parallel) {
  const auto& sensors = P.I.desc.sensors;
  std::vector<std::size_t> emitters;
  for (std::size_t k = 0; k < P.n; ++k)
    if (sensors[k].emits()) emitters.push_back(k);
  std::vector<BatchSums> sums(P.n, BatchSums(P.n));
  std::vector<std::int64_t> rays(P.n, 0), bad(P.n, 0);
  auto task = [&](std::size_t j) {
    ReceiverSampler rsm(P, j, emitters);
    sums[j].run(P.I.opt, P.positionIndex, j, optics::streams::kReceiverBatchBase, emitters, [](std::size_t) { return 0.0; },
                [&](optics::SampleStream& rng) { rsm.sample(rng, sums[j]); });
    rays[j] = rsm.nrays, bad[j] = rsm.nonFinite;
  };
  if (parallel) tbb::parallel_for(std::size_t(0), P.rx.size(), [&](std::size_t i) { task(P.rx[i]); });
  else for (const std::size_t j : P.rx) task(j);
  out.receiverSamplesUsed.assign(P.n, 0);
  for (const std::size_t j : P.rx) {
    out.receiverSamplesUsed[j] = sums[j].N;
    out.rays += rays[j];
    if (bad[j] > 0) out.budget.nonFinite.resize(std::max(out.budget.nonFinite.size(), P.n), 0), out.budget.nonFinite[j] += bad[j];
    for (const std::size_t k : emitters) {
      PairPower& pp = out.pairs[k * P.n + j];
      const double mean = sums[j].sum[k] / double(sums[j].N), se = sums[j].stderrOf(k, P.I.opt.sampler);
      pp.power += mean;
      pp.stderr_W = std::sqrt(pp.stderr_W * pp.stderr_W + se * se);
      const double flux = mean / sensors[j].receiver.responsivity_A_W();
      out.budget.detected += flux, out.budget.escaped -= flux;
    }
  }
}

}  // namespace

PositionPowers Transport::simulateHere(std::size_t positionIndex, const Vec3& position) const {
  const Impl& I = *m_impl;
  const auto& sensors = I.desc.sensors;
  const std::size_t n = sensors.size();
  const Placed pl = place(I.device, I.geom, position, I.desc.board, I.desc.cover, I.prototype.get(), I.prototypeRadius,
                          I.anyMirror);
  // The elements with a receiver: lone emitters detect nothing.
  std::vector<std::size_t> rx;
  for (std::size_t j = 0; j < n; ++j)
    if (sensors[j].receives()) rx.push_back(j);
  PositionPowers out;
  out.pairs.assign(n * n, PairPower{});
  out.samplesUsed.assign(n, 0);
  // Ray offsets: Embree works in float (relative precision 6e-8 of the coordinates), so
  // secondary rays start 1e-5 of the object's size, at least 2e-7 of the scene's extent, off
  // the surface; no length of their own, so a scene of any size traces alike.
  const double scale = std::max({pl.radius, pl.centre.norm(), I.fixedExtent});
  const int res = I.opt.mapResolution;
  const MapGrid grid = MapGrid::of(I.desc, res);
  const PositionInputs P{I, pl, rx, positionIndex, n,
                         I.desc.board ? I.desc.board->material.brdf() : optics::Brdf(optics::LambertBrdf{0.0}),
                         I.anyMirror, optics::reflectance(I.brdfs[0]), std::max(1e-5 * pl.radius, 2e-7 * scale), grid, res,
                         I.opt.objectMaps ? ObjectCells::of(I.geom) : ObjectCells{},
                         res > 0 ? grid.width * grid.height / double(res * res) : 1.0};
  if (res > 0) out.maps.assign(n, std::vector<double>(std::size_t(res) * std::size_t(res), 0.0));
  if (I.opt.objectMaps) out.objectMaps.assign(n, ObjectMap{});
  std::vector<std::int64_t> rays(n, 0);
  std::vector<EnergyBudget> budgets(n);
  auto task = [&](std::size_t k) {
    if (!sensors[k].emits()) return;  // a lone receiver emits nothing
    EmitterRun(P, k, out).run(budgets[k], rays[k]);
  };

  // Runs in the current arena (the transport's, entered by simulate or simulateBlock); a
  // benchmark's replay records the queries of a sequential run and replays them on this scene.
  if (!I.opt.replay) {
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) { task(k); });
    if (I.opt.bidirectional) addReceiverPaths(P, out, true);
  } else {
    std::vector<RecordedQuery> log;
    pl.scene.recordQueries(&log);
    for (std::size_t k = 0; k < n; ++k) task(k);
    if (I.opt.bidirectional) addReceiverPaths(P, out, false);
    pl.scene.recordQueries(nullptr);
    // The least of three replays, as the bench takes the least of three traces.
    I.opt.replay->hits = pl.scene.replay(log, I.opt.replay->mismatches, I.opt.replay->replaySeconds, 3);
    I.opt.replay->queries = log.size();
    I.opt.replay->occlusionQueries = std::size_t(std::count_if(log.begin(), log.end(), [](const RecordedQuery& q) { return q.occlusion; }));
  }
  // Pairs the electronics do not measure carry no reading (NaN, as in localizer::Measurements).
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      if (!I.desc.measured(k, j)) out.pairs[k * n + j] = {std::nan(""), std::nan("")};
  for (auto r : rays) out.rays += r;
  for (const auto& b : budgets) out.budget.add(b);
  for (const std::int64_t m : out.samplesUsed) out.budget.addRun(m);
  for (const std::int64_t m : out.receiverSamplesUsed) out.budget.addRun(m);
  return out;
}

PrecisionCost precisionCost(const scenes::SceneDesc& scene, const PositionPowers& pp, double seconds) {
  PrecisionCost c;
  const std::size_t n = scene.sensors.size();
  std::vector<double> self, all;
  for (std::size_t e = 0; e < n; ++e)
    for (std::size_t r = 0; r < n; ++r) {
      const PairPower& p = pp.pairs[e * n + r];
      if (!(p.power > 0) || !(p.stderr_W > 0) || !std::isfinite(p.stderr_W)) continue;  // no Monte Carlo error to reduce
      const double rel = p.stderr_W / p.power, cost = seconds * rel * rel;
      ++c.pairs;
      all.push_back(cost);
      if (e == r) self.push_back(cost);
      if (cost > c.worstCost) c.worstCost = cost, c.worstPair = scene.sensors[e].name + " -> " + scene.sensors[r].name;
    }
  auto median = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size();
    return m == 0 ? 0.0 : m % 2 ? v[m / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
  };
  c.medianSelfCost = median(self), c.selfPairs = self.size();
  c.medianCost = median(all);
  return c;
}

namespace {

// Rays per second of a bare loop that draws its own rays: `rays` in all, shared evenly by the
// emitters, uniform in the cone from each emitter to the object's bounding sphere, through
// rtcIntersect1 only. It includes the ray generation (TraceBench::bareLoopRatio).
double bareGeneratingLoopRaysPerS(const scenes::SceneDesc& scene, const Placed& pl, std::uint64_t seed,
                                  std::int64_t rays, int threads) {
  const std::size_t n = scene.sensors.size();
  std::int64_t emitters = 0;
  for (const auto& s : scene.sensors) emitters += s.emits();
  const std::int64_t perEmitter = std::max<std::int64_t>(1, rays / std::max<std::int64_t>(1, emitters));
  std::vector<std::int64_t> hits(n, 0);
  auto bare = [&](std::size_t k) {
    const scenes::SensorDesc& em = scene.sensors[k];
    if (!em.emits()) return;
    const Vec3 e = em.emitterPosition();
    const Vec3 toC = pl.centre - e;
    const double dc = toC.norm();
    const double cosMax = std::sqrt(std::max(0.0, 1.0 - (pl.radius / dc) * (pl.radius / dc)));
    const Frame f(toC / dc);
    optics::Rng rng(seed, 0, k, optics::streams::kBenchBatch);
    for (std::int64_t s = 0; s < perEmitter; ++s) {
      const Vec3 w = f.toWorld(optics::sampleUniformCone(rng.uniform(), rng.uniform(), cosMax));
      RTCRayHit rh{};
      rh.ray.org_x = float(e.x());
      rh.ray.org_y = float(e.y());
      rh.ray.org_z = float(e.z());
      rh.ray.dir_x = float(w.x());
      rh.ray.dir_y = float(w.y());
      rh.ray.dir_z = float(w.z());
      rh.ray.tnear = 0;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xffffffffu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      hits[k] += pl.scene.intersectRaw(rh);
    }
  };
  tbb::task_arena arena(threads > 0 ? threads : tbb::this_task_arena::max_concurrency());
  const auto t0 = std::chrono::steady_clock::now();
  arena.execute([&] { tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) { bare(k); }); });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return double(perEmitter * emitters) / secs;
}

// What placing the object for a position costs: the Embree scene rebuilt from scratch
// (b.buildSecondsPerPosition), and with the object instanced from a prototype built once, as
// the sweep does (b.instanceSecondsPerPosition); the mean of 20 placements each.
void timePlacement(TraceBench& b, const Device& dev, const scenes::ObjectGeometry& g, const Vec3& p0,
                   const scenes::SceneDesc& scene, double radius) {
  using clock = std::chrono::steady_clock;
  // What rebuilding the Embree scene for a position costs, against the tracing of it.
  const int builds = 20;
  const auto tb = clock::now();
  for (int i = 0; i < builds; ++i) {
    const Placed q = place(dev, g, p0, scene.board, scene.cover);
    (void)q;
  }
  b.buildSecondsPerPosition = std::chrono::duration<double>(clock::now() - tb).count() / builds;
  // The same with the object instanced from a prototype built once (what the sweep does).
  {
    Scene proto(dev);
    if (!scenes::isAnalyticSphere(g.shape)) {
      proto.addMesh(tracedSurface(g, Vec3::Zero()));
      proto.commit();
    }
    const auto ti = clock::now();
    for (int i = 0; i < builds; ++i) {
      const Placed q = place(dev, g, p0, scene.board, scene.cover, !scenes::isAnalyticSphere(g.shape) ? &proto : nullptr,
                             radius, false);
      (void)q;
    }
    b.instanceSecondsPerPosition = std::chrono::duration<double>(clock::now() - ti).count() / builds;
  }
}

}  // namespace

TraceBench benchTrace(const scenes::SceneDesc& scene, std::int64_t samples, int threads) {
  using clock = std::chrono::steady_clock;
  const scenes::ObjectGeometry g = scenes::buildObject(scene, 0);
  TraceOptions opt;
  opt.samples = samples;
  opt.maxBounces = int(scene.simulation.maxBounces);
  opt.seed = scene.simulation.seed;
  TraceBench b;
  const Vec3 p0 = scene.positions.at(0);
  PositionPowers last;
  // The least of three timed runs after a warm-up (scene build, caches): other work on the
  // machine only ever adds time, so the least is the closest to the trace's own.
  auto timeTrace = [&](int th, std::int64_t& rays) {
    opt.threads = th;
    const Transport t(scene, g, opt);
    t.simulate(0, p0);
    double best = std::numeric_limits<double>::infinity();
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = clock::now();
      last = t.simulate(0, p0);
      best = std::min(best, std::chrono::duration<double>(clock::now() - t0).count());
    }
    rays = last.rays;
    return best;
  };
  std::int64_t rays = 0, rays1 = 0, raysR = 0;
  opt.instancing = TraceOptions::Instancing::Off;
  const double secsRebuilt = timeTrace(threads, raysR);
  opt.instancing = TraceOptions::Instancing::On;
  const double secs = timeTrace(threads, rays);
  const double secs1 = timeTrace(1, rays1);
  b.precision = precisionCost(scene, last, secs1);
  opt.sampler = optics::SampleStream::Kind::Independent;  // the same estimators on independent draws
  std::int64_t raysI = 0;
  b.traceSecondsPerPositionIndependent1 = timeTrace(1, raysI);
  b.precisionIndependent = precisionCost(scene, last, b.traceSecondsPerPositionIndependent1);
  opt.sampler = TraceOptions{}.sampler;
  b.bidirectionalObstacle = scenes::bidirectionalObstacle(scene);
  if (b.bidirectionalObstacle.empty()) {
    opt.bidirectional = true;
    std::int64_t raysB = 0;
    b.precisionBidirectional = precisionCost(scene, last, timeTrace(1, raysB));
    opt.bidirectional = false;
  }
  b.traceSecondsPerPositionRebuilt = secsRebuilt;
  b.rays = rays;
  b.traceRaysPerS = double(rays) / secs;
  b.traceRaysPerS1 = double(rays1) / secs1;
  const Device dev;
  const Placed pl = place(dev, g, p0, scene.board, scene.cover);
  b.rawRaysPerS = bareGeneratingLoopRaysPerS(scene, pl, opt.seed, rays, threads);
  b.bareLoopRatio = b.rawRaysPerS > 0 ? b.traceRaysPerS / b.rawRaysPerS : 0.0;
  // The honest figure: the exact queries of the position, traced by one thread, then
  // replayed bare on the same scene (the replay run is not the timed one: recording costs).
  {
    TraceOptions ro = opt;
    ro.threads = 1;
    ro.replay = &b.replay;
    const Transport t(scene, g, ro);
    for (const std::int64_t m : t.simulate(0, p0).samplesUsed) b.replayPaths += m;
    b.traceSecondsPerPosition1 = secs1;
    b.efficiency = secs1 > 0 ? b.replay.replaySeconds / secs1 : 0.0;
  }
  timePlacement(b, dev, g, p0, scene, pl.radius);
  b.traceSecondsPerPosition = secs;
  return b;
}

}  // namespace glint::raytrace
