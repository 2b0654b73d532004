#pragma once
// Analytic shapes and their tessellations.
#include <string>

#include "glint/scenes/mesh.h"

namespace glint::scenes {

// Icosphere: the icosahedron subdivided `level` times (20 * 4^level triangles), every vertex
// on the sphere of the given radius about the origin; smooth normals (exact sphere normals).
TriangleMesh icosphere(double radius, int level);

// Flat one-sided disc of the given radius in the plane z = 0, centred at the origin, facing
// -z (000, Fig. 11's "reflecting disc"): a fan of `segments` triangles wound so that the
// geometric normal is -z.
TriangleMesh discMesh(double radius, int segments = 128);

// Path of the built-in hand asset ("left" or "right"): $GLINT_ASSETS/hands/SIDE.glb, else
// the build's asset folder (scripts/fetch-assets.sh).
std::string builtinHandPath(const std::string& side);

}  // namespace glint::scenes
