// A part of collision.cpp's translation unit (see there): the measures of what the response
// left (collision.h): the hair–hair pairs' overlap after the whole response (hairOverlap) and
// the deepest node inside the head or body (maxPenetration). They read the state and the
// frame's contacts and move nothing.
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>

#include "collide/collision.h"
#include "collide/lanes.h"

namespace hairlod::collide {

namespace {

using lanes::F8;
using PairResponse = CollisionScratch::PairResponse;

}  // namespace

float hairOverlap(const Model& model, const CollisionWorld& world, const State& state,
                  const CollisionParams& P, CollisionScratch& w) {
  if (P.hair && P.hair_hair == CollisionParams::HairHair::Volume)
    return measureHairOverlaps(model, world, state, P, 0.0f, w).deepest;
  if (!P.hair || w.response_chunks == 0) return 0.0f;
  HairSegments& segs = w.after;
  segs.gather(model, state, P.strands_as);
  if (segs.count != w.segments.count) return 0.0f;  // (the same active volumes, in order)
  tbb::combinable<float> worst(0.0f);
  tbb::parallel_for(0, w.response_chunks, [&](int k) {
    float& d = worst.local();
    // the exact distance of a pair with a strip; two lines eight at a time in float lanes
    // (lanes::closestLines, the grid's own test), in double where float cannot pick their
    // closest points
    const std::vector<PairResponse>& rs = w.responses[k];
    int batch[8], n = 0;
    const auto exact = [&](const PairResponse& pr) {
      const int a = pr.volume[0], b = pr.volume[1];
      const float gap = segs.isStrip(a) && segs.isStrip(b) ? distance(segs.rect(a), segs.rect(b))
                        : segs.isStrip(a)                  ? distance(segs.rect(a), segs.line(b))
                        : segs.isStrip(b)                  ? distance(segs.line(a), segs.rect(b))
                                                           : distance(segs.line(a), segs.line(b));
      d = std::max(d, -gap - pr.allowed);
    };
    const auto flush = [&]() {
      F8 p1[3], d1[3], p2[3], d2[3], reach, allowed;
      for (int q = 0; q < 8; ++q) {
        const PairResponse& pr = rs[batch[q < n ? q : 0]];
        const int a = pr.volume[0], b = pr.volume[1];
        const float pa[3] = {segs.ax[a], segs.ay[a], segs.az[a]};
        const float qa[3] = {segs.bx[a], segs.by[a], segs.bz[a]};
        const float pb[3] = {segs.ax[b], segs.ay[b], segs.az[b]};
        const float qb[3] = {segs.bx[b], segs.by[b], segs.bz[b]};
        for (int e = 0; e < 3; ++e) {
          p1[e][q] = pa[e], d1[e][q] = qa[e] - pa[e];
          p2[e][q] = pb[e], d2[e][q] = qb[e] - pb[e];
        }
        reach[q] = segs.r[a] + segs.r[b];
        allowed[q] = pr.allowed;
      }
      const lanes::ClosestLines cl = lanes::closestLines(p1, d1, p2, d2);
      const F8 over = reach - cl.distance - allowed;
      for (int q = 0; q < n; ++q)
        if (cl.valid[q])
          d = std::max(d, over[q]);
        else
          exact(rs[batch[q]]);
      n = 0;
    };
    for (int j = 0; j < static_cast<int>(rs.size()); ++j) {
      const PairResponse& pr = rs[j];
      if (segs.isStrip(pr.volume[0]) || segs.isStrip(pr.volume[1])) {
        exact(pr);
        continue;
      }
      batch[n++] = j;
      if (n == 8) flush();
    }
    if (n > 0) flush();
  });
  return worst.combine([](float x, float y) { return std::max(x, y); });
}

float maxPenetration(const Model& model, const CollisionWorld& world, const State& state,
                     const RigidMotion& head) {
  Collider cols[2];
  const int ncol = colliders(world, head, cols);
  float worst = 0.0f;
  for (int li = 0; li < kLevelCount; ++li) {
    const Level lv = static_cast<Level>(li);
    const SkeletonPool& pool = model.pools[li];
    const NodeState& ns = state.nodes[li];
    for (int s = 0; s < pool.skeleton_count; ++s) {
      if (!sectionSimulated(state, lv, pool.section[s])) continue;
      for (int i = pool.node_offset[s] + 1; i < pool.node_offset[s + 1]; ++i)
        for (int c = 0; c < ncol; ++c) {
          MeshContact hit;
          if (cols[c].bvh->closestToPoint(cols[c].toLocal(ns.position(i)), 1.0f, hit) && hit.inside)
            worst = std::max(worst, hit.distance);
        }
    }
  }
  return worst;
}

}  // namespace hairlod::collide
