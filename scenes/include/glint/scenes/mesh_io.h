#pragma once
// Mesh import and export through assimp (assimp stays inside scenes/).
#include <string>
#include <utility>
#include <vector>

#include "glint/scenes/mesh.h"

namespace glint::scenes {

struct MeshLoadReport {
  std::size_t droppedDegenerate = 0;  // zero-area triangles removed
  std::size_t droppedNonTriangles = 0;  // points and lines in the file, ignored
};

// Load any format assimp reads, triangulated, with the node transforms applied
// (aiProcess_PreTransformVertices: a skinned mesh comes in its bind pose), in the file's
// own units. Keeps the file's normals when it has them. Errors (unreadable file, no
// triangles, NaN/Inf vertices) are InputErrors prefixed with `where` (e.g.
// "scene.toml:20:8: object.mesh").
TriangleMesh loadMesh(const std::string& path, const std::string& where, MeshLoadReport* report = nullptr);

// The files of `mesh` in the format of `path`'s extension (.obj, .stl (ASCII), .ply, .glb,
// .gltf), as (file name, bytes): the file named like `path`, then any file it refers to (an
// .obj's .mtl, a .gltf's .bin). assimp exports into a private temporary folder; the files are
// read back and re-imported to check that they hold every triangle, so the caller writes
// the bytes with its own checked writer. InputError for an unknown extension;
// std::runtime_error when the export fails or does not read back.
std::vector<std::pair<std::string, std::string>> exportMeshFiles(const TriangleMesh& mesh, const std::string& path);

}  // namespace glint::scenes
