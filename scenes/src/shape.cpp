// The shapes' behaviour, each in one place (shape.h).
#include "glint/scenes/shape.h"

#include <algorithm>
#include <array>
#include <limits>

#include "glint/optics/error.h"
#include "glint/scenes/shapes.h"

namespace glint::scenes {

namespace {

template <class... F>
struct Overload : F... {
  using F::operator()...;
};
template <class... F>
Overload(F...) -> Overload<F...>;

struct Named {
  const char* name;
  Shape (*make)(double radius);
};
const std::array<Named, 5>& table() {
  static const std::array<Named, 5> t{{
      {"sphere", [](double r) -> Shape { return Sphere{r}; }},
      {"disc", [](double r) -> Shape { return Disc{r}; }},
      {"trapezoidal-icositetrahedron", [](double r) -> Shape { return PolyhedronShape{Polyhedron::TrapezoidalIcositetrahedron, r}; }},
      {"pentagonal-icositetrahedron", [](double r) -> Shape { return PolyhedronShape{Polyhedron::PentagonalIcositetrahedron, r}; }},
      {"mesh", [](double) -> Shape { return MeshShape{}; }},
  }};
  return t;
}

}  // namespace

const char* shapeName(const Shape& s) {
  return std::visit(Overload{[](const Sphere&) { return "sphere"; }, [](const Disc&) { return "disc"; },
                             [](const PolyhedronShape& p) {
                               return p.kind == Polyhedron::TrapezoidalIcositetrahedron ? "trapezoidal-icositetrahedron"
                                                                                        : "pentagonal-icositetrahedron";
                             },
                             [](const MeshShape&) { return "mesh"; }},
                    s);
}

std::optional<Shape> shapeNamed(const std::string& name, double radius_m) {
  for (const auto& n : table())
    if (name == n.name) return n.make(radius_m);
  return std::nullopt;
}

const std::string& shapeNames() {
  static const std::string names = [] {
    std::string s;
    for (const auto& n : table()) s += (s.empty() ? "" : ", ") + std::string(n.name);
    return s;
  }();
  return names;
}

bool isMesh(const Shape& s) { return std::holds_alternative<MeshShape>(s); }
bool isAnalyticSphere(const Shape& s) { return std::holds_alternative<Sphere>(s); }
bool isOneSided(const Shape& s) { return std::holds_alternative<Disc>(s); }
bool isConvex(const Shape& s) { return !isMesh(s); }

double radiusOf(const Shape& s) {
  return std::visit(Overload{[](const Sphere& x) { return x.radius_m; }, [](const Disc& x) { return x.radius_m; },
                             [](const PolyhedronShape& x) { return x.circumradius_m; }, [](const MeshShape&) { return 0.0; }},
                    s);
}

std::optional<double> adjacentFaceAngle(const Shape& s) {
  if (const auto* p = std::get_if<PolyhedronShape>(&s)) return adjacentFaceNormalAngle(p->kind);
  return std::nullopt;
}

TriangleMesh tessellate(const Shape& s, int sphereLevel) {
  return std::visit(Overload{[&](const Sphere& x) { return icosphere(x.radius_m, sphereLevel); },
                             [](const Disc& x) { return discMesh(x.radius_m); },
                             [](const PolyhedronShape& x) { return polyhedronMesh(x.kind, x.circumradius_m); },
                             [](const MeshShape&) -> TriangleMesh {
                               GLINT_CHECK(false, "tessellate(mesh): a mesh is loaded from its file");
                               return {};
                             }},
                    s);
}

double reachAlong(const Shape& s, const TriangleMesh& local, const Eigen::Matrix3d& R, const Vec3& u) {
  if (const auto* sp = std::get_if<Sphere>(&s)) return sp->radius_m;
  double r = -std::numeric_limits<double>::infinity();
  for (const Vec3& v : local.vertices) r = std::max(r, (R * v).dot(u));
  return r;
}

double boundingRadius(const Shape& s, const TriangleMesh& local) {
  if (const auto* sp = std::get_if<Sphere>(&s)) return sp->radius_m;
  double r = 0;
  for (const Vec3& v : local.vertices) r = std::max(r, v.norm());
  return r;
}

}  // namespace glint::scenes
