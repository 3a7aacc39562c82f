#include "collide/hair_segments.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/frames.h"

namespace hairlod::collide {

namespace {

template <class T>
void grow(std::vector<T>& v, int n) {
  if (static_cast<int>(v.size()) < n) v.resize(static_cast<std::size_t>(n));
}

}  // namespace

void HairSegments::resize(int n) {
  count = n;
  for (auto* v : {&ax, &ay, &az, &bx, &by, &bz, &wx, &wy, &wz, &r, &lox, &loy, &loz, &hix, &hiy,
                  &hiz, &strands})
    grow(*v, n);
  for (auto* v : {&node, &skeleton, &section, &index}) grow(*v, n);
  grow(level, n);
  grow(group, n);
  grow(va, n);
  grow(vb, n);
  rects.clear();
}

void HairSegments::setVolume(int g, const Vec3& a, const Vec3& b, const Vec3& w, float radius) {
  ax[g] = a.x(), ay[g] = a.y(), az[g] = a.z();
  bx[g] = b.x(), by[g] = b.y(), bz[g] = b.z();
  wx[g] = w.x(), wy[g] = w.y(), wz[g] = w.z();
  r[g] = radius;
  const Vec3 ext = w.cwiseAbs() + Vec3::Constant(radius);
  const Vec3 lo = a.cwiseMin(b) - ext, hi = a.cwiseMax(b) + ext;
  lox[g] = lo.x(), loy[g] = lo.y(), loz[g] = lo.z();
  hix[g] = hi.x(), hiy[g] = hi.y(), hiz[g] = hi.z();
  if (g < static_cast<int>(rects.size())) rects[g] = detail::toRectD(rect(g));
}

RectSSV stripVolume(const Vec3& a, const Vec3& b, const Vec3& w, float radius) {
  const Vec3 d = b - a;
  const float len = d.norm(), wl = w.norm();
  RectSSV out;
  out.c = 0.5f * (a + b);
  // w is ⊥ d by construction; a zero length or width leaves its direction free (⊥ the other)
  if (len > 1e-12f) {
    out.u = d / len;
    out.v = wl > 1e-12f ? Vec3(w / wl) : out.u.unitOrthogonal();
  } else {
    out.v = wl > 1e-12f ? Vec3(w / wl) : Vec3(0, 1, 0);
    out.u = out.v.unitOrthogonal();
  }
  out.hu = 0.5f * len;
  out.hv = wl;
  out.r = radius;
  return out;
}

RectSSV HairSegments::rect(int s) const {
  return stripVolume({ax[s], ay[s], az[s]}, {bx[s], by[s], bz[s]}, {wx[s], wy[s], wz[s]}, r[s]);
}

void HairSegments::gather(const Model& model, const State& state, StrandVolumes strands_as) {
  // the active skeletons (or strand groups), level by level, and where their segments start
  runs.clear();
  int total = 0;
  const int strand_li = levelIndex(Level::Strand);
  const SkeletonPool& clusters = model.pool(Level::Cluster);
  for (int li = 0; li < kLevelCount; ++li) {
    const Level lv = static_cast<Level>(li);
    // (a model without a level-of-detail layout has no groups: its strands go one by one)
    const bool groups =
        li == strand_li && strands_as == StrandVolumes::Groups && !clusters.child_begin.empty();
    const SkeletonPool& pool = volumePool(model, groups, li);
    for (int s = 0; s < pool.skeleton_count; ++s) {
      if (!sectionSimulated(state, lv, pool.section[s])) continue;
      runs.push_back({li, s, total, groups ? 1 : 0});
      total += pool.nodeCount(s) - 1;
    }
  }
  resize(total);
  // the strips come first (level order): their rectangles are kept
  int strip_volumes = 0;
  for (const Run& run : runs)
    if (run.level == levelIndex(Level::Strip))
      strip_volumes += volumePool(model, run.group != 0, run.level).nodeCount(run.skeleton) - 1;
  rects.resize(strip_volumes);

  const Mat3 R = state.head_rotation;
  const SkeletonPool& strand_pool = model.pool(Level::Strand);
  const NodeState& strand_nodes = state.level(Level::Strand);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, runs.size(), 32), [&](const auto& range) {
    Frame frames[kMaxNodes];
    Vec3 mean[kMaxNodes], mean_v[kMaxNodes];
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      const Run& run = runs[k];
      const Level lv = static_cast<Level>(run.level);
      const SkeletonPool& pool = volumePool(model, run.group != 0, run.level);
      const NodeState& ns = state.nodes[run.level];
      const int s = run.skeleton, o = pool.node_offset[s], n = pool.nodeCount(s);
      float weight = strandsOf(model, lv, s);
      if (run.group) {
        // the group's volume: around the mean of its strands' nodes, as thick as its cluster
        const int c0 = pool.child_begin[s], c1 = pool.child_begin[s + 1];
        weight = float(c1 - c0);
        for (int i = 0; i < n; ++i) {
          Vec3 m = Vec3::Zero(), mv = Vec3::Zero();
          for (int c = c0; c < c1; ++c) {
            m += strand_nodes.position(strand_pool.node_offset[c] + i);
            mv += strand_nodes.velocity(strand_pool.node_offset[c] + i);
          }
          mean[i] = m / weight;
          mean_v[i] = mv / weight;
        }
      }
      const bool strip = lv == Level::Strip && !pool.half_width.empty();
      if (strip)
        nodeFrames([&](int i) { return ns.position(o + i); }, n, rootFrame(pool, s, R), frames);
      for (int i = 0; i + 1 < n; ++i) {
        const int g = run.first + i;
        const Vec3 a = run.group ? mean[i] : ns.position(o + i);
        const Vec3 b = run.group ? mean[i + 1] : ns.position(o + i + 1);
        Vec3 w = Vec3::Zero();
        if (strip) {
          // the half width at the segment's tip, in the frame of the segment (z along it)
          w = stripCoreWidth(pool, o + i + 1, frames[i + 1]);
        }
        const float rad = std::max(pool.radius[o + i], pool.radius[o + i + 1]);
        setVolume(g, a, b, w, rad);
        va[g] = run.group ? mean_v[i] : ns.velocity(o + i);
        vb[g] = run.group ? mean_v[i + 1] : ns.velocity(o + i + 1);
        node[g] = o + i;
        skeleton[g] = s;
        section[g] = pool.section[s];
        index[g] = i;
        strands[g] = weight;
        level[g] = static_cast<std::uint8_t>(run.level);
        group[g] = static_cast<std::uint8_t>(run.group);
      }
    }
  });
  double sum = 0.0;
  for (const Run& run : runs) {
    const SkeletonPool& pool = volumePool(model, run.group != 0, run.level);
    const int o = pool.node_offset[run.skeleton];
    for (int i = 0; i + 1 < pool.nodeCount(run.skeleton); ++i) sum += pool.segment_length[o + i];
  }
  mean_length = total > 0 ? static_cast<float>(sum / total) : 0.0f;
}

}  // namespace hairlod::collide
