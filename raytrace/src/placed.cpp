#include "placed.h"

#include <algorithm>

namespace glint::raytrace {

using optics::Frame;

std::shared_ptr<const scenes::TriangleMesh> tracedSurface(const scenes::ObjectGeometry& g, const Vec3& pos) {
  auto m = std::make_shared<scenes::TriangleMesh>();
  m->vertices.reserve(g.mesh.vertices.size());
  for (const auto& v : g.mesh.vertices) m->vertices.push_back(pos + g.rotation * v);
  m->triangles = g.mesh.triangles;
  return m;
}

Placed place(const Device& dev, const scenes::ObjectGeometry& g, const Vec3& pos,
             const std::optional<scenes::BoardDesc>& board,
             const std::optional<scenes::CoverDesc>& cover, const Scene* prototype,
             double prototypeRadius, bool needMesh) {
  Placed p{Scene(dev), pos, g.radius_m(), scenes::isAnalyticSphere(g.shape), scenes::isOneSided(g.shape),
           pos, g.rotation * Vec3(0, 0, -1), g.radius_m(), {}};
  if (p.analyticSphere) {
    p.scene.addSphere(pos, g.radius_m());
  } else if (prototype) {
    p.scene.addInstance(*prototype, pos);
    p.radius = prototypeRadius;
    if (needMesh) p.mesh = tracedSurface(g, pos);
  } else {
    p.mesh = tracedSurface(g, pos);
    p.scene.addMesh(p.mesh);
    double r = 0;
    for (const auto& v : p.mesh->vertices) r = std::max(r, (v - pos).norm());
    p.radius = r;
  }
  for (std::size_t f = 0; f < g.fixed.size(); ++f) {
    const auto& fx = g.fixed[f];
    const unsigned id = scenes::isAnalyticSphere(fx.geometry->shape) ? p.scene.addSphere(fx.position, fx.geometry->radius_m())
                                                                         : p.scene.addMeshRef(fx.mesh);
    if (p.fixedOf.size() <= id) p.fixedOf.resize(id + 1, -1);
    p.fixedOf[id] = int(f);
    if (f == 0) p.bounds.push_back({p.centre, p.radius});
    p.bounds.push_back({fx.boundCentre, fx.boundRadius});
  }
  if (board) {
    scenes::TriangleMesh b;
    const auto c = board->corners();
    b.vertices.assign(c.begin(), c.end());
    b.triangles = {{0, 1, 2}, {0, 2, 3}};
    p.hasBoard = true;
    p.boardID = p.scene.addMesh(std::move(b));
    p.boardNormal = board->normal;
  }
  if (cover) {
    const Frame f(cover->normal);
    p.hasCover = true;
    p.coverN = cover->normal;
    p.coverU = f.toWorld(Vec3(1, 0, 0));
    p.coverV = f.toWorld(Vec3(0, 1, 0));
    p.coverHalfW = 0.5 * cover->width_m;
    p.coverHalfL = 0.5 * cover->length_m;
    p.coverT = cover->thickness_m;
    p.coverIndex = cover->index;
    p.coverBottom = cover->center_m + cover->elevation_m * cover->normal;
    p.coverTop = p.coverBottom + cover->thickness_m * cover->normal;
    for (int face = 0; face < 2; ++face) {
      const Vec3 c = face == 0 ? p.coverBottom : p.coverTop;
      const Vec3 u = p.coverHalfW * p.coverU, v = p.coverHalfL * p.coverV;
      scenes::TriangleMesh m;
      m.vertices = {c - u - v, c + u - v, c + u + v, c - u + v};
      m.triangles = {{0, 1, 2}, {0, 2, 3}};
      (face == 0 ? p.coverBottomID : p.coverTopID) = p.scene.addMesh(std::move(m));
    }
  }
  p.scene.commit();
  return p;
}


}  // namespace glint::raytrace
