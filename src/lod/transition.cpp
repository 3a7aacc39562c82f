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

}  // namespace

void PlacedNodes::prepare(const Model& model) {
  for (int li = 0; li < kLevelCount; ++li) {
    if (nodes[li].px.size() != static_cast<std::size_t>(model.pools[li].node_total))
      nodes[li].resize(model.pools[li].node_total, /*contacts=*/false);
    skeletons[li].clear();
  }
}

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

void placeChild(const SkeletonPool& child, int c, const Vec3* x, const Frame* rest,
                const Frame* cur, int n, Vec3* out) {
  const int co = child.node_offset[c];
  const int m = std::min(n, child.nodeCount(c));
  out[0] = x[0] + cur[0].toWorld(child.parent_offset[co]);
  for (int i = 1; i < m; ++i) {
    const Vec3 seg = child.rest_position[co + i] - child.rest_position[co + i - 1];
    out[i] = out[i - 1] + cur[i].toWorld(rest[i].toLocal(seg));
  }
}

void placeChildren(const SkeletonPool& parent, int p, const Vec3* x, const Mat3& rotation,
                   const SkeletonPool& child, NodeState& out, const Vec3* morph) {
  const int n = parent.nodeCount(p);
  std::array<Frame, kMaxNodes> rest, cur;
  std::array<Vec3, kMaxNodes> xk;
  restFrames(parent, p, rest.data());
  nodeFrames([&](int i) { return x[i]; }, n, rootFrame(parent, p, rotation), cur.data());
  for (int c = parent.child_begin[p]; c < parent.child_begin[p + 1]; ++c) {
    placeChild(child, c, x, rest.data(), cur.data(), n, xk.data());
    const int o = child.node_offset[c], m = std::min(n, child.nodeCount(c));
    for (int i = 0; i < m; ++i) out.setPosition(o + i, morph ? Vec3(xk[i] + morph[i]) : xk[i]);
  }
}

float refineSkeleton(const Model& model, State& state, Level parent_level, int p,
                     const HeadFrame& head) {
  const SkeletonPool& pp = model.pool(parent_level);
  const SkeletonPool& cp = model.pool(finer(parent_level));
  const NodeState& pn = state.level(parent_level);
  NodeState& cn = state.level(finer(parent_level));
  if (pp.child_begin.empty() || cp.parent_offset.empty()) return 0.0f;  // no LOD layout
  const int po = pp.node_offset[p];
  const int n = pp.nodeCount(p);
  // the placement at the parent's state, and a moment before and after (its nodes moved
  // by ∓ε·velocity, the head turned back and on): the children's velocities are the
  // placement's rate of change, so a child moves exactly as the parent's geometry shows
  // it moving (bending, twisting with the head and all)
  constexpr float eps = 1e-3f;  // s
  std::array<Frame, kMaxNodes> rest, cur, cur_a, cur_b;
  std::array<Vec3, kMaxNodes> x, xa, xb, mean, placed, pa, pb;
  restFrames(pp, p, rest.data());
  const Mat3 turn =
      Eigen::AngleAxisf(eps * head.omega.norm(),
                        head.omega.norm() > 1e-12f ? Vec3(head.omega.normalized()) : Vec3::UnitZ())
          .toRotationMatrix();
  const Frame root = rootFrame(pp, p, head.rotation);
  const Frame root_a = rootFrame(pp, p, turn.transpose() * head.rotation);
  const Frame root_b = rootFrame(pp, p, turn * head.rotation);
  for (int i = 0; i < n; ++i) {
    x[i] = pn.position(po + i);
    xa[i] = x[i] - eps * pn.velocity(po + i);
    xb[i] = x[i] + eps * pn.velocity(po + i);
    mean[i] = Vec3::Zero();
  }
  nodeFrames([&](int i) { return x[i]; }, n, root, cur.data());
  nodeFrames([&](int i) { return xa[i]; }, n, root_a, cur_a.data());
  nodeFrames([&](int i) { return xb[i]; }, n, root_b, cur_b.data());
  const int first = pp.child_begin[p], end = pp.child_begin[p + 1];
  float total = 0.0f;
  for (int c = first; c < end; ++c) {
    const int co = cp.node_offset[c];
    const int m = std::min(n, cp.nodeCount(c));
    const float weight = static_cast<float>(cp.weight(c));
    total += weight;
    placeChild(cp, c, x.data(), rest.data(), cur.data(), n, placed.data());
    placeChild(cp, c, xa.data(), rest.data(), cur_a.data(), n, pa.data());
    placeChild(cp, c, xb.data(), rest.data(), cur_b.data(), n, pb.data());
    for (int i = 0; i < m; ++i) {
      cn.setPosition(co + i, placed[i]);
      cn.setVelocity(co + i, (pb[i] - pa[i]) / (2.0f * eps));
      if (cn.hasContacts()) {
        // the head's contacts are found anew; the hair–hair support holding the parent held
        // the hair it stands for, so its children keep it (an acceleration, as the parent's)
        cn.clearContact(co + i);
        if (pn.hasContacts())
          cn.ax[co + i] = pn.ax[po + i], cn.ay[co + i] = pn.ay[po + i],
                     cn.az[co + i] = pn.az[po + i];
      }
      mean[i] += weight * placed[i];
    }
    restoreLengths(cn, co, m, &cp.segment_length[co]);  // float drift only; velocities
  }
  // the jump: the children's (weighted) mean against where the parent's geometry put it
  float jump = 0.0f;
  if (end > first) {
    for (int i = 0; i < n; ++i) {
      const Vec3 shown = x[i] + cur[i].toWorld(pp.child_mean_offset[po + i]);
      jump = std::max(jump, (mean[i] / total - shown).norm());
    }
  }
  return jump;
}

