#pragma once
// DistanceField: the signed distance to a mesh (negative inside) sampled on a uniform grid
// around it, for the fast head and body collision (`collision_surface: "field"`, what engines
// use); the exact collision queries the hierarchy (MeshBvh) instead, and keeps a coarse field
// only for the certain clearance bounds of its vertex values (segmentClearance).
//
// Built once from the mesh's hierarchy. A grid vertex within `band` of the surface takes its
// exact distance (MeshBvh::closestToPoint), signed by the pseudo-normal of the closest
// feature. A vertex farther than that takes ±band: + when a path of such far vertices joins
// it to the grid's boundary (a flood fill), − otherwise. On a closed mesh that is the true
// side: two neighbouring far vertices cannot lie on two sides of the surface, since the grid
// edge between them (shorter than 2·band) would cross it within band of one of them. (An open
// mesh lets the fill in through its holes: its inside reads as far outside.)
//
// Samples are trilinear in the vertices' distances, with the trilinear gradient as the
// outward direction. The trilinear value errs from the true distance by about h²·κ/8 where the
// surface is smooth (κ its curvature: 0.02 mm for a 4 mm grid on a 9 cm head) and more at
// edges and in creases (up to 0.2 h measured on the built-in head's jaw and neck, at most
// about h/2), so a field collision is approximate: the collision measures penetration
// against the true mesh all the same (collision.h).
//
// The grid spans the mesh's bounds and `band` around them; a point outside it is farther than
// band from the mesh and samples as +band. The spacing grows where the grid would need more
// than kMaxVertices. No allocation in queries; queries are const and may run from many
// threads at once.
#include <vector>

#include "collide/mesh_bvh.h"
#include "core/mesh.h"
#include "core/types.h"

namespace hairlod::collide {

class DistanceField {
 public:
  static constexpr int kMaxVertices = 1 << 22;

  /// Samples the signed distance to `mesh` (whose hierarchy is `bvh`) every `spacing` metres,
  /// exactly within `band` of the surface. An empty mesh gives an empty field.
  void build(const TriangleMesh& mesh, const MeshBvh& bvh, float spacing, float band);

  bool empty() const { return d_.empty(); }
  float spacing() const { return h_; }
  float band() const { return band_; }
  int vertexCount() const { return static_cast<int>(d_.size()); }

  /// The signed distance at p (the mesh's frame), trilinear, and its gradient (not unit;
  /// zero outside the grid, where the distance is +band; an empty field: +∞).
  float sample(const Vec3& p, Vec3& gradient) const;

  /// sample()'s value (without the gradient) at eight points at once: out[q] at (x[q], y[q],
  /// z[q]), to rounding the same.
  void sample8(const float* x, const float* y, const float* z, float* out) const;

  /// A certain lower bound of p's distance to the mesh where p is certainly outside, else 0:
  /// the most, over the corners v of p's cell that are outside, of D(v) − |p − v| (less a
  /// rounding allowance), where D(v) is the vertex's exact distance or, beyond band, band
  /// (which its distance is at least). No surface lies within D(v) of v, so a p nearer to v
  /// than that is on v's side, outside, and at least that far from the surface: exact
  /// reasoning on exact vertex values. Off the grid, p is outside the mesh's bounds, and its
  /// distance from them bounds its distance from the mesh. (On an open mesh "on v's side" is
  /// the topological truth, which the pseudo-normal's inside may contradict near the holes,
  /// as the clearance bounds of the exact collision may.)
  float clearance(const Vec3& p) const;

  /// A certain lower bound of segment a–b's distance to the mesh where the whole segment is
  /// certainly outside, else 0: the least clearance() at points along it at most
  /// kSegmentStep spacings apart (its ends included), less half their step (every point of
  /// the segment lies within that of one of them, and distance is 1-Lipschitz). It stops at
  /// the first point that brings the bound below `need`, returning that bound (below need,
  /// not the least).
  static constexpr float kSegmentStep = 2.0f;
  float segmentClearance(const Vec3& a, const Vec3& b, float need = 0.0f) const;

  /// The value stored at vertex (i, j, k): the exact signed distance within band, else ±band.
  float vertex(int i, int j, int k) const { return d_[index(i, j, k)]; }
  Vec3 vertexPosition(int i, int j, int k) const {
    return origin_ + h_ * Vec3(static_cast<float>(i), static_cast<float>(j), static_cast<float>(k));
  }
  int dimension(int axis) const { return n_[axis]; }

 private:
  // the cell (i, j, k) holding p and p in grid units f; false off the grid
  bool cellOf(const Vec3& p, int& i, int& j, int& k, Vec3& f) const;
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * n_[1] + j) * n_[0] + i;
  }

  Vec3 origin_{0, 0, 0};
  Vec3 lo_{0, 0, 0}, hi_{0, 0, 0};  // the mesh's bounds
  float h_ = 0.0f, inv_h_ = 0.0f, band_ = 0.0f;
  int n_[3] = {0, 0, 0};
  std::vector<float> d_;
};

}  // namespace hairlod::collide
