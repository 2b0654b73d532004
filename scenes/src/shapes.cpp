#include "glint/scenes/shapes.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

#include "glint/optics/error.h"

#ifndef GLINT_ASSET_DIR
#define GLINT_ASSET_DIR "assets"
#endif

namespace glint::scenes {

double TriangleMesh::area() const {
  double a = 0.0;
  for (const auto& t : triangles) {
    a += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  }
  return a;
}

Vec3 TriangleMesh::surfaceCentroid() const {
  Vec3 c = Vec3::Zero();
  double a = 0.0;
  for (const auto& t : triangles) {
    const double at = 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
    c += at * (vertices[t[0]] + vertices[t[1]] + vertices[t[2]]) / 3.0;
    a += at;
  }
  GLINT_CHECK(a > 0.0, "mesh has no area");
  return c / a;
}

Vec3 TriangleMesh::bboxMin() const {
  Vec3 m = Vec3::Constant(std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMin(v);
  return m;
}

Vec3 TriangleMesh::bboxMax() const {
  Vec3 m = Vec3::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMax(v);
  return m;
}

Vec3 TriangleMesh::triangleNormal(std::size_t i) const {
  const auto& t = triangles[i];
  return (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).normalized();
}

std::string TriangleMesh::toString() const {
  std::ostringstream os;
  os << "TriangleMesh{" << vertices.size() << " vertices, " << triangles.size() << " triangles"
     << (normals.empty() ? ", flat" : ", smooth") << "}";
  return os.str();
}

TriangleMesh icosphere(double radius, int level) {
  GLINT_CHECK(level >= 0 && level <= 10 && radius > 0, "level " << level << " radius " << radius);
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
      {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const auto idx = static_cast<std::uint32_t>(v.size() - 1);
      mid.emplace(key, idx);
      return idx;
    };
    std::vector<std::array<std::uint32_t, 3>> g;
    g.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const auto a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f.swap(g);
  }
  TriangleMesh m;
  m.normals = v;
  for (auto& p : v) p *= radius;
  m.vertices = std::move(v);
  m.triangles = std::move(f);
  return m;
}

TriangleMesh discMesh(double radius, int segments) {
  GLINT_CHECK(segments >= 3 && radius > 0, "segments " << segments);
  TriangleMesh m;
  m.vertices.push_back(Vec3::Zero());
  for (int i = 0; i < segments; ++i) {
    const double phi = 2.0 * kPi * i / segments;
    m.vertices.emplace_back(radius * std::cos(phi), radius * std::sin(phi), 0.0);
  }
  for (int i = 0; i < segments; ++i) {
    const auto a = static_cast<std::uint32_t>(1 + i), b = static_cast<std::uint32_t>(1 + (i + 1) % segments);
    m.triangles.push_back({0, b, a});  // clockwise seen from +z: the normal is -z
  }
  m.normals.assign(m.vertices.size(), Vec3(0, 0, -1));
  return m;
}

namespace {
// The assets of an installed glint: PREFIX/share/glint/assets beside PREFIX/lib, found from
// where this library was loaded.
std::string installedAssetDir() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&installedAssetDir), &info) || !info.dli_fname) return {};
  const std::filesystem::path lib = std::filesystem::absolute(info.dli_fname).parent_path();
  return (lib.parent_path() / "share" / "glint" / "assets").string();
}
}  // namespace

std::string builtinHandPath(const std::string& side) {
  const char* env = std::getenv("GLINT_ASSETS");
  std::string root = (env && *env) ? env : GLINT_ASSET_DIR;
  if (!(env && *env) && !std::filesystem::exists(root + "/hands/" + side + ".glb")) {
    const std::string installed = installedAssetDir();
    if (!installed.empty() && std::filesystem::exists(installed + "/hands/" + side + ".glb")) root = installed;
  }
  return root + "/hands/" + side + ".glb";
}

}  // namespace glint::scenes
