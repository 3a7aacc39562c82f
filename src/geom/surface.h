#pragma once
// Subdivision surfaces for strips and clusters (paper §3.4, §3.5), as precomputed stencil
// tables built with OpenSubdiv Far.
//
// Control meshes. Vertex index = row · cols + col; row r is skeleton node r (0 at the root),
// rows = n ≥ 2. Each grid quad (r, c)–(r+1, c+1) is split along its (r, c)–(r+1, c+1)
// diagonal into the triangles
//   (r, c) (r, c+1) (r+1, c+1)   and   (r, c) (r+1, c+1) (r+1, c).
//  - Strip: cols = 2 (left, right control point beside each node), an open ribbon. Normals
//    (counter-clockwise winding) point along across × along, across = left → right,
//    along = root → tip.
//  - Cluster: cols = m ≥ 3 (a ring around each node), a tube closed around (col m−1 joins
//    col 0) and open at both ends. With each ring laid counter-clockwise around the
//    skeleton direction, the normals point outward.
//
// Scheme: Loop, with boundary edges and corners sharp (VTX_BOUNDARY_EDGE_AND_CORNER): the
// strip's long edges and the tube's end rings become cubic B-spline boundary curves. The
// strip's four corners (root and tip, both sides) are tagged infinitely sharp as well,
// because after the diagonal split only two of them are in a single triangle and would be
// kept as corners by the boundary rule alone; tagging all four keeps the ribbon symmetric.
//
// A table is the linear map from a control grid to the vertices of the mesh refined
// `depth` times, built once per (kind, rows, cols, depth) and applied to every strip or
// cluster of that shape each frame.

#include <cstdint>
#include <deque>
#include <vector>

namespace hairlod::geom {

enum class SurfaceKind : std::uint8_t { Strip, Cluster };

/// The deepest refinement a table may have: Loop quadruples the triangles per level.
constexpr int kMaxSurfaceDepth = 4;

/// The triangulated control grid of a strip or cluster (see the file comment).
struct SurfaceControlMesh {
  SurfaceKind kind = SurfaceKind::Strip;
  int rows = 0, cols = 0;
  std::vector<std::uint32_t> triangles;  // (3 · triangles) control point indices
  std::vector<int> sharp_corners;        // control points tagged as infinitely sharp corners
};

/// The control mesh of a strip (cols = 2) or cluster (cols ≥ 3) with rows ≥ 2 nodes.
/// Throws std::invalid_argument on other sizes.
SurfaceControlMesh buildSurfaceControlMesh(SurfaceKind kind, int rows, int cols);

/// One refined surface topology at one depth: the finest level's vertices as stencils over
/// the control points, its triangles and per-vertex texture coordinates.
///
/// Output vertices [0, refined_count) are the vertices of OpenSubdiv's refined level in its
/// order (vertex i < control_count is the child of control point i). A cluster appends
/// seam duplicates after them: the tube is closed, so v would jump from ~1 back to 0
/// between the last column and the first; every triangle straddling that seam instead
/// uses a copy of its v ≈ 0 vertices with v + 1. A duplicate has the same stencil as the
/// vertex it copies. On a cluster that is exactly the refined grid's first column, so
/// vertexCount() = (m·2^d + 1)·((n−1)·2^d + 1) there; a strip has no duplicates and
/// (2^d + 1)·((n−1)·2^d + 1) vertices.
///
/// Texture coordinates come from the same stencils applied to the control points' (u, v),
/// u = r / (n−1) and (strip) v = c. The cluster's v is an angle: the stencils are applied
/// to (cos, sin) of 2π c / m and v = atan2 / 2π in [0, 1), snapped to 0 within 1e-5 of 1,
/// then unwrapped per triangle by the seam duplicates. All Loop weights are positive, so
/// u ∈ [0, 1]; v ∈ [0, 1) for refined vertices and v = 1 for the duplicates (all copies of
/// v = 0 vertices).
struct SurfaceTable {
  SurfaceKind kind = SurfaceKind::Strip;
  int rows = 0, cols = 0, depth = 0;
  int control_count = 0;                 // rows · cols
  int refined_count = 0;                 // vertices of the refined level (before duplicates)
  std::vector<int> offset;               // (vertexCount()+1) first stencil entry per vertex
  std::vector<int> source;               // (entries) control point index
  std::vector<float> weight;             // (entries)
  std::vector<int> seam_source;          // (vertexCount()−refined_count) vertex each copies
  std::vector<std::uint32_t> triangles;  // (3 · triangleCount()) output vertex indices
  std::vector<float> u, v;               // (vertexCount()) u root → tip, v across / around

  int vertexCount() const { return static_cast<int>(offset.size()) - 1; }
  int triangleCount() const { return static_cast<int>(triangles.size() / 3); }
};

/// The table of a strip or cluster refined `depth` times (0 ≤ depth ≤ kMaxSurfaceDepth;
/// depth 0 = the control mesh with identity stencils). Throws std::invalid_argument on bad
/// sizes (see buildSurfaceControlMesh).
SurfaceTable buildSurfaceTable(SurfaceKind kind, int rows, int cols, int depth);

/// out[k] = Σ weight · in[source] over vertex k's stencil, structure-of-arrays. `in_*` hold
/// control_count points, `out_*` vertexCount() points; they must not overlap.
void applySurface(const SurfaceTable& t, const float* in_x, const float* in_y, const float* in_z,
                  float* out_x, float* out_y, float* out_z);

/// The tables of every (kind, rows, cols, depth) a model needs, built once at load and
/// looked up each frame without allocation. Pointers from find() stay valid for the
/// library's lifetime (tables live in a deque, which never moves its elements on growth).
class SurfaceLibrary {
 public:
  /// Builds depths 0..max_depth of one shape; depths already present are kept.
  void add(SurfaceKind kind, int rows, int cols, int max_depth);
  /// The table, or nullptr if it was never added.
  const SurfaceTable* find(SurfaceKind kind, int rows, int cols, int depth) const;
  int size() const { return static_cast<int>(tables_.size()); }

 private:
  struct Key {
    SurfaceKind kind;
    int rows, cols, depth;
    auto operator<=>(const Key&) const = default;
  };
  struct Entry {
    Key key;
    int table;  // index into tables_
  };
  std::deque<SurfaceTable> tables_;
  std::vector<Entry> index_;  // sorted by key
};

}  // namespace hairlod::geom
