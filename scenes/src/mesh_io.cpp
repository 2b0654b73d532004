#include "glint/scenes/mesh_io.h"

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "glint/optics/error.h"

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

}  // namespace

TriangleMesh loadMesh(const std::string& path, const std::string& where, MeshLoadReport* report) {
  const std::string prefix = where.empty() ? path : where;
  checkGlbSizes(path, prefix);
  Assimp::Importer importer;
  // Keep points and lines out of the triangle lists; do not let assimp drop degenerates
  // silently (we count them).
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    throw InputError(prefix + ": cannot read mesh \"" + path + "\" (" + importer.GetErrorString() + ")");
  }
  // Check the raw vertices before post-processing, which drops NaN triangles silently.
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& p = m->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        throw InputError(prefix + ": mesh \"" + path + "\" has a non-finite vertex (mesh " + std::to_string(mi) +
                         ", vertex " + std::to_string(v) + ")");
      }
    }
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                       aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene) throw InputError(prefix + ": cannot process mesh \"" + path + "\" (" + importer.GetErrorString() + ")");
  TriangleMesh out;
  MeshLoadReport rep;
  bool allNormals = true;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    if (!m->HasNormals()) allNormals = false;
  }
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    const auto base = static_cast<std::uint32_t>(out.vertices.size());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& p = m->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        throw InputError(prefix + ": mesh \"" + path + "\" has a non-finite vertex (mesh " + std::to_string(mi) +
                         ", vertex " + std::to_string(v) + ")");
      }
      out.vertices.emplace_back(p.x, p.y, p.z);
      if (allNormals) {
        const aiVector3D& n = m->mNormals[v];
        Vec3 nv(n.x, n.y, n.z);
        out.normals.push_back(std::isfinite(nv.squaredNorm()) && nv.norm() > 0 ? nv.normalized() : Vec3::Zero());
      }
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) {
        ++rep.droppedNonTriangles;
        continue;
      }
      const std::array<std::uint32_t, 3> t = {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]};
      const Vec3 &a = out.vertices[t[0]], &b = out.vertices[t[1]], &c = out.vertices[t[2]];
      const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
      const double twiceArea = (b - a).cross(c - a).norm();
      if (!(twiceArea > 1e-12 * longest) || longest == 0.0) {
        ++rep.droppedDegenerate;
        continue;
      }
      out.triangles.push_back(t);
    }
  }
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

  // aiScene owns everything below and frees it with delete/delete[].
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode();
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned int[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh*[1]{new aiMesh()};
  aiMesh* m = scene->mMeshes[0];
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3& v = mesh.vertices[i];
    m->mVertices[i] = aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()), static_cast<ai_real>(v.z()));
  }
  if (!mesh.normals.empty()) {
    m->mNormals = new aiVector3D[m->mNumVertices];
    for (std::size_t i = 0; i < mesh.normals.size(); ++i) {
      const Vec3& n = mesh.normals[i];
      m->mNormals[i] = aiVector3D(static_cast<ai_real>(n.x()), static_cast<ai_real>(n.y()), static_cast<ai_real>(n.z()));
    }
  }
  m->mNumFaces = static_cast<unsigned>(mesh.triangles.size());
  m->mFaces = new aiFace[m->mNumFaces];
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    aiFace& f = m->mFaces[i];
    f.mNumIndices = 3;
    f.mIndices = new unsigned int[3]{mesh.triangles[i][0], mesh.triangles[i][1], mesh.triangles[i][2]};
  }
  const TempFolder tmp;
  const std::string name = std::filesystem::path(path).filename().string();
  const std::string file = (tmp.path / name).string();
  Assimp::Exporter exporter;
  if (exporter.Export(scene.get(), format, file) != AI_SUCCESS)
    throw std::runtime_error(path + ": cannot export mesh (" + std::string(exporter.GetErrorString()) + ")");
  // Read back: every triangle must be there.
  Assimp::Importer importer;
  const aiScene* back = importer.ReadFile(file, aiProcess_Triangulate);
  std::size_t faces = 0;
  for (unsigned k = 0; back && k < back->mNumMeshes; ++k) faces += back->mMeshes[k]->mNumFaces;
  if (faces != mesh.triangles.size())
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
