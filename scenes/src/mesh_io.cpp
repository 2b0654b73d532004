// Mesh files (mesh_io.h): the checks and conversions here, assimp's reading and writing in
// its plugin (assimp_io.h).
#include "glint/scenes/mesh_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <memory>

#include "assimp_io.h"
#include "glint/optics/error.h"
#include "glint/optics/plugin.h"

namespace glint::scenes {

namespace {

// A binary glTF declares its length and its chunks' lengths: they must fit the file before
// assimp allocates them (a 94 KB file may claim 2 GB).
void checkGlbSizes(const std::string& path, const std::string& prefix) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[12] = {0};
  if (!in.read(reinterpret_cast<char*>(h), 12) || std::memcmp(h, "glTF", 4) != 0) return;  // not binary glTF: assimp decides
  auto u32 = [](const unsigned char* p) { return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24; };
  const std::uint64_t size = std::filesystem::file_size(path), declared = u32(h + 8);
  if (declared != size)
    throw InputError(prefix + ": mesh \"" + path + "\" declares " + std::to_string(declared) + " bytes but has " + std::to_string(size) +
                     " (a damaged .glb)");
  for (std::uint64_t at = 12; at + 8 <= size;) {
    unsigned char c[8];
    in.seekg(std::streamoff(at));
    if (!in.read(reinterpret_cast<char*>(c), 8)) break;
    const std::uint64_t len = u32(c);
    if (at + 8 + len > size)
      throw InputError(prefix + ": mesh \"" + path + "\" has a chunk of " + std::to_string(len) + " bytes at byte " + std::to_string(at) +
                       " in a file of " + std::to_string(size) + " (a damaged .glb)");
    at += 8 + len;
  }
}

std::vector<std::string> assimpPluginPaths() {
  return pluginCandidates(GLINT_SCENES_ASSIMP_NAME, "GLINT_SCENES_ASSIMP", reinterpret_cast<const void*>(&assimpPluginPaths),
                          {GLINT_SCENES_ASSIMP_BUILD, GLINT_SCENES_ASSIMP_INSTALL});
}

}  // namespace

const assimp_io::Plugin& assimp_io::plugin() {
  return pluginTable<Plugin>("scenes: the mesh reader (assimp)", &assimpPluginPaths, kPluginSymbol, kPluginAbi);
}

namespace {

// Where the first non-finite vertex is: an OBJ file's line, else its coordinates and its index
// in the mesh as assimp imports it (a vertex per face corner for some formats).
std::string nonFiniteMessage(const std::string& prefix, const std::string& path, const assimp_io::ReadResult& file) {
  std::string s = prefix + ": mesh \"" + path + "\" has a non-finite vertex";
  if (file.badLine > 0) return s + " at " + path + ":" + std::to_string(file.badLine) + " (\"" + file.badText + "\")";
  auto num = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", std::isnan(x) ? 0.0 : x);
    return std::isnan(x) ? std::string("nan") : std::string(b);  // without the sign %g gives a NaN
  };
  return s + " (" + num(file.badAt[0]) + ", " + num(file.badAt[1]) + ", " + num(file.badAt[2]) + "): vertex " + std::to_string(file.badVertex) + " of mesh " + std::to_string(file.badMesh) + " as assimp imports it";
}

}  // namespace

