#pragma once
// MeshBvh: a bounding-volume hierarchy of swept-sphere volumes over a triangle mesh (the
// head, the body), after PQP: built top down once, a point-swept sphere (a bounding sphere)
// at the top, rectangle-swept spheres fitted to the triangles below it, a few triangles per
// leaf. Queries find the closest approach of a query core (point, segment, rectangle) to
// the mesh within a distance bound, with the mesh's outward direction there, so that the
// response can tell outside from inside.
//
// Inside and outside. A mesh's solid side is told by the angle-weighted pseudo-normal of
// the closest feature (Bærentzen & Aanæs 2005): the face normal inside a triangle, the mean
// of the two face normals on an edge, the angle-weighted mean of the face normals at a
// vertex. For a closed, consistently oriented (counter-clockwise outside) manifold mesh,
// dot(q − on_mesh, pseudo-normal) < 0 exactly when q is inside. On open meshes (a scanned
// head with holes) the same rule is used: boundary edges take their one face's normal.
//
// The closest feature is read from the closest point's barycentric coordinates, those at or
// below 1e-6 counting as 0 (a point found just beside an edge or a corner takes that edge's or
// corner's pseudo-normal, which is right on either side of it). Vertices at the same position
// are welded at build, so that an OBJ's split seams still share edges; degenerate triangles
// (zero area, or thinner than 1e-7 of their length) are their three edges and contribute
// nothing to the pseudo-normals around them.
//
// Everything is in the mesh's own frame; the caller moves the query there (the head frame
// for the head, which moves rigidly). No allocation in queries; queries are const and may
// run from many threads at once.
//
// Exactness. The volumes and the bounds of the search are float; a volume or a triangle is
// skipped only when its lower bound exceeds the best distance so far by more than a rounding
// slack (4e-6 of the coordinates' size). The triangle distances themselves are exact in
// double (Ericson §5.1.5 for a point, then a crossing test plus the edge and corner cases for
// segments and rectangles, see mesh_bvh.cpp). For points and segments a leaf's triangles are
// first screened by their distances in float, eight at a time: those within the float error
// allowance of the bound (1e-5 of the coordinates' size plus 1e-4 of the segment's length,
// ~50× the largest error measured) wait, each lowering the bound to its float distance plus
// the allowance, and after the traversal get the exact distance, nearest float distance
// first, while one can still win. The hint seeds the bound with the float distances of its
// block of eight triangles (rectangles: with its exact distance). So a query returns exactly
// what the brute force over every triangle returns, ties going to the lowest triangle index,
// whatever the hint.
//
// Layout. The hierarchy is built binary (median split of the centroids along their longest
// spread, rounded to whole leaves so that leaves are full; each node gets its sphere and its
// RSS fitted, PQP's way) and stored for the queries eight-wide: a stored node ("wide node")
// holds the volumes of eight nodes three levels down (fewer where leaves come first), as
// structure of arrays, so that one SIMD step (AVX) bounds eight and a query descends a third
// as many levels. A leaf's triangles (16 by default) sit in blocks of eight slots (AVX
// lanes) whose bounding planes (the plane and the three edge planes of each) are tested
// eight at a time; the triangles that pass are screened by float distances (points,
// segments) and only those that can still win get the exact distance in double. The search
// is branch and bound, nearest lane first.
//
// Cost, built-in head, queries within 10 mm of its surface, measured by
// bench/bench_mesh_bvh.cpp on the development machine (2 cores, shared, so ±20 %), with last
// frame's triangle as hint: a point ~0.32 µs (nearest anywhere), ~0.14 µs within 2 mm; a hair
// segment (5–20 mm) ~0.68 µs (0.9 µs lying along the surface), ~0.36 µs within 2 mm. Without
// the hint the unbounded queries cost 1.5–2 times as much. Measured alternately, the same
// hour: with four-wide nodes (leaves of 16 in blocks of eight) a segment took 0.72 µs with a
// hint and 1.06 µs without (eight-wide: 0.68 and 1.13), and the shaking benchmark's head 6 %
// more; with leaves of four in blocks of four (SSE lanes) and four-wide nodes, a point 0.43
// µs, segments 0.86 µs, 1.13 µs along, 1.28 µs without a hint, and the build 1.4–1.9 times
// as long (7.0 and 9.0 ms against 5.0 and 4.8).
#include <cstdint>
#include <vector>

#include "collide/ssv.h"
#include "core/mesh.h"
#include "core/types.h"

