// The assimp plugin (assimp_io.h).
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>

#include "assimp_io.h"
#include "obj_reader.h"

namespace glint::scenes::assimp_io {

namespace {

// Vertices equal in every attribute glint reads (position and normal, bit for bit) become
// one, numbered in the order of their first occurrence; faces are re-indexed. Formats that
// repeat a corner per face (STL, assimp's OBJ) come back indexed. Memory: two indices per
// vertex (assimp's JoinIdenticalVertices keeps a ~270-byte record per vertex).
void joinIdenticalVertices(Mesh& o) {
  const std::size_t nv = o.positions.size() / 3;
  const bool normals = !o.normals.empty();
  auto key = [&](std::uint32_t v) {
    std::array<std::uint32_t, 6> k{};
    std::memcpy(k.data(), &o.positions[3 * std::size_t(v)], 3 * sizeof(float));
    if (normals) std::memcpy(k.data() + 3, &o.normals[3 * std::size_t(v)], 3 * sizeof(float));
    return k;
  };
  std::vector<std::uint32_t> order(nv);
  for (std::size_t v = 0; v < nv; ++v) order[v] = std::uint32_t(v);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  // first[v]: the first vertex equal to v (the head of its run in `order`).
  std::vector<std::uint32_t> first(nv);
  for (std::size_t i = 0; i < nv;) {
    std::size_t j = i + 1;
    while (j < nv && key(order[j]) == key(order[i])) ++j;
    for (std::size_t k = i; k < j; ++k) first[order[k]] = order[i];
    i = j;
  }
  bool unique = true;
  for (std::size_t v = 0; v < nv && unique; ++v) unique = first[v] == v;
  if (unique) return;
  order.clear(), order.shrink_to_fit();
  // The new number of each kept vertex, in order; every other takes its first's.
  std::uint32_t kept = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    if (first[v] == v) {
      std::copy_n(o.positions.begin() + std::ptrdiff_t(3 * v), 3, o.positions.begin() + std::ptrdiff_t(3 * std::size_t(kept)));
      if (normals) std::copy_n(o.normals.begin() + std::ptrdiff_t(3 * v), 3, o.normals.begin() + std::ptrdiff_t(3 * std::size_t(kept)));
      first[v] = kept++;
    } else {
      first[v] = first[first[v]];
    }
  }
  o.positions.resize(3 * std::size_t(kept)), o.positions.shrink_to_fit();
  if (normals) o.normals.resize(3 * std::size_t(kept)), o.normals.shrink_to_fit();
  for (auto& i : o.indices)
    if (i < nv) i = first[i];  // an index out of range stays out of range (the caller rejects it)
}

void readAssimp(const std::string& path, ReadResult& out) {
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
        out.badAt[0] = p.x, out.badAt[1] = p.y, out.badAt[2] = p.z;
        return;
      }
    }
  }
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene) {
    out.status = ReadResult::CannotProcess, out.error = importer.GetErrorString();
    return;
  }
  out.meshes.resize(scene->mNumMeshes);
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    aiMesh* m = scene->mMeshes[mi];
    Mesh& o = out.meshes[mi];
    if (m->mMaterialIndex < scene->mNumMaterials) o.material = scene->mMaterials[m->mMaterialIndex]->GetName().C_Str();
    o.positions.reserve(3 * std::size_t(m->mNumVertices));
    if (m->HasNormals()) o.normals.reserve(3 * std::size_t(m->mNumVertices));
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      o.positions.insert(o.positions.end(), {m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z});
      if (m->HasNormals()) o.normals.insert(o.normals.end(), {m->mNormals[v].x, m->mNormals[v].y, m->mNormals[v].z});
    }
    o.faceSizes.reserve(m->mNumFaces);
    o.indices.reserve(3 * std::size_t(m->mNumFaces));
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      o.faceSizes.push_back(face.mNumIndices);
      o.indices.insert(o.indices.end(), face.mIndices, face.mIndices + face.mNumIndices);
    }
    // This mesh's copy is made: free assimp's before the next (a face costs assimp ~48 bytes).
    delete[] m->mFaces, m->mFaces = nullptr, m->mNumFaces = 0;
    delete[] m->mVertices, m->mVertices = nullptr;
    delete[] m->mNormals, m->mNormals = nullptr;
    m->mNumVertices = 0;
    joinIdenticalVertices(o);
  }
}

bool readObj(const std::string& path, ReadResult& out) {
  if (!readObjCommon(path, out)) return false;
  if (out.status == ReadResult::Ok) joinIdenticalVertices(out.meshes.front());
  return true;
}

void read(const std::string& path, ReadResult& out) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".obj" || !readObj(path, out)) readAssimp(path, out);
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

void skinNode(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, SkinResult& out,
              std::vector<std::vector<std::pair<std::uint32_t, float>>>& weights) {
  const aiMatrix4x4 global = parent * node->mTransformation;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[k]];
    if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const auto base = static_cast<std::uint32_t>(out.mesh.positions.size() / 3);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = global * m->mVertices[v];
      out.mesh.positions.insert(out.mesh.positions.end(), {p.x, p.y, p.z});
    }
    weights.resize(base + m->mNumVertices);
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      out.mesh.faceSizes.push_back(face.mNumIndices);
      for (unsigned i = 0; i < face.mNumIndices; ++i) out.mesh.indices.push_back(base + face.mIndices[i]);
    }
    for (unsigned b = 0; b < m->mNumBones; ++b) {
      const aiBone* bone = m->mBones[b];
      const std::string name(bone->mName.C_Str());
      std::uint32_t j = 0;
      while (j < out.jointNames.size() && out.jointNames[j] != name) ++j;
      if (j == out.jointNames.size()) {
        out.jointNames.push_back(name);
        aiMatrix4x4 inv = bone->mOffsetMatrix;
        inv.Inverse();
        const aiMatrix4x4 bind = global * inv;
        for (unsigned r = 0; r < 4; ++r)
          for (unsigned c = 0; c < 4; ++c) out.jointBind.push_back(double(bind[r][c]));
      }
      for (unsigned w = 0; w < bone->mNumWeights; ++w)
        weights[base + bone->mWeights[w].mVertexId].push_back({j, bone->mWeights[w].mWeight});
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) skinNode(scene, node->mChildren[c], global, out, weights);
}

void readSkin(const std::string& path, SkinResult& out) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE)) {
    out.status = ReadResult::CannotRead, out.error = importer.GetErrorString();
    return;
  }
  std::vector<std::vector<std::pair<std::uint32_t, float>>> weights;
  skinNode(scene, scene->mRootNode, aiMatrix4x4(), out, weights);
  out.weightStart.push_back(0);
  for (const auto& w : weights) {
    for (const auto& [j, v] : w) out.weightJoint.push_back(j), out.weightValue.push_back(v);
    out.weightStart.push_back(static_cast<std::uint32_t>(out.weightJoint.size()));
  }
}

const Plugin kPlugin{kPluginAbi, &read, &write, &readSkin, &readAssimp, &readObj};

}  // namespace

}  // namespace glint::scenes::assimp_io

extern "C" __attribute__((visibility("default"))) const void* glint_scenes_assimp_plugin() {
  return &glint::scenes::assimp_io::kPlugin;
}
