#pragma once
// Loading a triangle mesh (head, body) from a Wavefront OBJ file with tinyobjloader.

#include <string>

#include "core/mesh.h"

namespace hairlod::io {

/// Reads an OBJ; polygons are triangulated, all shapes merged into one vertex list (by
/// position index, nothing welded), and area-weighted vertex normals computed from the
/// triangles (normals in the file are per face corner and are ignored). Throws InputError
/// (file, "line N" or element, what was expected) for a missing, empty or malformed file,
/// no vertices or no faces, out-of-range indices, non-finite coordinates, or more than
/// 10 million vertices. tinyobjloader's warnings are not errors.
TriangleMesh readObjMesh(const std::string& path);

}  // namespace hairlod::io
