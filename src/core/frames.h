#pragma once
// Frames carried along a skeleton by parallel transport.
//
// Node i's frame is the frame of the segment that ends at it (segment i−1: z along it),
// carried from the root frame segment by segment with the rotation that takes one segment
// direction to the next about their common normal (no twist is added). Node 0's frame is
// the root frame itself (x: combing tangent, y: normal × tangent, z: scalp normal), turned
// by the head's rotation. The same rule is used on the rest shape (where the model stores
// offsets: a child skeleton's nodes, a strip's width, a hybrid strand's place) and on the
// moving skeleton (where those offsets are put back), so an offset follows its node as
// the hair bends and twists with the head.

#include "core/model.h"
#include "core/types.h"

namespace hairlod {

/// Columns x, y, z of a frame (world or head frame).
struct Frame {
  Vec3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};

  Vec3 toWorld(const Vec3& local) const { return local.x() * x + local.y() * y + local.z() * z; }
  Vec3 toLocal(const Vec3& w) const { return {x.dot(w), y.dot(w), z.dot(w)}; }
};

/// The root frame of skeleton s of `pool`, turned by `rotation` (head frame → world).
inline Frame rootFrame(const SkeletonPool& pool, int s, const Mat3& rotation) {
  Frame f;
  const Vec3 t = pool.root_tangent[s], n = pool.root_normal[s];
  f.x = rotation * t;
  f.y = rotation * n.cross(t);
  f.z = rotation * n;
  return f;
}

/// Turns frame f so that its z goes from f.z to the unit direction d (parallel transport;
/// the denominator is clamped like the dynamics' so a fold stays finite).
inline Frame transportFrame(const Frame& f, const Vec3& d) {
  const float den = std::max(1.0f + f.z.dot(d), kTransportMinDen);
  const Vec3 s = f.z + d;
  Frame g;
  g.x = f.x - (f.x.dot(d) / den) * s;
  g.x -= g.x.dot(d) * d;  // keep it orthonormal where the clamp acted
  const float xl = g.x.norm();
  g.x = xl > 1e-12f ? Vec3(g.x / xl) : f.y.cross(d).normalized();
  g.z = d;
  g.y = d.cross(g.x);
  return g;
}

/// Node frames of one skeleton of n nodes whose positions are p(i) (any callable
/// returning Vec3), starting from `root`. frames[i] for i in [0, n).
template <class PointFn>
inline void nodeFrames(PointFn p, int n, const Frame& root, Frame* frames) {
  frames[0] = root;
  Vec3 prev = p(0);
  for (int i = 1; i < n; ++i) {
    const Vec3 cur = p(i);
    Vec3 d = cur - prev;
    const float l = d.norm();
    frames[i] = l > 1e-12f ? transportFrame(frames[i - 1], d / l) : frames[i - 1];
    prev = cur;
  }
}

/// The rest node frames of skeleton s (head frame, unturned root frame): the frames the
/// model's level-of-detail offsets are stored in.
inline void restFrames(const SkeletonPool& pool, int s, Frame* frames) {
  const int o = pool.node_offset[s];
  nodeFrames([&](int i) { return pool.rest_position[o + i]; }, pool.nodeCount(s),
             rootFrame(pool, s, Mat3::Identity()), frames);
}

}  // namespace hairlod
