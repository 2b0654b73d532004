// assimp's import and export, the only code of glint that links assimp: built as the
// plugin libglint_scenes_assimp.so, opened with dlopen the first time a mesh file is read
// or written (mesh_io.cpp; glint/optics/plugin.h), so scenes without meshes start without
// mapping assimp. Plain data only crosses the boundary.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace glint::scenes::assimp_io {

// One mesh of a file, as assimp gives it: xyz triples, normals (xyz triples, or empty when
// the mesh has none), faces as their index counts and the indices one after another.
struct Mesh {
  std::vector<float> positions, normals;
  std::vector<std::uint32_t> faceSizes, indices;
  std::string material;  // the name of the mesh's material in the file ("" when it has none)
};

struct ReadResult {
  enum Status { Ok, CannotRead, NonFinite, CannotProcess } status = Ok;
  std::string error;                            // assimp's message (CannotRead, CannotProcess)
  std::size_t badMesh = 0, badVertex = 0;       // the first non-finite vertex of the raw file (NonFinite)
  double badAt[3] = {0, 0, 0};                  // its coordinates, as read
  std::size_t badLine = 0;                      // an OBJ file's 1-based line of it (streaming reader), else 0
  std::string badText;                          // that line (at most 80 characters)
  std::vector<Mesh> meshes;                     // triangulated, node transforms applied (Ok)
  bool streamed = false;                        // read by the streaming OBJ reader (obj_reader.h), not by assimp
};

// A skinned mesh in its bind pose: the meshes joined, positions in world space exactly as
// read() gives them (each mesh by its node's global transform), per-vertex joint weights
// (compressed rows: weightStart[v] .. weightStart[v + 1] index weightJoint / weightValue),
// and every bone's bind-pose global transform (the mesh node's global transform times the
// inverse of the bone's offset matrix), row-major 4 x 4.
struct SkinResult {
  ReadResult::Status status = ReadResult::Ok;
  std::string error;
  Mesh mesh;
  std::vector<std::string> jointNames;
  std::vector<double> jointBind;  // 16 per joint
  std::vector<std::uint32_t> weightStart, weightJoint;
  std::vector<float> weightValue;
};

struct Plugin {
  int abi;
  // Reads `path` with no post-processing, checks every raw vertex is finite, then applies
  // aiProcess_Triangulate | PreTransformVertices | SortByPType, and joins the vertices equal
  // bit for bit in position and normal (numbered by first occurrence). An OBJ file of the
  // common form is read by the streaming reader instead (obj_reader.h), with the same result.
  void (*read)(const std::string& path, ReadResult& out);
  // Exports `mesh` (triangles) as assimp's `format` ("obj", "stl", "ply", "glb2", "gltf2")
  // to `file`, then re-imports it and returns the number of faces read back, or -1 with
  // assimp's message in error when the export fails.
  long (*write)(const Mesh& mesh, const std::string& format, const std::string& file, std::string& error);
  // Reads `path` with its skin (aiProcess_Triangulate | JoinIdenticalVertices | SortByPType,
  // the node transforms applied here as PreTransformVertices applies them).
  void (*readSkin)(const std::string& path, SkinResult& out);
  // read() with assimp's importer for every format (the streaming OBJ reader's reference).
  void (*readAssimp)(const std::string& path, ReadResult& out);
  // read() with the streaming OBJ reader alone: false, with `out` untouched, for a file it
  // leaves to assimp.
  bool (*readObj)(const std::string& path, ReadResult& out);
};
inline constexpr int kPluginAbi = 4;
inline constexpr const char* kPluginSymbol = "glint_scenes_assimp_plugin";

const Plugin& plugin();

}  // namespace glint::scenes::assimp_io
