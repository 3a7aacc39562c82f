#include "lod/transition.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace hairlod::lod {
namespace {

Level finer(Level l) {
  return static_cast<Level>(levelIndex(l) + 1);
}
Level coarser(Level l) {
  return static_cast<Level>(levelIndex(l) - 1);
}

// Restores segment lengths from the root outward (node 0 stays) and removes the
// stretching part of each node's velocity relative to its parent node. Returns the largest
// distance a node moved.
float restoreLengths(NodeState& ns, int o, int n, const float* length) {
  float moved = 0.0f;
  for (int i = 1; i < n; ++i) {
    const Vec3 a = ns.position(o + i - 1);
    const Vec3 b = ns.position(o + i);
    Vec3 d = b - a;
    const float l = d.norm();
    d = l > 1e-12f ? Vec3(d / l) : Vec3(0, -1, 0);
    const Vec3 nb = a + length[i - 1] * d;
    moved = std::max(moved, (nb - b).norm());
    ns.setPosition(o + i, nb);
    const Vec3 va = ns.velocity(o + i - 1), vb = ns.velocity(o + i);
    ns.setVelocity(o + i, vb - (vb - va).dot(d) * d);
  }
  return moved;
}

// current node frames of skeleton s of a level
void currentFrames(const SkeletonPool& pool, const NodeState& ns, int s, const HeadFrame& head,
                   Frame* frames) {
  const int o = pool.node_offset[s];
  nodeFrames([&](int i) { return ns.position(o + i); }, pool.nodeCount(s),
             rootFrame(pool, s, head.rotation), frames);
}

// angular velocity of the segment ending at node i (its component ⊥ the segment; the
// head's rotation at the root)
Vec3 nodeOmega(const NodeState& ns, int o, int i, const HeadFrame& head) {
  if (i == 0) return head.omega;
  const Vec3 dp = ns.position(o + i) - ns.position(o + i - 1);
  const float l2 = dp.squaredNorm();
  if (l2 < 1e-18f) return Vec3::Zero();
  return dp.cross(ns.velocity(o + i) - ns.velocity(o + i - 1)) / l2;
}

}  // namespace

void sectionSkeletons(const Section& sec, Level level, int& first, int& end) {
  switch (level) {
    case Level::Strip:
      first = sec.strip;
      end = sec.strip + 1;
      return;
    case Level::Cluster:
      first = sec.cluster_begin;
      end = sec.cluster_end;
      return;
    case Level::Strand:
      first = sec.strand_begin;
      end = sec.strand_end;
      return;
  }
}

float refineSkeleton(const Model& model, State& state, Level parent_level, int p,
                     const HeadFrame& head) {
  const SkeletonPool& pp = model.pool(parent_level);
  const SkeletonPool& cp = model.pool(finer(parent_level));
  const NodeState& pn = state.level(parent_level);
  NodeState& cn = state.level(finer(parent_level));
  if (pp.child_begin.empty() || cp.parent_offset.empty()) return 0.0f;  // no LOD layout
  std::array<Frame, kMaxNodes> rest, cur;
  std::array<Vec3, kMaxNodes> omega, mean;
  const int po = pp.node_offset[p];
  const int n = pp.nodeCount(p);
  const Frame root = rootFrame(pp, p, Mat3::Identity());
  nodeFrames([&](int i) { return pp.rest_position[po + i]; }, n, root, rest.data());
  currentFrames(pp, pn, p, head, cur.data());
  for (int i = 0; i < n; ++i) {
    omega[i] = nodeOmega(pn, po, i, head);
    mean[i] = Vec3::Zero();
  }
  const int first = pp.child_begin[p], end = pp.child_begin[p + 1];
  for (int c = first; c < end; ++c) {
    const int co = cp.node_offset[c];
    const int m = std::min(n, cp.nodeCount(c));
    // the root where the parent's root frame puts it (the head carries both)
    Vec3 x = pn.position(po) + cur[0].toWorld(cp.parent_offset[co]);
    cn.setPosition(co, x);
    cn.setVelocity(co, pn.velocity(po) + omega[0].cross(x - pn.position(po)));
    mean[0] += x;
    for (int i = 1; i < m; ++i) {
      // the child's rest segment turned as the parent's segment i−1 turned from its rest
      const Vec3 seg = cp.rest_position[co + i] - cp.rest_position[co + i - 1];
      x += cur[i].toWorld(rest[i].toLocal(seg));
      cn.setPosition(co + i, x);
      cn.setVelocity(co + i, pn.velocity(po + i) + omega[i].cross(x - pn.position(po + i)));
      mean[i] += x;
    }
    restoreLengths(cn, co, m, &cp.segment_length[co]);  // float drift only; velocities
  }
  // the jump: the children's mean against where the parent's geometry put their middle
  float jump = 0.0f;
  if (end > first) {
    const float w = 1.0f / static_cast<float>(end - first);
    for (int i = 0; i < n; ++i) {
      const Vec3 shown = pn.position(po + i) + cur[i].toWorld(pp.child_mean_offset[po + i]);
      jump = std::max(jump, (mean[i] * w - shown).norm());
    }
  }
  return jump;
}

