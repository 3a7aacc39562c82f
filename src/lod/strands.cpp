#include "lod/strands.h"

#include <tbb/parallel_for.h>

#include <array>
#include <cstdint>

#include "core/frames.h"
#include "lod/transition.h"

namespace hairlod::lod {
namespace {

// the strand skeleton's nodes x and its hybrid strands, into the rendered points
void emitStrand(const Model& model, int s, const Vec3* x, const Mat3& rotation, Vec3* points) {
  const SkeletonPool& strands = model.pool(Level::Strand);
  hybridStrands(model, s, x, rotation,
                points + static_cast<std::size_t>(strands.node_offset[s]) * model.hybrid);
}

}  // namespace

void hybridStrands(const Model& model, int s, const Vec3* x, const Mat3& rotation, Vec3* dst) {
  const SkeletonPool& strands = model.pool(Level::Strand);
  const int n = strands.nodeCount(s), h = model.hybrid;
  for (int i = 0; i < n; ++i) dst[i] = x[i];
  if (h == 1) return;
  std::array<Frame, kMaxNodes> f;
  nodeFrames([&](int i) { return x[i]; }, n, rootFrame(strands, s, rotation), f.data());
  for (int j = 1; j < h; ++j) {
    const Vec2 o = model.hybrid_offset[s * h + j];
    Vec3* d = dst + j * n;
    for (int i = 0; i < n; ++i) d[i] = x[i] + o.x() * f[i].x + o.y() * f[i].y;
  }
}

void renderedStrandNodes(const Model& model, const State& state,
                         std::vector<std::uint32_t>& point_offset, std::vector<Vec3>& points) {
  const SkeletonPool& strips = model.pool(Level::Strip);
  const SkeletonPool& clusters = model.pool(Level::Cluster);
  const SkeletonPool& strands = model.pool(Level::Strand);
  const int h = model.hybrid;
  const int nr = model.renderedStrandCount();
  point_offset.resize(static_cast<std::size_t>(nr) + 1);
  for (int r = 0; r < nr; ++r)
    point_offset[r] = static_cast<std::uint32_t>(renderedPointOffset(model, r));
  point_offset[nr] = static_cast<std::uint32_t>(strands.node_total * h);
  points.resize(static_cast<std::size_t>(strands.node_total) * h);
  const Mat3 R = state.head_rotation;
  const bool layout = !clusters.parent_offset.empty() && !strands.parent_offset.empty();
  tbb::parallel_for(0, static_cast<int>(model.sections.size()), [&](int sec) {
    const Section& S = model.sections[sec];
    const int n = S.node_count;
    Level level = state.section_level[sec];
    if (!layout) level = Level::Strand;
    // children are placed from their parent's simulated (inextensible) nodes, then moved
    // by the parent's geomorph, so their mean is where the parent is drawn
    std::array<Vec3, kMaxNodes> xs, xc, xk, morph;
    std::array<Frame, kMaxNodes> rest, cur;
    bool morphing = false;
    auto nodesOf = [&](Level l, int k, Vec3* x) {
      const int o = model.pool(l).node_offset[k];
      const float w = state.section_lod.empty() ? 0.0f : state.section_lod[sec].morph;
      morphing = w > 0.0f && l != Level::Strand;
      for (int i = 0; i < n; ++i) {
        x[i] = state.level(l).position(o + i);
        morph[i] = morphing ? Vec3(w * state.morph_offset[levelIndex(l)][o + i]) : Vec3::Zero();
      }
    };
    auto emit = [&](int s) {
      if (morphing)
        for (int i = 0; i < n; ++i) xk[i] += morph[i];
      emitStrand(model, s, xk.data(), R, points.data());
    };
    auto strandsOfCluster = [&](int c, const Vec3* x) {
      restFrames(clusters, c, rest.data());
      nodeFrames([&](int i) { return x[i]; }, n, rootFrame(clusters, c, R), cur.data());
      for (int s = clusters.child_begin[c]; s < clusters.child_begin[c + 1]; ++s) {
        placeChild(strands, s, x, rest.data(), cur.data(), n, xk.data());
        emit(s);
      }
    };
    if (level == Level::Strand) {
      for (int s = S.strand_begin; s < S.strand_end; ++s) {
        nodesOf(Level::Strand, s, xk.data());
        emit(s);
      }
    } else if (level == Level::Cluster) {
      for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
        nodesOf(Level::Cluster, c, xc.data());
        strandsOfCluster(c, xc.data());
      }
    } else {
      nodesOf(Level::Strip, S.strip, xs.data());
      std::array<Frame, kMaxNodes> srest, scur;
      restFrames(strips, S.strip, srest.data());
      nodeFrames([&](int i) { return xs[i]; }, n, rootFrame(strips, S.strip, R), scur.data());
      for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
        placeChild(clusters, c, xs.data(), srest.data(), scur.data(), n, xc.data());
        strandsOfCluster(c, xc.data());
      }
    }
  });
}

}  // namespace hairlod::lod