namespace hairlod::collide {

namespace detail {

/// A node of the binary hierarchy as built: its rectangle swept sphere (centre c, unit axes
/// u, v, the normal being u × v, half-lengths hu, hv, radius r), its bounding sphere about c
/// (radius s), and where its children or triangles are.
struct BvhVolume {
  float c[3], s;
  float u[3], hu;
  float v[3], hv;
  float r;
  int begin;  // leaf: first triangle slot; inner: first child (the second is begin + 1)
  int count;  // leaf: triangles (> 0); inner: 0
};

/// A node of the hierarchy as queried: up to eight nodes of the binary one (a node's
/// descendants three levels down, or fewer levels where leaves come first) side by side,
/// structure of arrays (lane k = node k), so that one SIMD step bounds all eight. Unused
/// lanes have child −1, count 0.
constexpr int kNodeLanes = 8;
struct alignas(64) BvhWideNode {
  static constexpr int W = kNodeLanes;
  float cx[W], cy[W], cz[W], s[W];
  float ux[W], uy[W], uz[W], hu[W];
  float vx[W], vy[W], vz[W], hv[W];
  float r[W];
  int child[W];  // >= 0: the wide node holding this node's descendants; < 0: a leaf
  int begin[W];  // leaf: first triangle slot (a multiple of kBlockLanes)
  int count[W];  // leaf: triangles (> 0); else 0
  int live;      // bit k: lane k is used
};

/// Triangles are bounded and screened a block at a time: eight lanes (AVX).
constexpr int kBlockLanes = 8;

/// The planes bounding a block's triangles (slots 8b .. 8b + 7), lane k = slot 8b + k,
/// structure of arrays: each triangle's plane (unit normal n, offset d) and its three edge
/// planes in it (unit outward normals m_j, offsets o_j); zero (no bound) for a degenerate or
/// pad slot.
struct alignas(64) BvhTriangleBlock {
  float nx[kBlockLanes], ny[kBlockLanes], nz[kBlockLanes], d[kBlockLanes];
  float mx[3][kBlockLanes], my[3][kBlockLanes], mz[3][kBlockLanes], mo[3][kBlockLanes];
};

/// The corners of a block's triangles (slots 8b .. 8b + 7), lane k = slot 8b + k, structure
/// of arrays, for the float distances that screen a block before the exact ones; `face` is
/// 1 for a triangle with a face, 0 for a degenerate one (its edges only) or a pad slot.
struct alignas(64) BvhTriangleCorners {
  float x[3][kBlockLanes], y[3][kBlockLanes], z[3][kBlockLanes];
  float face[kBlockLanes];
};

}  // namespace detail

/// The closest approach of a query core to the mesh.
struct MeshContact {
  float distance = 0.0f;   // unsigned distance from the query core to the mesh surface, m
  bool inside = false;     // on_query is inside the mesh (pseudo-normal test); false when
                           //   distance is 0 (the core touches or crosses the surface)
  Vec3 on_query{0, 0, 0};  // closest point on the query core
  Vec3 on_mesh{0, 0, 0};   // closest point on the mesh
  Vec3 normal{0, 0, 1};    // unit outward pseudo-normal of the mesh's feature at on_mesh
  float t = 0.0f;          // segment queries: on_query = a + t·(b − a)
  int triangle = -1;       // the triangle on_mesh lies on
};

class MeshBvh {
 public:
  /// Builds the hierarchy (top down, median split along the longest spread of the
  /// triangles' centroids) with at most `leaf_triangles` per leaf. An empty mesh gives an
  /// empty hierarchy whose queries find nothing.
  void build(const TriangleMesh& mesh, int leaf_triangles = kLeafTriangles);
  /// The default: two blocks of eight (BM_CollideStrandsHeadOnly/2 with leaves of 8, 16 and
  /// 32: 32.2, 30.9 and 33.1 ms, means of three alternated runs, four-wide nodes then).
  static constexpr int kLeafTriangles = 2 * detail::kBlockLanes;

  bool empty() const;
  int triangleCount() const;
  int nodeCount() const;
  /// The top-level volume: a sphere holding every triangle.
  const PointSSV& boundingSphere() const;

