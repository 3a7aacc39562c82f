#pragma once
// The points at which a skeleton's drawn representation is measured: how deep the drawn
// hair lies inside the head or body (sim::DrawnPenetration) and how far a switch of level
// moves it (lod::TransitionMeasure). They are what lod::buildGeometry draws, taken from
// the same drawn nodes and node frames:
//  - strands: the curve after one level of the four-point scheme (the nodes and the points
//    it inserts between them; the curve drawn at any depth interpolates these);
//  - clusters: the tube, kTubeDirections points around each node at the cluster's radius
//    there (the limit surface's radius; geometry's control rings are drawn out by Loop's
//    shrinkage), across the segment into the node;
//  - strips: the two edges and the centre line across them, each node ∓ its half width in
//    its node frame (the corners of the strip's quads) and the node itself, and the midpoints
//    of the three between nodes.
// The root node is left out at every level: a root sits on the scalp by design (a cluster's
// root ring half inside it, a strip's root edge in the scalp's tangent plane, a chord of a
// curved scalp, up to ~1 mm inside for the widest strips), and no response can move it; a
// strip's first edge points are taken a quarter of the way from node 1 to the root, not
// halfway.

#include "core/frames.h"
#include "core/model.h"

namespace hairlod::lod {

constexpr int kTubeDirections = 8;

/// The number of drawn points of a skeleton of `nodes` nodes at `level`.
inline int drawnPointCount(Level level, int nodes) {
  if (nodes < 2) return 0;
  switch (level) {
    case Level::Strand:
      return 2 * nodes - 2;
    case Level::Cluster:
      return kTubeDirections * (nodes - 1);
    case Level::Strip:
      return 6 * nodes - 6;
  }
  return 0;
}

/// Skeleton s of `pool` (at `level`) drawn with nodes x (its node count of them; the drawn
/// nodes: State::drawnPosition), the head turned by `rotation` (head frame → world): its
/// drawnPointCount points into out.
void drawnPoints(const SkeletonPool& pool, Level level, int s, const Vec3* x, const Mat3& rotation,
                 Vec3* out);

}  // namespace hairlod::lod
