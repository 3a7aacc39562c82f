#pragma once
// Rest shapes of skeletons (paper §3.3, §3.8).
//
// A skeleton's rest shape is stored as one unit direction per segment, expressed in the
// frame of the previous segment (x: a frame axis carried along the skeleton by parallel
// transport from the root frame, y = z × x, z: the previous segment's direction); the
// first segment's direction is in the root frame (x: combing tangent, y = n × t, z: scalp
// normal). With φ the bend from the previous segment and θ the azimuth around it, the
// local direction is (sin φ cos θ, sin φ sin θ, cos φ).
//
// Styles: straight φ0 = 0; wavy φ0 = α with θ0 alternating by 180°; curly φ0 = α with θ0
// advancing by 90° per node. They are laid on a "drape": a base curve that leaves the
// scalp at lift_deg, turns down with the head at a rate set by droop and keeps just
// outside the collision ellipsoid, so that long hair rests around the head.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

/// Nodes per skeleton for hair of this style and length: two segments per wave, four
/// per curl turn, segments of at most `smoothness` for straight hair; clamped to
/// [min_nodes, max_nodes] and kMaxNodes.
int nodeCountFor(const StyleDesc& style, float length, int min_nodes, int max_nodes);

/// Nodes for a rest curve from a file (p, count points): enough for its detail — one per
/// 0.4 rad (23°) of turning and segments of at most style.smoothness — but no more than the
/// curve's own points; clamped to [min_nodes, max_nodes] and kMaxNodes.
int nodeCountForCurve(const Vec3* p, int count, const StyleDesc& style, int min_nodes,
                      int max_nodes);

/// Segment lengths (n-1 of them, then a 0 for the tip) summing to `length`, growing from
/// root to tip by the factor 1 + style.variation.
void segmentLengths(const StyleDesc& style, float length, int n, float* out);

/// Carries the frame axis u (⊥ z) from direction z onto direction d by parallel transport:
/// exact while the bend is below about 160°; beyond it the clamp and the
/// re-orthonormalisation keep the axis a unit vector ⊥ d. The dynamics kernel does the same.
inline Vec3 transportAxis(const Vec3& u, const Vec3& z, const Vec3& d) {
  const float cosb = 1.0f + z.dot(d);
  Vec3 v = u - (z + d) * (u.dot(d) / std::max(cosb, kTransportMinDen));
  if (cosb < kTransportMinDen) {
    v -= d * v.dot(d);
    v /= std::sqrt(std::max(v.dot(v), 1e-20f));
  }
  return v;
}

/// Local rest directions (n entries; the last is unused and set to +z) of a polyline.
void localDirections(const Vec3* positions, int n, const Vec3& normal, const Vec3& tangent,
                     Vec3* local);
/// Positions of the skeleton whose local directions and segment lengths are given.
void integrateShape(const Vec3* local, const float* seg_len, int n, const Vec3& root,
                    const Vec3& normal, const Vec3& tangent, Vec3* positions);

/// The styled rest shape of one skeleton. `layer` in [0, 1] lifts the drape off the head
/// (hair rooted near the parting lies over hair rooted further back); `rng` adds the
/// style's per-strand jitter when non-null. Writes n local directions, segment lengths and
/// positions.
void styledShape(const Head& head, const PhysicsDesc& physics, const StyleDesc& style,
                 const Vec3& root, const Vec3& normal, const Vec3& tangent, int n, float length,
                 float layer, std::mt19937* rng, Vec3* local, float* seg_len, Vec3* positions);

}  // namespace hairlod::style
