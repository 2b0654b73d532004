// libFuzzer harness: the streaming OBJ reader (scenes/src/obj_reader.h) on arbitrary bytes,
// against assimp's own importer. Whenever the reader accepts a file, the two must give the
// same meshes bit for bit (the process aborts otherwise). The files it leaves to assimp are
// not read here: assimp's importer on malformed files is assimp's (it leaks on some).
// Inputs naming a material library are skipped: the reader hands that name to assimp as the
// file gives it, and what assimp then opens is assimp's business.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "assimp_io.h"

using namespace std::string_literals;

using glint::scenes::assimp_io::ReadResult;
using glint::scenes::assimp_io::plugin;

namespace {

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

bool same(const ReadResult& a, const ReadResult& b) {
  if (a.status != b.status || a.meshes.size() != b.meshes.size()) return false;
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    const auto &x = a.meshes[i], &y = b.meshes[i];
    if (!sameBits(x.positions, y.positions) || !sameBits(x.normals, y.normals) || x.faceSizes != y.faceSizes ||
        x.indices != y.indices || x.material != y.material)
      return false;
  }
  return true;
}

// An input whose first byte is 0x01 spells a file of OBJ lines, one line per byte (its low bits
// pick the line, its high bits the line end), after four vertices, a normal and a texture
// coordinate: most such files are of the reader's form or one line away from it, which raw
// bytes seldom are. Any other input is the file itself.
std::string spell(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || data[0] != 1) return std::string(reinterpret_cast<const char*>(data), size);
  static const std::string line[] = {
      "f 1 2 3", "f 4 3 2", "f 1//1 2//1 3//1", "f 1/1 2/1 3/1", "f 1/1/1 2/1/1 3/1/1", "f\t2 3\t4", "v 0.5 -0 1e-3",
      "v -0.0 0 0", "v 1. +2 0.1234567890123456789", "vn 0 0 -1", "vt 0.5 0.5", "vt 1 0 0", "s 1", "s off", "o a", "g b", "g",
      "usemtl skin", "usemtl", "# c", "", " ", "\t", "f 1 2 3 4", "l 1 2", "p 1", "f -1 -2 -3", "f 01 2 3", "f 1 2 9",
      "f 1//2 2//1 3//1", "v 1e39 0 0", "v 1 2", "v 1 2 3 4", "v 1 2 3 0.5 0.5 0.5", "v .5 1 1", "f 1 2 3 # c", " v 1 1 1",
      "f 1 2 \\", "v 1 2 3\0v 4 4 4"s, "v 1 2 3\f", "f 1 2 3\v", "vp 1", "v nan 0 0", "v 1,5 0 0", "\xEF\xBB\xBFv 0 0 0"};
  static const char* end[] = {"\n", "\r\n", "\r", "\n\n"};
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\nvt 0 0\n";
  for (std::size_t i = 1; i < size; ++i) {
    const std::size_t n = std::size(line);
    text += line[data[i] % n];
    text += end[(data[i] / n) % std::size(end)];
  }
  return text;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      (std::filesystem::temp_directory_path() / ("glint-fuzz-obj-" + std::to_string(::getpid()) + ".obj")).string();
  const std::string text = spell(data, size);
  if (text.find("mtllib") != std::string::npos) return 0;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  ReadResult ours;
  if (!plugin().readObj(path, ours)) return 0;
  ReadResult ref;
  plugin().readAssimp(path, ref);
  if (!same(ours, ref)) {
    std::fprintf(stderr, "fuzz_obj: the streaming reader and assimp differ on this file\n");
    std::abort();
  }
  return 0;
}
