// The streaming OBJ reader (scenes/src/obj_reader.h) against its reference, assimp's own OBJ
// importer with the same post-processing (assimp_io::Plugin::readAssimp), on random files:
// the same vertices bit for bit, in the same order, the same triangles and the same material
// name; and every file outside the reader's form is left to assimp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "assimp_io.h"

namespace fs = std::filesystem;
using glint::scenes::assimp_io::Mesh;
using glint::scenes::assimp_io::ReadResult;
using glint::scenes::assimp_io::plugin;

namespace {

// A folder of the test's own (with a material library), removed afterwards.
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("glint_test_obj_" + std::to_string(::getpid()));
  TempDir() {
    fs::create_directories(path);
    std::ofstream(path / "lib.mtl") << "newmtl skin\nKd 0.6 0.5 0.4\nnewmtl metal\nKd 0.9 0.9 0.9\n";
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

// Empty when the two results are the same, else what differs.
std::string difference(const ReadResult& a, const ReadResult& b) {
  if (a.status != b.status) return "status " + std::to_string(a.status) + " vs " + std::to_string(b.status);
  if (a.meshes.size() != b.meshes.size()) return "meshes " + std::to_string(a.meshes.size()) + " vs " + std::to_string(b.meshes.size());
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    const Mesh &x = a.meshes[i], &y = b.meshes[i];
    if (!sameBits(x.positions, y.positions)) return "positions of mesh " + std::to_string(i);
    if (!sameBits(x.normals, y.normals)) return "normals of mesh " + std::to_string(i);
    if (x.faceSizes != y.faceSizes || x.indices != y.indices) return "faces of mesh " + std::to_string(i);
    if (x.material != y.material) return "material \"" + x.material + "\" vs \"" + y.material + "\"";
  }
  return "";
}

// A random OBJ file of the reader's form: numbers spelt in many ways (some equal values spelt
// differently, -0 beside 0), repeated vertices, the four corner forms, naming lines among the
// vertex lines before the first face, vertices after the faces, CRLF or LF, tabs, comments.
std::string commonObj(std::mt19937& g) {
  auto pick = [&](int n) { return int(std::uniform_int_distribution<int>(0, n - 1)(g)); };
  static const char* spelt[] = {"0", "-0", "0.0", "-0.0", "1", "1.", "1.0", "+1.5", "-2.25", "1E-3", "0.001", "2.50000000000000000001",
                                "123456789012.5", "3.14159265358979", "-7e2", "6.02e+23", "1.17549435e-38"};
  std::vector<std::string> pool;
  for (int i = 0; i < 6; ++i) pool.push_back(spelt[pick(int(std::size(spelt)))]);
  auto number = [&] {
    char buf[64];
    const double x = std::uniform_real_distribution<double>(-3, 3)(g);
    switch (pick(5)) {
      case 0: return pool[std::size_t(pick(int(pool.size())))];
      case 1: std::snprintf(buf, sizeof buf, "%.9g", x); break;
      case 2: std::snprintf(buf, sizeof buf, "%.3f", x); break;
      case 3: std::snprintf(buf, sizeof buf, "%.7e", x); break;
      default: std::snprintf(buf, sizeof buf, "%d", pick(11) - 5); break;
    }
    return std::string(buf);
  };
  const std::string eol = pick(3) == 0 ? "\r\n" : "\n";
  const char* sep[] = {" ", "\t", "  "};
  auto vec = [&](const char* key, int n) {
    std::string s = key;
    for (int i = 0; i < n; ++i) s += sep[pick(3)] + number();
    return s + eol;
  };
  const int form = pick(4), nv = 3 + pick(30), nn = 1 + pick(10), nt = 1 + pick(5);
  static const char* naming[] = {"mtllib lib.mtl", "mtllib missing.mtl", "o thing", "g part", "g", "usemtl skin", "usemtl metal",
                                 "usemtl nothere", "usemtl skin  ", "s 1", "s off"};
  std::vector<std::string> head;
  for (int i = 0; i < nv; ++i) head.push_back(vec("v", 3));
  for (int i = 0; i < ((form & 2) || pick(2) ? nn : 0); ++i) head.push_back(vec("vn", 3));
  for (int i = 0; i < ((form & 1) || pick(3) == 0 ? nt : 0); ++i) head.push_back(vec("vt", 2 + pick(2)));
  for (int i = pick(4); i > 0; --i) head.insert(head.begin() + pick(int(head.size()) + 1), std::string(naming[pick(int(std::size(naming)))]) + eol);
  for (int i = pick(3); i > 0; --i) head.insert(head.begin() + pick(int(head.size()) + 1), pick(2) ? "# a comment" + eol : eol);
  // Convex quadrilaterals (perturbed rectangles, tilted out of their plane a little), each
  // of its own four vertices after the others.
  const int nq = pick(2) ? pick(6) : 0;
  std::vector<std::string> quadV;
  for (int q = 0; q < nq; ++q) {
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    const double x0 = u(g) * 10, y0 = u(g) * 10, w = 0.5 + std::abs(u(g)) * 10, h = 0.5 + std::abs(u(g)) * 10;
    const double xy[4][2] = {{x0, y0}, {x0 + w, y0}, {x0 + w, y0 + h}, {x0, y0 + h}};
    for (const auto& c : xy) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g", c[0] + u(g), c[1] + u(g), u(g));
      head.push_back(buf + eol);
    }
  }
  std::string s;
  for (const auto& l : head) s += l;
  const int nf = 1 + pick(40);
  for (int f = 0; f < nf + nq; ++f) {
    s += "f";
    const int q = f - nf, start = pick(4);  // a quadrilateral from any of its corners, in order
    for (int c = 0; c < (q >= 0 ? 4 : 3); ++c) {
      s += sep[pick(3)] + std::to_string(q >= 0 ? nv + 4 * q + (start + c) % 4 + 1 : 1 + pick(nv));
      if (form == 1) s += "/" + std::to_string(1 + pick(nt));
      if (form == 2) s += "//" + std::to_string(1 + pick(nn));
      if (form == 3) s += "/" + std::to_string(1 + pick(nt)) + "/" + std::to_string(1 + pick(nn));
    }
    s += (pick(4) == 0 ? " " : "") + eol;
    if (pick(8) == 0) s += "s " + std::to_string(pick(3)) + eol;
  }
  for (int i = pick(3); i > 0; --i) s += vec("v", 3);  // vertices after the faces that use none of them
  return s;
}

