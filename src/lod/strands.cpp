#include "lod/strands.h"

#include <tbb/parallel_for.h>

#include <array>
#include <cstdint>

#include "core/frames.h"

namespace hairlod::lod {
namespace {

// where the children of parent skeleton p are shown by its geometry, given the parent's
// nodes x (n of them) and frames f: child c's node i at x[i] + f[i]·parent_offset
void placeChild(const SkeletonPool& child, int c, const Vec3* x, const Frame* f, int n, Vec3* out) {
  const int co = child.node_offset[c];
  for (int i = 0; i < n; ++i) out[i] = x[i] + f[i].toWorld(child.parent_offset[co + i]);
}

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
    std::array<Vec3, kMaxNodes> xs, xc, xk;
    std::array<Frame, kMaxNodes> fs, fc;
    auto nodesOf = [&](Level l, int k, Vec3* x) {  // as drawn (with a geomorph)
      const int o = model.pool(l).node_offset[k];
      for (int i = 0; i < n; ++i) x[i] = state.drawnPosition(l, o + i, sec);
    };
    auto strandsOfCluster = [&](int c, const Vec3* x) {
      nodeFrames([&](int i) { return x[i]; }, n, rootFrame(clusters, c, R), fc.data());
      for (int s = clusters.child_begin[c]; s < clusters.child_begin[c + 1]; ++s) {
        placeChild(strands, s, x, fc.data(), n, xk.data());
        emitStrand(model, s, xk.data(), R, points.data());
      }
    };
    if (level == Level::Strand) {
      for (int s = S.strand_begin; s < S.strand_end; ++s) {
        nodesOf(Level::Strand, s, xk.data());
        emitStrand(model, s, xk.data(), R, points.data());
      }
    } else if (level == Level::Cluster) {
      for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
        nodesOf(Level::Cluster, c, xc.data());
        strandsOfCluster(c, xc.data());
      }
    } else {
      nodesOf(Level::Strip, S.strip, xs.data());
      nodeFrames([&](int i) { return xs[i]; }, n, rootFrame(strips, S.strip, R), fs.data());
      for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
        placeChild(clusters, c, xs.data(), fs.data(), n, xc.data());
        strandsOfCluster(c, xc.data());
      }
    }
  });
}

}  // namespace hairlod::lod
