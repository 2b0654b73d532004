#pragma once
// The two 24-faced reflectors of ../shared/papers/000, Section X.B, Fig. 12, built exactly
// as polar duals (Catalan solids) of uniform polyhedra:
//   trapezoidal (deltoidal) icositetrahedron = dual of the rhombicuboctahedron
//       (26 vertices, 24 kite faces, 48 edges),
//   pentagonal icositetrahedron = dual of the snub cube
//       (38 vertices, 24 pentagonal faces, 60 edges; chiral, this is the dextro form of
//        the snub cube vertex set given in the .cpp).
// Each face is the polar plane of one primal vertex, hence exactly planar; the solid is
// scaled to circumradius 1 (the largest vertex distance from the centre).
#include <cstdint>
#include <vector>

#include "glint/scenes/mesh.h"

namespace glint::scenes {

enum class Polyhedron { TrapezoidalIcositetrahedron, PentagonalIcositetrahedron };

struct PolyhedronGeometry {
  std::vector<Vec3> vertices;
  std::vector<std::vector<std::uint32_t>> faces;  // counter-clockwise seen from outside
  std::vector<Vec3> faceNormals;                  // unit, outward
};

// Unit circumradius.
const PolyhedronGeometry& polyhedron(Polyhedron which);
// Fan-triangulated mesh scaled to the circumradius, flat shading.
TriangleMesh polyhedronMesh(Polyhedron which, double circumradius);
// The angle between the normals of two faces that share an edge (pi minus the dihedral
// angle). All edges of these Catalan solids give the same angle; this is what the cone
// material's half_angle_deg = "auto" uses (000, Section X.B).
double adjacentFaceNormalAngle(Polyhedron which);

}  // namespace glint::scenes
