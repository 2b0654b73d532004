// Mesh import/export through assimp: OBJ, STL, PLY, glTF/GLB round trips; the hand asset.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "glint/optics/error.h"
#include "glint/scenes/mesh_io.h"
#include "glint/scenes/polyhedra.h"
#include "glint/scenes/shapes.h"
#include "test_util.h"

using namespace glint;
using namespace glint::scenes;
namespace fs = std::filesystem;

namespace {
fs::path tmpDir() {
  const fs::path d = fs::temp_directory_path() / ("glint_test_mesh_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(MeshIo, RoundTripEveryFormat) {
  const TriangleMesh shapes[] = {icosphere(0.01, 2), polyhedronMesh(Polyhedron::PentagonalIcositetrahedron, 0.02),
                                 discMesh(0.05, 32)};
  for (const auto& src : shapes)
    for (const char* ext : {".obj", ".stl", ".ply", ".glb", ".gltf"}) {
      const fs::path p = tmpDir() / (std::string("shape") + ext);
      const auto files = exportMeshFiles(src, p.string());
      ASSERT_EQ(files.front().first, p.filename().string());
      if (std::string(ext) == ".gltf") {
        EXPECT_EQ(files.size(), 2u) << "the .gltf and its .bin buffer";
      }
      for (const auto& [name, bytes] : files) std::ofstream(p.parent_path() / name, std::ios::binary) << bytes;
      const TriangleMesh back = loadMesh(p.string(), "");
      EXPECT_EQ(back.triangles.size(), src.triangles.size()) << ext;
      EXPECT_TRUE(test::relNear(back.area(), src.area(), 1e-5)) << ext;
      EXPECT_NEAR((back.bboxMax() - src.bboxMax()).norm(), 0.0, 1e-7) << ext;
      // Orientation survives: the signed volume keeps its sign.
      double v1 = 0, v2 = 0;
      for (const auto& t : src.triangles) v1 += src.vertices[t[0]].dot(src.vertices[t[1]].cross(src.vertices[t[2]]));
      for (const auto& t : back.triangles) v2 += back.vertices[t[0]].dot(back.vertices[t[1]].cross(back.vertices[t[2]]));
      EXPECT_TRUE(test::relNear(v2, v1, 1e-4)) << ext;
    }
}

TEST(MeshIo, CornersEqualInPositionAndNormalAreOneVertex) {
  // An OBJ lists each face's corners by index; assimp's importer gives every corner its own
  // vertex. Corners equal bit for bit in position and normal come back as one vertex,
  // numbered in the order they first appear; corners that differ in either stay apart.
  const fs::path d = tmpDir();
  std::ofstream(d / "quad.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
  const TriangleMesh quad = loadMesh((d / "quad.obj").string(), "");
  ASSERT_EQ(quad.vertices.size(), 4u);
  ASSERT_EQ(quad.triangles.size(), 2u);
  EXPECT_EQ(quad.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(quad.triangles[1], (std::array<std::uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(quad.vertices[3], Vec3(0, 1, 0));
  // The same corner (0, 0, 0) with two normals: two vertices.
  std::ofstream(d / "crease.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvn 1 0 0\n"
                                     "f 1//1 2//1 3//1\nf 1//2 3//2 4//2\n";
  EXPECT_EQ(loadMesh((d / "crease.obj").string(), "").vertices.size(), 6u);
  // A smooth icosphere through OBJ: its own vertex count, every triangle on its corners.
  const TriangleMesh src = icosphere(0.01, 2);
  const fs::path p = d / "smooth.obj";
  for (const auto& [name, bytes] : exportMeshFiles(src, p.string())) std::ofstream(d / name, std::ios::binary) << bytes;
  const TriangleMesh back = loadMesh(p.string(), "");
  EXPECT_EQ(back.vertices.size(), src.vertices.size());
  ASSERT_EQ(back.triangles.size(), src.triangles.size());
  for (std::size_t t = 0; t < src.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR((back.vertices[back.triangles[t][std::size_t(k)]] - src.vertices[src.triangles[t][std::size_t(k)]]).norm(), 0.0, 1e-7);
    }
}

TEST(MeshIo, HandAssetInBindPose) {
  for (const char* side : {"left", "right"}) {
    const std::string path = builtinHandPath(side);
    ASSERT_TRUE(fs::exists(path)) << path << " missing: run scripts/fetch-assets.sh";
    const TriangleMesh m = loadMesh(path, "");
    EXPECT_EQ(m.triangles.size(), 2314u) << side;
    const Vec3 ext = m.bboxMax() - m.bboxMin();
    std::cout << side << " hand extent " << toString(ext) << " m\n";
    // "About 21 cm long": its longest extent, in metres (glTF's unit).
    EXPECT_GT(ext.maxCoeff(), 0.17);
    EXPECT_LT(ext.maxCoeff(), 0.25);
  }
}

TEST(MeshIo, BadFilesAreInputErrors) {
  const fs::path d = tmpDir();
  {
    std::ofstream(d / "garbage.obj") << "this is not a mesh\n";
  }
  {
    std::ofstream(d / "empty.obj") << "# nothing\n";
  }
  {
    // Binary STL with one triangle whose third vertex has x = NaN.
    std::ofstream f(d / "nan.stl", std::ios::binary);
    const char header[80] = {};
    f.write(header, 80);
    const std::uint32_t n = 1;
    f.write(reinterpret_cast<const char*>(&n), 4);
    const float tri[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, std::numeric_limits<float>::quiet_NaN(), 1, 0};
    f.write(reinterpret_cast<const char*>(tri), sizeof tri);
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  {
    std::ofstream(d / "inf.obj") << "v 0 0 0\nv 1 0 0\nv 1e999 1 0\nf 1 2 3\n";
  }
  {
    std::ofstream(d / "degenerate.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n";
  }
  for (const char* name : {"garbage.obj", "empty.obj", "missing.obj"}) {
    try {
      loadMesh((d / name).string(), "scene.toml:3:8: object.mesh");
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("scene.toml:3:8: object.mesh"), std::string::npos) << e.what();
    }
  }
  // An OBJ file's line is named; another format's vertex by its coordinates.
  for (const auto& [name, where] : {std::pair{"nan.stl", "(nan, "}, std::pair{"inf.obj", "inf.obj:3 (\"v 1e999 1 0\")"}}) {
    try {
      loadMesh((d / name).string(), "w");
      ADD_FAILURE() << name << ": non-finite vertex accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("non-finite vertex"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    }
  }
  MeshLoadReport rep;
  const TriangleMesh m = loadMesh((d / "degenerate.obj").string(), "w", &rep);
  EXPECT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(rep.droppedDegenerate, 1u);
}