ReadResult readWith(void (*reader)(const std::string&, ReadResult&), const fs::path& p) {
  ReadResult r;
  reader(p.string(), r);
  return r;
}

}  // namespace

TEST(ObjReader, ReadsCommonFilesAsAssimpDoes) {
  const TempDir tmp;
  const fs::path& d = tmp.path;
  std::mt19937 g(20261221);
  for (int k = 0; k < 300; ++k) {
    const std::string text = commonObj(g);
    const fs::path p = d / "common.obj";
    std::ofstream(p, std::ios::binary) << text;
    const ReadResult ours = readWith(plugin().read, p), ref = readWith(plugin().readAssimp, p);
    ASSERT_TRUE(ours.streamed) << "file " << k << " was left to assimp:\n" << text;
    ASSERT_EQ(ref.status, ReadResult::Ok) << ref.error << "\n" << text;
    ASSERT_FALSE(ref.streamed);
    ASSERT_EQ(difference(ours, ref), "") << "file " << k << ":\n" << text;
  }
}

TEST(ObjReader, LeavesEveryOtherFileToAssimp) {
  const TempDir tmp;
  const fs::path& d = tmp.path;
  const std::string v = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
  using namespace std::string_literals;
  const std::string others[] = {
      "v 0.3 0.3 0\nf 1 2 5 4\n",          // a concave quadrilateral
      "v 1 1 1e-9\nf 1 2 3 5\n",           // a quadrilateral with two corners 1e-9 apart
      "f 1 2 3 4 4\n",                    // a polygon of five corners
      "f -4 -3 -2\n",                     // relative indices
      "f 1 2 3\nl 1 2\n",                 // a line
      "f 1 2 3\nusemtl skin\nf 1 3 4\n",  // a second material after the first face
      "f 1 2 3\ng other\nf 1 3 4\n",      // a second group
      "f 1 2 5\n",                        // an index out of range (assimp reports it)
      "f 1 2 5\nv 2 2 2\n",               // an index of a vertex below the face
      "f 01 2 3\n",                       // a leading zero
      "v 1 2\nf 1 2 3\n",                 // two components
      "v 1 2 3 0.5 0.5 0.5\nf 1 2 3\n",   // a vertex colour
      "f 1 2 \\\n3\n",                    // a continued line
      "vn 0 0 1\nf 1/1 2/1 3/1\n",        // a texture index with no texture coordinates
      "vn 0 0 1\nf 1//1 2 3\n",           // corners of two forms
      "vn 0 0 1\nf 1//1 2//1 3//2\n",     // a normal index out of range
      "  v 1 1 1\nf 1 2 3\n",             // an indented line (assimp skips it)
      "f 1 2 3 # a comment\n",            // a comment after a face
      "v .5 0 0\nf 1 2 3\n",              // a number without an integer part
      "vp 0.5\nf 1 2 3\n",                // a parameter-space vertex
      "# a\0v 9 9 9\nv 5 5 5\nf 1 2 5\n"s,  // a NUL: assimp ends the comment there (vertex 5 is 9 9 9)
      "f 1 2 3\f\n",                      // a form feed: the same
  };
  for (const std::string& tail : others) {
    const fs::path p = d / "other.obj";
    std::ofstream(p, std::ios::binary) << v << tail;
    const ReadResult ours = readWith(plugin().read, p), ref = readWith(plugin().readAssimp, p);
    EXPECT_FALSE(ours.streamed) << tail;
    EXPECT_EQ(difference(ours, ref), "") << tail;
  }
  // A file with a byte-order mark, one of no faces at all, one of under 16 bytes.
  for (const std::string& text : {"\xEF\xBB\xBF" + v + "f 1 2 3\n", v, "v 0 0 0\nf 1 1 1"s}) {
    const fs::path p = d / "other.obj";
    std::ofstream(p, std::ios::binary) << text;
    EXPECT_FALSE(readWith(plugin().read, p).streamed) << text;
  }
}