TriangleMesh loadMesh(const std::string& path, const std::string& where, MeshLoadReport* report) {
  const std::string prefix = where.empty() ? path : where;
  checkGlbSizes(path, prefix);
  assimp_io::ReadResult file;
  assimp_io::plugin().read(path, file);
  if (file.status == assimp_io::ReadResult::CannotRead)
    throw InputError(prefix + ": cannot read mesh \"" + path + "\" (" + file.error + ")");
  if (file.status == assimp_io::ReadResult::NonFinite) throw InputError(nonFiniteMessage(prefix, path, file));
  if (file.status == assimp_io::ReadResult::CannotProcess)
    throw InputError(prefix + ": cannot process mesh \"" + path + "\" (" + file.error + ")");
  TriangleMesh out;
  MeshLoadReport rep;
  const bool allNormals = std::all_of(file.meshes.begin(), file.meshes.end(), [](const assimp_io::Mesh& m) { return !m.normals.empty(); });
  std::size_t nv = 0, nf = 0;
  for (const auto& m : file.meshes) nv += m.positions.size() / 3, nf += m.faceSizes.size();
  out.vertices.reserve(nv), out.triangles.reserve(nf), out.part.reserve(nf);
  if (allNormals) out.normals.reserve(nv);
  for (std::size_t mi = 0; mi < file.meshes.size(); ++mi) {
    assimp_io::Mesh& m = file.meshes[mi];
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    const auto named = std::find(out.partNames.begin(), out.partNames.end(), m.material);
    const auto part = static_cast<std::uint32_t>(named - out.partNames.begin());
    if (named == out.partNames.end()) out.partNames.push_back(m.material);
    for (std::size_t v = 0; v < m.positions.size() / 3; ++v) {
      const Vec3 p(m.positions[3 * v], m.positions[3 * v + 1], m.positions[3 * v + 2]);
      if (!std::isfinite(p.squaredNorm()))
        throw InputError(prefix + ": mesh \"" + path + "\" has a non-finite vertex (mesh " + std::to_string(mi) + ", vertex " +
                         std::to_string(v) + ")");
      out.vertices.push_back(p);
      if (allNormals) {
        const Vec3 nv(m.normals[3 * v], m.normals[3 * v + 1], m.normals[3 * v + 2]);
        out.normals.push_back(std::isfinite(nv.squaredNorm()) && nv.norm() > 0 ? nv.normalized() : Vec3::Zero());
      }
    }
    std::size_t at = 0;
    for (const std::uint32_t size : m.faceSizes) {
      const std::uint32_t* idx = m.indices.data() + at;
      at += size;
      if (size != 3) {
        ++rep.droppedNonTriangles;
        continue;
      }
      const std::array<std::uint32_t, 3> t = {base + idx[0], base + idx[1], base + idx[2]};
      const Vec3 &a = out.vertices[t[0]], &b = out.vertices[t[1]], &c = out.vertices[t[2]];
      const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
      const double twiceArea = (b - a).cross(c - a).norm();
      if (!(twiceArea > 1e-12 * longest) || longest == 0.0) {
        ++rep.droppedDegenerate;
        continue;
      }
      out.triangles.push_back(t);
      out.part.push_back(part);
    }
    m = assimp_io::Mesh{};  // converted: its memory goes before the next mesh's
  }
  out.triangles.shrink_to_fit(), out.part.shrink_to_fit();
  if (out.triangles.empty()) {
    throw InputError(prefix + ": mesh \"" + path + "\" has no (non-degenerate) triangles");
  }
  // A zero normal from the file would break shading: fall back to flat shading.
  if (std::any_of(out.normals.begin(), out.normals.end(), [](const Vec3& n) { return n.squaredNorm() == 0.0; })) {
    out.normals.clear();
  }
  if (report) *report = rep;
  return out;
}

namespace {

// A temporary folder, removed with everything in it.
struct TempFolder {
  std::filesystem::path path;
  TempFolder() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "glint-mesh-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error(tmpl + ": cannot create a temporary folder");
    path = tmpl;
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

std::vector<std::pair<std::string, std::string>> exportMeshFiles(const TriangleMesh& mesh, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::string format;
  if (ext == ".obj") format = "obj";
  else if (ext == ".stl") format = "stl";
  else if (ext == ".ply") format = "ply";
  else if (ext == ".glb") format = "glb2";
  else if (ext == ".gltf") format = "gltf2";
  else throw InputError(path + ": unknown mesh format \"" + ext + "\" (use .obj, .stl, .ply, .glb or .gltf)");

  assimp_io::Mesh raw;
  raw.positions.reserve(3 * mesh.vertices.size());
  for (const Vec3& v : mesh.vertices) raw.positions.insert(raw.positions.end(), {float(v.x()), float(v.y()), float(v.z())});
  for (const Vec3& n : mesh.normals) raw.normals.insert(raw.normals.end(), {float(n.x()), float(n.y()), float(n.z())});
  raw.faceSizes.assign(mesh.triangles.size(), 3);
  for (const auto& t : mesh.triangles) raw.indices.insert(raw.indices.end(), t.begin(), t.end());
  const TempFolder tmp;
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string file = (tmp.path / name).string();
  std::string error;
  const long faces = assimp_io::plugin().write(raw, format, file, error);
  if (faces < 0) throw std::runtime_error(path + ": cannot export mesh (" + error + ")");
  // Read back: every triangle must be there.
  if (std::size_t(faces) != mesh.triangles.size())
    throw std::runtime_error(path + ": the exported mesh does not read back (" + std::to_string(faces) + " of " +
                             std::to_string(mesh.triangles.size()) + " triangles)");
  std::vector<std::pair<std::string, std::string>> out;
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  out.emplace_back(name, slurp(file));
  for (const auto& e : std::filesystem::directory_iterator(tmp.path))
    if (e.path().filename() != name) out.emplace_back(e.path().filename().string(), slurp(e.path()));
  std::sort(out.begin() + 1, out.end());
  return out;
}

}  // namespace glint::scenes