float coarsenSkeleton(const Model& model, State& state, Level parent_level, int p,
                      const HeadFrame& head) {
  const SkeletonPool& pp = model.pool(parent_level);
  const SkeletonPool& cp = model.pool(finer(parent_level));
  NodeState& pn = state.level(parent_level);
  const NodeState& cn = state.level(finer(parent_level));
  if (pp.child_begin.empty() || pp.child_mean_offset.empty()) return 0.0f;  // no LOD layout
  const int po = pp.node_offset[p];
  const int n = pp.nodeCount(p);
  const int first = pp.child_begin[p], end = pp.child_begin[p + 1];
  if (end <= first) return 0.0f;
  std::array<Vec3, kMaxNodes> target;
  // the children's mean position and velocity at each node
  for (int i = 0; i < n; ++i) {
    Vec3 x = Vec3::Zero(), v = Vec3::Zero();
    for (int c = first; c < end; ++c) {
      x += cn.position(cp.node_offset[c] + i);
      v += cn.velocity(cp.node_offset[c] + i);
    }
    const float w = 1.0f / static_cast<float>(end - first);
    pn.setPosition(po + i, x * w);
    pn.setVelocity(po + i, v * w);
  }
  // less the children's mean offset, carried by the mean's frames
  std::array<Frame, kMaxNodes> frames;
  currentFrames(pp, pn, p, head, frames.data());
  for (int i = 0; i < n; ++i) {
    target[i] = pn.position(po + i) - frames[i].toWorld(pp.child_mean_offset[po + i]);
    pn.setPosition(po + i, target[i]);
  }
  restoreLengths(pn, po, n, &pp.segment_length[po]);
  // the average of diverging inextensible curves is shorter than each of them, so the
  // restored parent reaches past the mean: keep the difference for the geomorph
  std::vector<Vec3>& morph = state.morph_offset[levelIndex(parent_level)];
  if (morph.size() != static_cast<std::size_t>(pp.node_total))
    morph.assign(pp.node_total, Vec3::Zero());
  float jump = 0.0f;
  for (int i = 0; i < n; ++i) {
    morph[po + i] = target[i] - pn.position(po + i);
    jump = std::max(jump, morph[po + i].norm());
  }
  return jump;
}

float refineSection(const Model& model, State& state, int sec, Level from, const HeadFrame& head) {
  int first = 0, end = 0;
  sectionSkeletons(model.sections[sec], from, first, end);
  float jump = 0.0f;
  for (int p = first; p < end; ++p)
    jump = std::max(jump, refineSkeleton(model, state, from, p, head));
  return jump;
}

float coarsenSection(const Model& model, State& state, int sec, Level from, const HeadFrame& head) {
  int first = 0, end = 0;
  const Level to = coarser(from);
  sectionSkeletons(model.sections[sec], to, first, end);
  float jump = 0.0f;
  for (int p = first; p < end; ++p)
    jump = std::max(jump, coarsenSkeleton(model, state, to, p, head));
  return jump;
}

}  // namespace hairlod::lod
