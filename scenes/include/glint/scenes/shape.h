#pragma once
// The closed set of object shapes (docs/scene-format.md, "Shapes"). Each alternative carries
// its own parameters (metres, scale applied) and, in shape.cpp, its name, its tessellation,
// its reach along a direction and how the ray tracer represents it; the rest of glint asks
// these functions instead of switching on the shape. A new shape is an alternative here and
// its cases there.
#include <optional>
#include <string>
#include <variant>

#include <Eigen/Core>

#include "glint/optics/vec.h"
#include "glint/scenes/mesh.h"
#include "glint/scenes/polyhedra.h"

namespace glint::scenes {

// Analytic for the ray tracer (an exact user geometry); an icosphere for pictures and export.
struct Sphere {
  double radius_m = 0;
};
// Flat and one-sided (its back absorbs), facing -z before rotation (000 Fig. 11).
struct Disc {
  double radius_m = 0;
};
// An icositetrahedron of the given circumradius (polyhedra.h).
struct PolyhedronShape {
  Polyhedron kind = Polyhedron::TrapezoidalIcositetrahedron;
  double circumradius_m = 0;
};
// The triangles of the mesh file ObjectDesc names (mesh, mesh_units, pose, material_map).
struct MeshShape {};

using Shape = std::variant<Sphere, Disc, PolyhedronShape, MeshShape>;

// The scene file's name of a shape, and the shape of a name with its radius (metres;
// ignored for "mesh"); nullopt for an unknown name. shapeNames(): the names, for messages.
const char* shapeName(const Shape& s);
std::optional<Shape> shapeNamed(const std::string& name, double radius_m);
const std::string& shapeNames();

bool isMesh(const Shape& s);            // read from a file (not built in)
bool isAnalyticSphere(const Shape& s);  // the ray tracer's exact sphere
bool isOneSided(const Shape& s);        // its back absorbs (the disc)
bool isConvex(const Shape& s);          // no path meets it twice in a row (every built-in shape)
// The radius the scene gave: the sphere's or the disc's, the polyhedron's circumradius; 0 for
// a mesh.
double radiusOf(const Shape& s);
// The angle between adjacent face normals of a polyhedron (material half_angle_deg = "auto").
std::optional<double> adjacentFaceAngle(const Shape& s);
// A built-in shape's triangles about its centre (metres); `sphereLevel` is the icosphere's
// subdivision. A mesh has none here (buildObject loads it).
TriangleMesh tessellate(const Shape& s, int sphereLevel = 4);
// How far the shape, rotated by R, reaches from its reference point along the unit vector u:
// max over its points x of (R x) . u, x in the local frame (anchor at the origin). Exact for
// the analytic sphere (its radius) and for triangles (a linear function peaks at a vertex).
double reachAlong(const Shape& s, const TriangleMesh& local, const Eigen::Matrix3d& R, const Vec3& u);
// The radius of the smallest sphere about the reference point that holds the shape.
double boundingRadius(const Shape& s, const TriangleMesh& local);

}  // namespace glint::scenes
