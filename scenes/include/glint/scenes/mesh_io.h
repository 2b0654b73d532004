#pragma once
// Mesh import and export through assimp (assimp stays inside scenes/).
#include <string>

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

// Export through assimp's exporter; the format follows the extension: .obj, .stl (ASCII),
// .ply, .glb, .gltf. Throws InputError for an unknown extension or a failed write.
void exportMesh(const TriangleMesh& mesh, const std::string& path);

}  // namespace glint::scenes