  /// The mesh point nearest to p if it is at most max_distance away (false otherwise, `out`
  /// untouched). `hint`, a triangle index or -1, seeds the search bound (e.g. the triangle
  /// found for this query point last frame); it changes the cost, never the result.
  bool closestToPoint(const Vec3& p, float max_distance, MeshContact& out, int hint = -1) const;
  /// The closest points of segment a–b and the mesh within max_distance.
  bool closestToSegment(const Vec3& a, const Vec3& b, float max_distance, MeshContact& out,
                        int hint = -1) const;
  /// A lower bound of the distance from segment a–b to the mesh surface, from the float
  /// distances that screen the triangles (each within its error allowance of the exact one)
  /// and no exact test: for a caller that only needs to know by how much a segment is clear.
  /// False when no triangle lies within max_distance; else `distance` (≥ 0, at most the
  /// exact distance, short of it by at most twice the allowance, ~1e-5 of the coordinates)
  /// and `triangle`, the nearest by the float distances (a hint for the next query). It
  /// does not tell inside from outside.
  bool segmentClearance(const Vec3& a, const Vec3& b, float max_distance, float& distance,
                        int& triangle, int hint = -1) const;
  /// The closest points of a rectangle core (RectSSV without its radius) and the mesh within
  /// max_distance.
  bool closestToRectangle(const RectSSV& rect, float max_distance, MeshContact& out,
                          int hint = -1) const;

  /// Signed distance of p to the surface (negative inside), by brute force over every
  /// triangle: the reference the tests compare the hierarchy with, and a tool for checks.
  float signedDistanceBruteForce(const Vec3& p) const;

  /// The three queries by brute force over every triangle, with the hierarchy's own triangle
  /// distances: the references the tests compare the hierarchy with (equal results, bit for
  /// bit, including which triangle wins a tie: the lowest index).
  bool closestToPointBruteForce(const Vec3& p, float max_distance, MeshContact& out) const;
  bool closestToSegmentBruteForce(const Vec3& a, const Vec3& b, float max_distance,
                                  MeshContact& out) const;
  bool closestToRectangleBruteForce(const RectSSV& rect, float max_distance,
                                    MeshContact& out) const;

 private:
  struct Candidate;
  template <int K>
  struct Query;
  template <int K>
  bool search(const Query<K>& q, float max_distance, MeshContact& out, int hint) const;
  template <int K, class Block>
  void traverse(const Query<K>& q, const float& bound, const Block& block) const;
  template <int K>
  bool searchLower(const Query<K>& q, float max_distance, float& distance, int& triangle,
                   int hint) const;
  template <int K>
  bool bruteForce(const Query<K>& q, float max_distance, MeshContact& out) const;
  template <int K>
  void exact(const Query<K>& q, int slot, Candidate& c, double limit2) const;
  template <int K>
  int wideLowerBounds(const Query<K>& q, const detail::BvhWideNode& node, float bound,
                      float lower[detail::kNodeLanes]) const;
  template <int K>
  int trianglesNear(const Query<K>& q, int block, float bound) const;
  template <int K>
  unsigned blockDistances(const Query<K>& q, int block, float d2[4]) const;
  void finish(const Candidate& c, MeshContact& out) const;
  int buildNode(std::vector<detail::BvhVolume>& nodes, int node, int begin, int end,
                int leaf_triangles, std::vector<int>& order, const std::vector<Vec3d>& centroid,
                const TriangleMesh& mesh);
  int collapse(const std::vector<detail::BvhVolume>& nodes, int node, int depth, int& max_depth);

  // the hierarchy: the top node's sphere, then wide nodes (the top's descendants at 0)
  std::vector<detail::BvhWideNode> wide_nodes_;  // (nwide)
  int node_count_ = 0;                           // nodes of the binary hierarchy
  // triangles in leaf order ("slots"), what the queries read
  std::vector<float> tri_vertex_;                       // (nslot x 9) the three corners
  std::vector<std::uint8_t> tri_degenerate_;            // (nslot) 1: its three edges only
  std::vector<detail::BvhTriangleBlock> tri_block_;     // (nslot / 4) the planes bounding them
  std::vector<detail::BvhTriangleCorners> tri_corner_;  // (nslot / 4) their corners, SoA
  std::vector<int> tri_index_;                          // (nslot) the mesh's triangle index, -1
  std::vector<int> tri_slot_;                           // (ntri) the mesh's index -> slot
  // pseudo-normals, by the mesh's triangle index (edge k runs from corner k to k + 1)
  std::vector<Vec3> face_normal_;               // (ntri) unit, (0, 0, 1) if degenerate
  std::vector<Eigen::Vector3i> tri_edge_;       // (ntri) edge ids of edges 0, 1, 2
  std::vector<Eigen::Vector3i> tri_vertex_id_;  // (ntri) corner ids after welding
  std::vector<Vec3> edge_normal_;               // (nedge) unit
  std::vector<Vec3> vertex_normal_;             // (nvertex) unit, angle weighted
  PointSSV bounding_sphere_{{0, 0, 0}, 0};
  float scale_ = 0.0f;  // largest |coordinate| of the mesh, for the rounding slack
};

}  // namespace hairlod::collide
