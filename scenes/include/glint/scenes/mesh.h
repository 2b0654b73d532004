#pragma once
// Triangle meshes as scenes/ hands them on: vertex positions (metres once built), triangles
// wound counter-clockwise seen from outside (the geometric normal (b-a)x(c-a) points out),
// optional per-vertex normals (smooth shading; empty = flat).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "glint/optics/vec.h"

namespace glint::scenes {

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Vec3> normals;  // per vertex, or empty
  // The file's material parts: partNames[part[t]] is the name (in the file: glTF, OBJ/MTL,
  // PLY) of triangle t's material; both empty for built-in shapes.
  std::vector<std::uint32_t> part;
  std::vector<std::string> partNames;

  double area() const;
  // Area-weighted centroid of the surface.
  Vec3 surfaceCentroid() const;
  Vec3 bboxMin() const;
  Vec3 bboxMax() const;
  Vec3 triangleNormal(std::size_t t) const;  // unit geometric normal
  std::string toString() const;
};

}  // namespace glint::scenes
