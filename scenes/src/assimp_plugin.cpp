// The assimp plugin (assimp_io.h).
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <memory>

#include "assimp_io.h"

namespace glint::scenes::assimp_io {

namespace {

void read(const std::string& path, ReadResult& out) {
  Assimp::Importer importer;
  // Keep points and lines out of the triangle lists; do not let assimp drop degenerates
  // silently (the caller counts them).
  const aiScene* scene = importer.ReadFile(path, 0);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    out.status = ReadResult::CannotRead, out.error = importer.GetErrorString();
    return;
  }
  // The raw vertices, before post-processing drops NaN triangles silently.
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& p = m->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        out.status = ReadResult::NonFinite, out.badMesh = mi, out.badVertex = v;
        return;
      }
    }
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                       aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene) {
    out.status = ReadResult::CannotProcess, out.error = importer.GetErrorString();
    return;
  }
  out.meshes.resize(scene->mNumMeshes);
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    Mesh& o = out.meshes[mi];
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      o.positions.insert(o.positions.end(), {m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z});
      if (m->HasNormals()) o.normals.insert(o.normals.end(), {m->mNormals[v].x, m->mNormals[v].y, m->mNormals[v].z});
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      o.faceSizes.push_back(face.mNumIndices);
      o.indices.insert(o.indices.end(), face.mIndices, face.mIndices + face.mNumIndices);
    }
  }
}

long write(const Mesh& mesh, const std::string& format, const std::string& file, std::string& error) {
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
  m->mNumVertices = static_cast<unsigned>(mesh.positions.size() / 3);
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned i = 0; i < m->mNumVertices; ++i)
    m->mVertices[i] = aiVector3D(mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]);
  if (!mesh.normals.empty()) {
    m->mNormals = new aiVector3D[m->mNumVertices];
    for (unsigned i = 0; i < m->mNumVertices; ++i)
      m->mNormals[i] = aiVector3D(mesh.normals[3 * i], mesh.normals[3 * i + 1], mesh.normals[3 * i + 2]);
  }
  m->mNumFaces = static_cast<unsigned>(mesh.indices.size() / 3);
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned i = 0; i < m->mNumFaces; ++i) {
    aiFace& f = m->mFaces[i];
    f.mNumIndices = 3;
    f.mIndices = new unsigned int[3]{mesh.indices[3 * i], mesh.indices[3 * i + 1], mesh.indices[3 * i + 2]};
  }
  Assimp::Exporter exporter;
  if (exporter.Export(scene.get(), format, file) != AI_SUCCESS) {
    error = exporter.GetErrorString();
    return -1;
  }
  Assimp::Importer importer;
  const aiScene* back = importer.ReadFile(file, aiProcess_Triangulate);
  long faces = 0;
  for (unsigned k = 0; back && k < back->mNumMeshes; ++k) faces += long(back->mMeshes[k]->mNumFaces);
  return faces;
}

const Plugin kPlugin{kPluginAbi, &read, &write};

}  // namespace

}  // namespace glint::scenes::assimp_io

extern "C" __attribute__((visibility("default"))) const glint::scenes::assimp_io::Plugin* glint_scenes_assimp_plugin() {
  return &glint::scenes::assimp_io::kPlugin;
}
