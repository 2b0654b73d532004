// A streaming reader for the common form of Wavefront OBJ, part of the assimp plugin
// (assimp_io.h). assimp's OBJ importer holds a heap object per face and then a vertex per
// face corner (about 300 bytes per triangle at its peak); this reader holds the file's vertex
// and normal arrays and three indices per triangle.
#pragma once

#include <string>

#include "assimp_io.h"

namespace glint::scenes::assimp_io {

// Reads `path` when every line of it is one of: blank; a comment; `v x y z`; `vn x y z`;
// `vt u v [w]`; `s ...`; `f` with three corners, or four of a clearly convex quadrilateral,
// of one form for the whole file (`v`, `v/t`, `v//n` or `v/t/n`, positive 1-based indices
// of lines above the face, every vn finite);
// or, before the first face only, `o`, `g`, `usemtl` and `mtllib` lines. The numbers are
// parsed by assimp's own fast_atof. A `v` with a NaN or an infinity that a face uses makes the
// result NonFinite, naming its line (badLine, badText); one no face uses is dropped, as assimp
// drops it. The mesh's material name is the one assimp gives the
// mesh of those naming lines over a stand-in triangle (the same material library found the
// same way). The result is what the assimp path of read() gives before joining vertices:
// one mesh, a vertex per distinct (position index, normal index) pair of the corners, in the
// order of their first corner (a quadrilateral cut along its first diagonal, as assimp's
// triangulation cuts a convex one), so joinIdenticalVertices numbers the vertices as it would on
// assimp's vertex per corner. Returns false, with `out` untouched, for any other file (the
// caller reads it with assimp, which then reports its own errors).
bool readObjCommon(const std::string& path, ReadResult& out);

}  // namespace glint::scenes::assimp_io
