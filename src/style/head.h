#pragma once
// The head: the built-in procedural head (cranium and neck), or an OBJ mesh, and the
// collision ellipsoid fitted just inside it.

#include "core/mesh.h"
#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

/// Radii of the built-in cranium, an ellipsoid centred at the origin (x left-right,
/// y up, z toward the face), metres.
inline const Vec3 kCraniumRadii{0.078f, 0.090f, 0.096f};

/// The built-in head: the cranium ellipsoid as a latitude-longitude triangle mesh
/// (`rings` × 2·`rings` quads) and a neck cylinder below it.
TriangleMesh proceduralHead(int rings = 32);

/// An ellipsoid just inside the cranium part of `mesh` (the vertices above the lower
/// 40 % of its height): centred on their bounds, axis-aligned, shrunk until no vertex of
/// its upper half lies inside it.
void fitInnerEllipsoid(const TriangleMesh& mesh, Vec3& center, Vec3& radii);

/// The model's head from the scene: `obj` is the mesh read from head.mesh (already
/// scaled and offset), or nullptr for the built-in head.
Head buildHead(const HeadDesc& desc, const TriangleMesh* obj);

}  // namespace hairlod::style