TEST(ObjReader, ReadsTheExportersOwnFiles) {
  // glint's OBJ export (assimp's exporter: mtllib, usemtl, v, vn and v//n faces) is of the
  // reader's form.
  const TempDir tmp;
  const fs::path& d = tmp.path;
  const fs::path p = d / "exported.obj";
  std::ofstream(p) << "mtllib lib.mtl\n# 3 vertex positions\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\nvn 0 0 1\nusemtl skin\nf  1//1 2//1 3//1\n";
  const ReadResult ours = readWith(plugin().read, p), ref = readWith(plugin().readAssimp, p);
  ASSERT_TRUE(ours.streamed);
  EXPECT_EQ(difference(ours, ref), "");
  ASSERT_EQ(ours.meshes.size(), 1u);
  EXPECT_EQ(ours.meshes[0].material, "skin");
  EXPECT_EQ(ours.meshes[0].positions.size(), 9u);
}

TEST(ObjReader, CutsAConvexQuadrilateralAsAssimpDoes) {
  // The unit square from its third corner: assimp's triangulation cuts it along the diagonal
  // from the face's first corner.
  const TempDir tmp;
  const fs::path p = tmp.path / "quad.obj";
  std::ofstream(p) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 3 4 1 2\n";
  const ReadResult ours = readWith(plugin().read, p), ref = readWith(plugin().readAssimp, p);
  ASSERT_TRUE(ours.streamed);
  EXPECT_EQ(difference(ours, ref), "");
  ASSERT_EQ(ours.meshes.size(), 1u);
  EXPECT_EQ(ours.meshes[0].indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
}

TEST(ObjReader, NamesTheLineOfANonFiniteVertexAFaceUses) {
  // A vertex that overflows a float or is spelt as fast_atof's nan / inf: assimp imports only
  // the vertices faces use, so an unused one changes nothing; a used one is the file's error,
  // named by its line (CRLF counted as one line end).
  const TempDir tmp;
  const fs::path p = tmp.path / "bad.obj";
  struct Case {
    std::string text;
    std::size_t line;  // 0: no error
    std::string lineText;
  };
  const Case cases[] = {
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1e50 0 0\nf 1 2 3\n", 0, ""},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1e50 0 0\nf 1 2 3\nf 1 2 4\n", 4, "v 1e50 0 0"},
      {"v 0 0 0\r\nv 1 0 0\r\n# c\r\nv nan 0 1\r\nv 0 1 0\r\nf 1 2 4\r\nf 1 3 4\r\n", 4, "v nan 0 1"},
      {"v 0 0 0\nv -INF 0 0\nv 0 1 0\nv 1 +Infinity 0\nf 1 4 3\nf 1 2 3\n", 2, "v -INF 0 0"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt nan 0\nf 1/1 2/1 3/1\n", 0, ""},
  };
  for (const Case& c : cases) {
    std::ofstream(p, std::ios::binary) << c.text;
    const ReadResult ours = readWith(plugin().read, p), ref = readWith(plugin().readAssimp, p);
    if (c.line == 0) {
      EXPECT_TRUE(ours.streamed) << c.text;
      EXPECT_EQ(ref.status, ReadResult::Ok) << c.text;
      EXPECT_EQ(difference(ours, ref), "") << c.text;
    } else {
      EXPECT_EQ(ref.status, ReadResult::NonFinite) << c.text;
      EXPECT_EQ(ours.status, ReadResult::NonFinite) << c.text;
      EXPECT_EQ(ours.badLine, c.line) << c.text;
      EXPECT_EQ(ours.badText, c.lineText) << c.text;
      EXPECT_FALSE(std::isfinite(ours.badAt[0] + ours.badAt[1] + ours.badAt[2])) << c.text;
    }
  }
}
