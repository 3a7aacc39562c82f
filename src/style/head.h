#pragma once
// The head: the built-in procedural head (cranium and neck), or an OBJ mesh, and the
// collision ellipsoid fitted just inside it; the optional body under it.

#include "core/mesh.h"
#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

/// Radii of the built-in cranium, an ellipsoid centred at the origin (x left-right,
/// y up, z toward the face), metres.
inline const Vec3 kCraniumRadii{0.078f, 0.090f, 0.096f};

/// The built-in head, one closed, consistently oriented (counter-clockwise outside)
/// 2-manifold, so that inside and outside are told by pseudo-normals everywhere:
///  - the cranium: the latitude-longitude ellipsoid (`rings` rows of 2·`rings` longitudes)
///    from the top pole (one vertex) down to row craniumLastRow(rings), latitude −45° when
///    `rings` is a multiple of 4 (the nearest row above it otherwise). Its triangles are the
///    full lat-long ellipsoid's first triangles, in the same order and at the same vertex
///    positions, so the scalp (and the roots sampled on it) is the same as the full ellipsoid's;
///  - a collar band from that row in and down to the top ring of the neck (1.2 cm lower);
///  - the neck, a tube of radius 0.052 m around x = 0, z = −0.012 with the same longitudes,
///    down to a radius above y = −0.22, closed by a hemisphere (5 rings and a fan round its
///    pole) reaching y = −0.22.
/// Vertex normals from computeNormals(). `rings` below 4 is taken as 4.
TriangleMesh proceduralHead(int rings = 32);

/// The last latitude row of the cranium in proceduralHead(rings): ⌊3·rings/4⌋.
inline int craniumLastRow(int rings) {
  return 3 * rings / 4;
}

/// The built-in body (BodyDesc::mesh "shoulders"): a closed, convex, counter-clockwise
/// outside slab with rounded edges (a superquadric) under the neck, y from −0.40 to −0.21 m,
/// x within ±0.20 m, z from −0.13 to 0.09 m, its flat top enclosing the neck's bottom end so
/// that hair falling down the back lands on it. 1520 triangles, world frame at rest.
TriangleMesh proceduralShoulders();

/// A latitude-longitude sphere of radius r around c (rings ≥ 2 rows from pole to pole, twice
/// as many columns; counter-clockwise outside, no normals): a simple head for tests and
/// hosts. Its facets lie within r·(1 − cos(π/rings)) inside the true sphere.
TriangleMesh sphereMesh(const Vec3& c, float r, int rings);

/// BodyDesc::mesh naming the built-in body.
inline constexpr const char* kBuiltInShoulders = "shoulders";

/// An ellipsoid just inside the cranium part of `mesh` (the vertices above the lower
/// 40 % of its height): centred on their bounds, axis-aligned, shrunk until no vertex of
/// its upper half lies inside it.
void fitInnerEllipsoid(const TriangleMesh& mesh, Vec3& center, Vec3& radii);

/// The model's head from the scene: `obj` is the mesh read from head.mesh (already
/// scaled and offset), or nullptr for the built-in head. The body: `body_obj` is the mesh
/// read from body.mesh when that names an OBJ (already scaled and offset, like the head's);
/// with body.mesh "shoulders" and no body_obj the built-in body, scaled and offset here;
/// otherwise none (Head::body empty).
Head buildHead(const HeadDesc& desc, const TriangleMesh* obj, const BodyDesc& body = {},
               const TriangleMesh* body_obj = nullptr);

}  // namespace hairlod::style
