#include "lod/strands.h"

#include <tbb/parallel_for.h>

#include <algorithm>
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
  PlacedNodes placed;
  renderedStrandNodes(model, state, point_offset, points, placed);
}

void renderedStrandNodes(const Model& model, const State& state,
                         std::vector<std::uint32_t>& point_offset, std::vector<Vec3>& points,
                         PlacedNodes& placed, const PlaceOutside* outside) {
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
  const int ns = static_cast<int>(model.sections.size());
  auto levelOf = [&](int sec) { return layout ? state.section_level[sec] : Level::Strand; };
  // the skeletons placed: the clusters of sections at strips, the strands of sections at
  // clusters or strips
  placed.prepare(model);
  for (int sec = 0; sec < ns; ++sec) {
    const Section& S = model.sections[sec];
    const Level level = levelOf(sec);
    if (level == Level::Strand) continue;
    for (int s = S.strand_begin; s < S.strand_end; ++s)
      placed.skeletons[levelIndex(Level::Strand)].push_back(s);
    if (level == Level::Strip)
      for (int c = S.cluster_begin; c < S.cluster_end; ++c)
        placed.skeletons[levelIndex(Level::Cluster)].push_back(c);
  }
  NodeState& pc = placed.nodes[levelIndex(Level::Cluster)];
  NodeState& pk = placed.nodes[levelIndex(Level::Strand)];
  // children are placed from their parent's simulated (inextensible) nodes (placeChildren),
  // then moved by the parent's geomorph (so their mean is where the parent is drawn), then,
  // with `outside`, taken out of the head and body as a refinement would take them
  // the section's simulated nodes of skeleton k at `l`, and (at clusters or strips) its
  // geomorph's offsets, or false where it has none
  auto nodesOf = [&](int sec, Level l, int k, Vec3* x, Vec3* morph) {
    const int o = model.pool(l).node_offset[k], n = model.pool(l).nodeCount(k);
    const float w = state.section_lod.empty() ? 0.0f : state.section_lod[sec].morph;
    const bool morphing = w > 0.0f && l != Level::Strand;
    for (int i = 0; i < n; ++i) {
      x[i] = state.level(l).position(o + i);
      morph[i] = morphing ? Vec3(w * state.morph_offset[levelIndex(l)][o + i]) : Vec3::Zero();
    }
    return morphing;
  };
  // the clusters of sections at strips
  tbb::parallel_for(0, ns, [&](int sec) {
    if (levelOf(sec) != Level::Strip) return;
    std::array<Vec3, kMaxNodes> x, morph;
    const int k = model.sections[sec].strip;
    nodesOf(sec, Level::Strip, k, x.data(), morph.data());
    placeChildren(strips, k, x.data(), R, clusters, pc);
  });
  if (outside && !placed.skeletons[levelIndex(Level::Cluster)].empty())
    (*outside)(Level::Cluster, pc, placed.skeletons[levelIndex(Level::Cluster)]);
  // the strands of sections at clusters or strips (a strip's geomorph moves its strands)
  tbb::parallel_for(0, ns, [&](int sec) {
    const Level level = levelOf(sec);
    if (level == Level::Strand) return;
    const Section& S = model.sections[sec];
    std::array<Vec3, kMaxNodes> x, morph, strip_morph;
    bool strip_morphing = false;
    if (level == Level::Strip)
      strip_morphing = nodesOf(sec, Level::Strip, S.strip, x.data(), strip_morph.data());
    for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
      bool morphing = strip_morphing;
      if (level == Level::Cluster) {
        morphing = nodesOf(sec, Level::Cluster, c, x.data(), morph.data());
      } else {
        const int o = clusters.node_offset[c];
        for (int i = 0; i < clusters.nodeCount(c); ++i) x[i] = pc.position(o + i);
      }
      placeChildren(clusters, c, x.data(), R, strands, pk,
                    !morphing                 ? nullptr
                    : level == Level::Cluster ? morph.data()
                                              : strip_morph.data());
    }
  });
  if (outside && !placed.skeletons[levelIndex(Level::Strand)].empty())
    (*outside)(Level::Strand, pk, placed.skeletons[levelIndex(Level::Strand)]);
  // every strand skeleton and its hybrid strands
  tbb::parallel_for(0, ns, [&](int sec) {
    const Section& S = model.sections[sec];
    const NodeState& from = levelOf(sec) == Level::Strand ? state.level(Level::Strand) : pk;
    std::array<Vec3, kMaxNodes> x;
    for (int s = S.strand_begin; s < S.strand_end; ++s) {
      const int o = strands.node_offset[s];
      for (int i = 0; i < strands.nodeCount(s); ++i) x[i] = from.position(o + i);
      emitStrand(model, s, x.data(), R, points.data());
    }
  });
}

}  // namespace hairlod::lod