void parentFromChildren(const Model& model, const State& state, Level parent_level, int p,
                        const Mat3& rotation, Vec3* target) {
  const SkeletonPool& pp = model.pool(parent_level);
  const SkeletonPool& cp = model.pool(finer(parent_level));
  const NodeState& cn = state.level(finer(parent_level));
  const int po = pp.node_offset[p];
  const int n = pp.nodeCount(p);
  const int first = pp.child_begin[p], end = pp.child_begin[p + 1];
  // the children's mean position at each node (weighted by the strands each stands for, so
  // that a strip is the mean of its strands)
  float total = 0.0f;
  for (int c = first; c < end; ++c) total += static_cast<float>(cp.weight(c));
  std::array<Vec3, kMaxNodes> mean;
  for (int i = 0; i < n; ++i) {
    Vec3 x = Vec3::Zero();
    for (int c = first; c < end; ++c)
      x += static_cast<float>(cp.weight(c)) * cn.position(cp.node_offset[c] + i);
    mean[i] = target[i] = x / total;
  }
  // less the children's mean offset, carried by the parent's frames: those of the mean
  // first, then (a fixed point, exact at rest) of the parent this gives
  std::array<Frame, kMaxNodes> frames;
  for (int pass = 0; pass < 3; ++pass) {
    nodeFrames([&](int i) { return target[i]; }, n, rootFrame(pp, p, rotation), frames.data());
    for (int i = 0; i < n; ++i)
      target[i] = mean[i] - frames[i].toWorld(pp.child_mean_offset[po + i]);
  }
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
  parentFromChildren(model, state, parent_level, p, head.rotation, target.data());
  // the children's mean velocity (weighted as their positions)
  float total = 0.0f;
  for (int c = first; c < end; ++c) total += static_cast<float>(cp.weight(c));
  for (int i = 0; i < n; ++i) {
    Vec3 v = Vec3::Zero();
    for (int c = first; c < end; ++c)
      v += static_cast<float>(cp.weight(c)) * cn.velocity(cp.node_offset[c] + i);
    pn.setVelocity(po + i, v / total);
  }
  for (int i = 0; i < n; ++i) {
    pn.setPosition(po + i, target[i]);
    if (!pn.hasContacts()) continue;
    // its head contacts from its last simulation are stale; the hair–hair support is its
    // children's (weighted) mean
    pn.clearContact(po + i);
    Vec3 a = Vec3::Zero();
    if (cn.hasContacts())
      for (int c = first; c < end; ++c) {
        const int k = cp.node_offset[c] + i;
        a += static_cast<float>(cp.weight(c)) * Vec3(cn.ax[k], cn.ay[k], cn.az[k]);
      }
    a /= total;
    pn.ax[po + i] = a.x(), pn.ay[po + i] = a.y(), pn.az[po + i] = a.z();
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
