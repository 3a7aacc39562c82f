#include "style/lod_layout.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/frames.h"

namespace hairlod::style {
namespace {

// children of every skeleton of `parent` in `child` (children of one parent are contiguous)
void childRanges(SkeletonPool& parent, const SkeletonPool& child) {
  parent.child_begin.assign(parent.skeleton_count + 1, child.skeleton_count);
  for (int c = child.skeleton_count - 1; c >= 0; --c) parent.child_begin[child.parent[c]] = c;
  for (int s = parent.skeleton_count - 1; s >= 0; --s)  // parents without children: empty
    parent.child_begin[s] = std::min(parent.child_begin[s], parent.child_begin[s + 1]);
}

void offsets(const SkeletonPool& parent, SkeletonPool& child) {
  child.parent_offset.assign(child.node_total, Vec3::Zero());
  std::vector<Frame> frames(kMaxNodes);
  for (int p = 0; p < parent.skeleton_count; ++p) {
    restFrames(parent, p, frames.data());
    const int po = parent.node_offset[p];
    const int n = parent.nodeCount(p);
    for (int c = parent.child_begin[p]; c < parent.child_begin[p + 1]; ++c) {
      const int co = child.node_offset[c];
      for (int i = 0; i < std::min(n, child.nodeCount(c)); ++i)
        child.parent_offset[co + i] =
            frames[i].toLocal(child.rest_position[co + i] - parent.rest_position[po + i]);
    }
  }
}

// weighted by the strands each child stands for (SkeletonPool::weight)
void meanOffsets(SkeletonPool& parent, const SkeletonPool& child) {
  parent.child_mean_offset.assign(parent.node_total, Vec3::Zero());
  for (int p = 0; p < parent.skeleton_count; ++p) {
    float total = 0.0f;
    for (int c = parent.child_begin[p]; c < parent.child_begin[p + 1]; ++c)
      total += static_cast<float>(child.weight(c));
    if (total == 0.0f) continue;
    const int po = parent.node_offset[p];
    for (int c = parent.child_begin[p]; c < parent.child_begin[p + 1]; ++c)
      for (int i = 0; i < parent.nodeCount(p); ++i)
        parent.child_mean_offset[po + i] +=
            static_cast<float>(child.weight(c)) * child.parent_offset[child.node_offset[c] + i];
    for (int i = 0; i < parent.nodeCount(p); ++i) parent.child_mean_offset[po + i] /= total;
  }
}

// a strip spans its first to its last cluster plus their radius, in the strip's frames
void stripWidths(SkeletonPool& strips, const SkeletonPool& clusters) {
  strips.half_width.assign(strips.node_total, Vec3::Zero());
  for (int s = 0; s < strips.skeleton_count; ++s) {
    const int first = strips.child_begin[s], last = strips.child_begin[s + 1] - 1;
    const int so = strips.node_offset[s];
    for (int i = 0; i < strips.nodeCount(s); ++i) {
      const float r = strips.radius[so + i];
      Vec3 h(0.0f, 0.0f, 0.0f);
      if (last > first)
        h = 0.5f * (clusters.parent_offset[clusters.node_offset[last] + i] -
                    clusters.parent_offset[clusters.node_offset[first] + i]);
      h.z() = 0.0f;  // across the strip, not along it
      const float l = h.norm();
      strips.half_width[so + i] = l > 1e-6f ? Vec3(h * ((l + r) / l)) : Vec3(0.0f, r, 0.0f);
    }
  }
}

}  // namespace

void buildLodLayout(Model& model, std::uint32_t seed) {
  SkeletonPool& strips = model.pools[levelIndex(Level::Strip)];
  SkeletonPool& clusters = model.pools[levelIndex(Level::Cluster)];
  SkeletonPool& strands = model.pools[levelIndex(Level::Strand)];
  childRanges(strips, clusters);
  childRanges(clusters, strands);
  strands.child_begin.clear();
  strips.parent_offset.clear();
  offsets(strips, clusters);
  offsets(clusters, strands);
  meanOffsets(strips, clusters);
  meanOffsets(clusters, strands);
  stripWidths(strips, clusters);

  // hybrid strands: uniform in a disc around the skeleton, in its root tangent plane
  const int h = std::max(1, model.scene.lod.hybrid);
  model.hybrid = h;
  const int nr = strands.skeleton_count * h;
  model.hybrid_offset.assign(nr, Vec2::Zero());
  model.hybrid_color_jitter.assign(nr, 1.0f);
  std::mt19937 rng(seed * 747796405u + 2891336453u);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float spread = model.scene.lod.hybrid_spread;
  for (int r = 0; r < nr; ++r) {
    const int s = r / h;
    if (r % h == 0) {
      model.hybrid_color_jitter[r] = s < static_cast<int>(model.strand_color_jitter.size())
                                         ? model.strand_color_jitter[s]
                                         : 1.0f;
      continue;
    }
    const float rad = spread * std::sqrt(u01(rng));
    const float a = static_cast<float>(2.0 * kPi) * u01(rng);
    model.hybrid_offset[r] = Vec2(rad * std::cos(a), rad * std::sin(a));
    model.hybrid_color_jitter[r] = 0.85f + 0.3f * u01(rng);
  }
}

}  // namespace hairlod::style
