// A part of collision.cpp's translation unit (see there): the hair–hair response
// (collision.h, step 1). The grid's contacts between the active volumes are turned, eight at a
// time, into pushes (the overlap beyond the pair's rest overlap and the tolerance, at most
// max_push), the approaching speed taken off and friction along the contact; the corrections are
// summed per node in two fixed parts and applied as each node's mean (Jacobi), so the result does
// not depend on threads.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "collide/collision.h"
#include "collide/lanes.h"

namespace hairlod::collide {

namespace {

// m, overlap beyond the rest overlap below this is float rounding (rest and current
// distances are computed along different paths), not contact
constexpr float kRestSlack = 1e-6f;

using ResponseVolume = CollisionScratch::ResponseVolume;
using PairResponse = CollisionScratch::PairResponse;

// What the response and the sum read of hair volume g.
void volumeRecords(const Model& model, const CollisionWorld& world, const HairSegments& segs, int g,
                   ResponseVolume& v, CollisionScratch::SumTarget& target) {
  const SkeletonPool& pool = volumePool(model, segs.group[g] != 0, segs.level[g]);
  const int o = pool.node_offset[segs.skeleton[g]] + segs.index[g];
  const Vec3 fields[4] = {segs.va[g], segs.vb[g], pool.rest_position[o], pool.rest_position[o + 1]};
  for (int e = 0; e < 4; ++e)
    for (int x = 0; x < 3; ++x) v.f[3 * e + x] = fields[e][x];
  v.f[ResponseVolume::kR] = segs.r[g];
  v.f[ResponseVolume::kHalf] = segs.isStrip(g) && !world.restStripWidth().empty()
                                   ? world.restStripWidth()[o + 1].norm()
                                   : 0.0f;
  v.f[14] = v.f[15] = 0.0f;  // (padding to 64 bytes)
  target.node = segs.node[g];
  target.strands = segs.strands[g];
  target.slot =
      static_cast<std::uint8_t>(segs.group[g] ? CollisionScratch::kSlots - 1 : segs.level[g]);
  target.root = segs.index[g] == 0;
}

// How far the cores of volumes x and y may overlap beyond `reach` and still not be pushed
// apart: by as much as their rest cores overlapped, reach less a lower bound of the rest
// cores' distance (0 when that is at least reach). Rest strips count as their centre lines
// less their half widths (a rectangle lies within its half width of its centre line), which
// errs toward letting a pair overlap. Most pairs lie farther apart at rest than their reach:
// the gap between the rest segments' bounds shows that first (with a margin far above the
// float error of the distance, so the answer is what the distance would give); respond()
// tests that gap eight pairs at a time, and the rest distance of the others in lanes too
// (lanes::closestLines), calling this (the distance exact in double) where float cannot pick
// the closest points.
float restAllowance(const ResponseVolume& x, const ResponseVolume& y, float reach) {
  const float half = x.rest_half() + y.rest_half();
  const float rest = std::max(
      0.0f, segmentSegment(x.rest_a(), x.rest_b(), y.rest_a(), y.rest_b()).distance - half);
  return std::max(0.0f, reach - rest);
}
constexpr float kBoundsMargin = 1e-5f;  // m

using lanes::F8;
using lanes::I8;

// Eight 16-float records as sixteen lanes of eight: lane q of out[f] is field f of record q.
void transpose(const ResponseVolume* const rec[8], F8 out[16]) {
  static_assert(sizeof(ResponseVolume) == 16 * sizeof(float));
#if defined(__AVX__)
  for (int half = 0; half < 2; ++half) {
    __m256 r[8];
    for (int q = 0; q < 8; ++q) r[q] = _mm256_load_ps(rec[q]->f + 8 * half);
    __m256 t[8], u[8];
    for (int q = 0; q < 4; ++q) {
      t[2 * q] = _mm256_unpacklo_ps(r[2 * q], r[2 * q + 1]);
      t[2 * q + 1] = _mm256_unpackhi_ps(r[2 * q], r[2 * q + 1]);
    }
    for (int q = 0; q < 2; ++q) {
      u[4 * q + 0] = _mm256_shuffle_ps(t[4 * q], t[4 * q + 2], _MM_SHUFFLE(1, 0, 1, 0));
      u[4 * q + 1] = _mm256_shuffle_ps(t[4 * q], t[4 * q + 2], _MM_SHUFFLE(3, 2, 3, 2));
      u[4 * q + 2] = _mm256_shuffle_ps(t[4 * q + 1], t[4 * q + 3], _MM_SHUFFLE(1, 0, 1, 0));
      u[4 * q + 3] = _mm256_shuffle_ps(t[4 * q + 1], t[4 * q + 3], _MM_SHUFFLE(3, 2, 3, 2));
    }
    for (int q = 0; q < 4; ++q) {
      const __m256 lo = _mm256_permute2f128_ps(u[q], u[q + 4], 0x20);
      const __m256 hi = _mm256_permute2f128_ps(u[q], u[q + 4], 0x31);
      std::memcpy(&out[8 * half + q], &lo, sizeof lo);
      std::memcpy(&out[8 * half + q + 4], &hi, sizeof hi);
    }
  }
#else
  for (int f = 0; f < 16; ++f)
    for (int q = 0; q < 8; ++q) out[f][q] = rec[q]->f[f];
#endif
}

// The push and damping of contacts c[0 .. n) (n ≤ 8, contact q between volumes c[q].a and
// c[q].b), eight at a time: a record for each that pushes (its overlap beyond the pair's
// overlap at rest), in order, appended to `out`.
void respond(const CollisionParams& P, const HairContact* c, int n,
             const std::vector<ResponseVolume>& volumes, std::vector<PairResponse>& out) {
  const ResponseVolume *xs[8], *ys[8];
  F8 dist, nx, ny, nz, s, t;
  for (int q = 0; q < 8; ++q) {
    const HairContact& k = c[q < n ? q : 0];  // spare lanes repeat the first contact
    xs[q] = &volumes[k.a];
    ys[q] = &volumes[k.b];
    dist[q] = k.distance;
    nx[q] = k.normal.x(), ny[q] = k.normal.y(), nz[q] = k.normal.z();
    s[q] = k.at_a, t[q] = k.at_b;
  }
  using V = ResponseVolume;
  F8 x[16], y[16];
  transpose(xs, x);
  transpose(ys, y);
  const F8 reach = x[V::kR] + y[V::kR], half = x[V::kHalf] + y[V::kHalf];
  // the gap between the rest cores' bounds
  F8 gap2{};
  for (int e = 0; e < 3; ++e) {
    const F8 xa = x[V::kRestA + e], xb = x[V::kRestB + e];
    const F8 ya = y[V::kRestA + e], yb = y[V::kRestB + e];
    const F8 xlo = xa < xb ? xa : xb, xhi = xa < xb ? xb : xa;
    const F8 ylo = ya < yb ? ya : yb, yhi = ya < yb ? yb : ya;
    F8 g = ylo - xhi;
    g = g > xlo - yhi ? g : xlo - yhi;
    g = g > 0.0f ? g : F8{};
    gap2 += g * g;
  }
  F8 gap;
  for (int q = 0; q < 8; ++q) gap[q] = std::sqrt(gap2[q]);
  const I8 near_at_rest = gap - half < reach + kBoundsMargin;
  F8 allowed{};
  if (const unsigned near = lanes::maskBits(near_at_rest) & ((1u << n) - 1u); near != 0) {
    // the rest cores' distance in lanes, exact in double (restAllowance) where float cannot
    // pick their closest points
    F8 p1[3], d1[3], p2[3], d2[3];
    for (int e = 0; e < 3; ++e) {
      p1[e] = x[V::kRestA + e], d1[e] = x[V::kRestB + e] - x[V::kRestA + e];
      p2[e] = y[V::kRestA + e], d2[e] = y[V::kRestB + e] - y[V::kRestA + e];
    }
    const lanes::ClosestLines cl = lanes::closestLines(p1, d1, p2, d2);
    F8 rest = cl.distance - half;
    rest = rest > 0.0f ? rest : F8{};
    const F8 over = reach - rest;
    allowed = near_at_rest & cl.valid & (over > 0.0f) ? over : F8{};
    for (unsigned bits = near & ~lanes::maskBits(cl.valid); bits != 0; bits &= bits - 1) {
      const int q = __builtin_ctz(bits);
      allowed[q] = restAllowance(*xs[q], *ys[q], reach[q]);
    }
  }
  const F8 excess = -dist - allowed;
  const I8 touches = excess > kRestSlack;
  // the relative velocity of the two volumes at their closest points: its approaching part
  // taken off (× hair_damping: 1 is inelastic), and Coulomb friction along the contact, by
  // hair_friction × the normal speed removed (that of the push over the frame included)
  F8 vrel[3], vn{};
  const F8 nn[3] = {nx, ny, nz};
  for (int e = 0; e < 3; ++e) {
    const F8 vx = (1.0f - s) * x[V::kVa + e] + s * x[V::kVb + e];
    const F8 vy = (1.0f - t) * y[V::kVa + e] + t * y[V::kVb + e];
    vrel[e] = vy - vx;
    vn += vrel[e] * nn[e];
  }
  F8 push = excess - P.tolerance;
  push = push > 0.0f ? push : F8{};
  push = push < P.max_push ? push : F8{} + P.max_push;
  const F8 damp = vn < 0.0f ? -P.hair_damping * vn : F8{};
  F8 vt[3], vt2{};
  for (int e = 0; e < 3; ++e) {
    vt[e] = vrel[e] - vn * nn[e];
    vt2 += vt[e] * vt[e];
  }
  const F8 vtl = ::hairlod::lanes::vsqrt(vt2);
  F8 slow = P.hair_friction * (damp + push * (1.0f / P.dt));
  slow = slow < vtl ? slow : vtl;
  const F8 along = vtl > 0.0f ? slow / vtl : F8{};
  for (int q = 0; q < n; ++q) {
    if (!touches[q]) continue;
    PairResponse& pr = out.emplace_back();
    pr.volume[0] = c[q].a;
    pr.volume[1] = c[q].b;
    pr.at[0] = s[q];
    pr.at[1] = t[q];
    pr.normal[0] = nx[q], pr.normal[1] = ny[q], pr.normal[2] = nz[q];
    pr.push = push[q];
    for (int e = 0; e < 3; ++e) pr.dv[e] = damp[q] * nn[e][q] - along[q] * vt[e][q];
    pr.allowed = allowed[q];
  }
}

// What the responses and the sums read of each of the scratch's volumes (w.segments).
void allVolumeRecords(const Model& model, const CollisionWorld& world, CollisionScratch& w) {
  const HairSegments& segs = w.segments;
  if (static_cast<int>(w.volumes.size()) < segs.count) {
    w.volumes.resize(segs.count);
    w.targets.resize(segs.count);
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, segs.count, 1024), [&](const auto& r) {
    for (int g = r.begin(); g != r.end(); ++g)
      volumeRecords(model, world, segs, g, w.volumes[g], w.targets[g]);
  });
}

// Adds side e (0: the contact's first volume, moved against the normal; 1: its second) of a
// pushing contact's correction to the sums of the volume's nodes, by its share of the move (the
// other volume's part of the mass) and where along it the contact is.
void addCorrection(const PairResponse& pr, int e,
                   const std::vector<CollisionScratch::SumTarget>& targets,
                   CollisionScratch::NodeSums& w) {
  const CollisionScratch::SumTarget& v = targets[pr.volume[e]];
  const float other = targets[pr.volume[1 - e]].strands;
  const float share = (e == 0 ? -other : other) / (v.strands + other);
  const float px = share * pr.push;
  // one add of eight lanes: the seven sums depend on the last add to the node (often the
  // contact before), which eight scalar adds through memory would wait on one by one
  const CollisionScratch::NodeSum add = {px * pr.normal[0],
                                         px * pr.normal[1],
                                         px * pr.normal[2],
                                         share * pr.dv[0],
                                         share * pr.dv[1],
                                         share * pr.dv[2],
                                         1.0f,
                                         pr.push > 0.0f ? 1.0f : 0.0f};
  const float t = pr.at[e];
  const float f[2] = {v.root ? 0.0f : 1.0f - t, t};  // a root's start follows the head
  for (int k = 0; k < 2; ++k) {
    if (f[k] <= 0.0f) continue;
    const int node = v.node + k;
    CollisionScratch::NodeSum& sum = w.sums[v.slot][node];
    if (sum[6] == 0.0f) w.touched[v.slot].push_back(node);
    sum += f[k] * add;
  }
}

void hairHair(const Model& model, const CollisionWorld& world, State& state,
              const CollisionParams& P, CollisionScratch& w, CollisionStats& out) {
  HairSegments& segs = w.segments;
  constexpr int kParts = CollisionScratch::kSumParts;
  for (CollisionScratch::NodeSums& part : w.parts) {
    for (int k = 0; k < CollisionScratch::kSlots; ++k) {
      const int li = k < kLevelCount ? k : levelIndex(Level::Cluster);
      const std::size_t nn = static_cast<std::size_t>(model.pools[li].node_total);
      grow(part.sums[k], nn, CollisionScratch::NodeSum{});
      part.touched[k].clear();
    }
  }
  allVolumeRecords(model, world, w);
  // each pair's push and damping where the grid finds it, in parallel, kept by grid chunk
  struct Respond final : HairGrid::ContactSink {
    const CollisionParams& P;
    CollisionScratch& w;
    Respond(const CollisionParams& p, CollisionScratch& s) : P(p), w(s) {}
    void chunks(int n) override {
      if (static_cast<int>(w.responses.size()) < n) w.responses.resize(n);
      for (int k = 0; k < n; ++k) w.responses[k].clear();
      w.response_chunks = n;
    }
    void contacts(int k, const HairContact* c, int n) override {
      respond(P, c, n, w.volumes, w.responses[k]);
    }
  } sink(P, w);
  w.grid.findContacts(segs, P.cell_size, sink, w.grid_stats);
  out.hair_pairs_tested = w.grid_stats.tested;
  const int nchunk = w.response_chunks;
  w.chunk_first.assign(static_cast<std::size_t>(nchunk) + 1, 0);
  for (int k = 0; k < nchunk; ++k)
    w.chunk_first[k + 1] = w.chunk_first[k] + static_cast<int>(w.responses[k].size());
  const int nc = w.chunk_first[nchunk];
  out.hair_contacts = nc;
  // summed per node: each part's responses in order into its own sums, then the parts in
  // order per node (so independent of the thread count)
  std::array<int, kParts> capped{}, pushed{}, large{};
  std::array<float, kParts> largest{};
  tbb::parallel_for(0, kParts, [&](int h) {
    const int begin = static_cast<int>(static_cast<std::int64_t>(nc) * h / kParts);
    const int end = static_cast<int>(static_cast<std::int64_t>(nc) * (h + 1) / kParts);
    // the chunk holding response `begin`
    int k = static_cast<int>(std::upper_bound(w.chunk_first.begin(), w.chunk_first.end(), begin) -
                             w.chunk_first.begin()) -
            1;
    for (int j = begin; j < end; ++k) {
      const std::vector<PairResponse>& rs = w.responses[k];
      const int last = std::min(end, w.chunk_first[k + 1]);
      for (; j < last; ++j) {
        const PairResponse& pr = rs[j - w.chunk_first[k]];
        capped[h] += pr.push > 0.0f && pr.push >= P.max_push ? 1 : 0;
        pushed[h] += pr.push > 0.0f ? 1 : 0;
        large[h] += pr.push > kLargePush ? 1 : 0;
        largest[h] = std::max(largest[h], pr.push);
        addCorrection(pr, 0, w.targets, w.parts[h]);
        addCorrection(pr, 1, w.targets, w.parts[h]);
      }
    }
  });
  for (const int c : capped) out.hair_pushes_capped += c;
  for (const int c : large) out.hair_pushes_large += c;
  out.hair_pushes = 0;
  for (const int c : pushed) out.hair_pushes += c;
  for (const float l : largest) out.hair_max_push = std::max(out.hair_max_push, l);
  const int gs = CollisionScratch::kSlots - 1;
  CollisionScratch::NodeSums& sum0 = w.parts[0];
  for (int h = 1; h < kParts; ++h) {
    CollisionScratch::NodeSums& part = w.parts[h];
    for (int slot = 0; slot < CollisionScratch::kSlots; ++slot)
      for (std::size_t k = 0; k < part.touched[slot].size(); ++k) {
        const int node = part.touched[slot][k];
        CollisionScratch::NodeSum& into = sum0.sums[slot][node];
        if (into[6] == 0.0f) sum0.touched[slot].push_back(node);
        into += part.sums[slot][node];
        part.sums[slot][node] = CollisionScratch::NodeSum{};
      }
  }
  // each touched node moves by its mean correction (every touched node once: in parallel)
  for (int li = 0; li < kLevelCount; ++li) {
    NodeState& ns = state.nodes[li];
    const std::vector<int>& touched = sum0.touched[li];
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, touched.size(), 1024), [&](const auto& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) {
        const int node = touched[k];
        CollisionScratch::NodeSum& sum = sum0.sums[li][node];
        // the pushes' mean (over the contacts that push) and the velocity changes' (over all)
        if (sum[7] > 0.0f)
          ns.setPosition(node, ns.position(node) + (1.0f / sum[7]) * Vec3(sum[0], sum[1], sum[2]));
        ns.setVelocity(node, ns.velocity(node) + (1.0f / sum[6]) * Vec3(sum[3], sum[4], sum[5]));
        sum = CollisionScratch::NodeSum{};
      }
    });
  }
  // a group's correction moves every strand of the group alike: cluster by cluster (each
  // cluster's strands lie together in the strand arrays), every node once, in parallel
  if (sum0.touched[gs].empty()) return;
  const SkeletonPool& clusters = model.pool(Level::Cluster);
  const SkeletonPool& strands = model.pool(Level::Strand);
  NodeState& sn = state.level(Level::Strand);
  std::vector<CollisionScratch::NodeSum>& group_sums = sum0.sums[gs];
  tbb::parallel_for(tbb::blocked_range<int>(0, clusters.skeleton_count, 16), [&](const auto& r) {
    for (int c = r.begin(); c != r.end(); ++c) {
      for (int node = clusters.node_offset[c]; node < clusters.node_offset[c + 1]; ++node) {
        CollisionScratch::NodeSum& sum = group_sums[node];
        if (sum[6] == 0.0f) continue;
        const int i = node - clusters.node_offset[c];
        const Vec3 dx = sum[7] > 0.0f ? Vec3((1.0f / sum[7]) * Vec3(sum[0], sum[1], sum[2]))
                                      : Vec3(Vec3::Zero());
        const Vec3 dv = (1.0f / sum[6]) * Vec3(sum[3], sum[4], sum[5]);
        for (int m = clusters.child_begin[c]; m < clusters.child_begin[c + 1]; ++m) {
          const int j = strands.node_offset[m] + i;
          sn.setPosition(j, sn.position(j) + dx);
          sn.setVelocity(j, sn.velocity(j) + dv);
        }
        sum = CollisionScratch::NodeSum{};
      }
    }
  });
}

}  // namespace

HairOverlaps measureHairOverlaps(const Model& model, const CollisionWorld& world,
                                 const State& state, const CollisionParams& params, float slack,
                                 CollisionScratch& w) {
  CollisionParams P = params;
  P.tolerance = std::max(slack, 0.0f);
  P.max_push = std::numeric_limits<float>::infinity();
  HairSegments& segs = w.segments;
  segs.gather(model, state, P.strands_as);
  allVolumeRecords(model, world, w);
  struct Count final : HairGrid::ContactSink {
    const CollisionParams& P;
    CollisionScratch& w;
    std::vector<int> found;
    std::vector<float> deepest;
    float slack;
    Count(const CollisionParams& p, CollisionScratch& s, float l) : P(p), w(s), slack(l) {}
    void chunks(int n) override {
      if (static_cast<int>(w.responses.size()) < n) w.responses.resize(n);
      found.assign(static_cast<std::size_t>(n), 0);
      deepest.assign(static_cast<std::size_t>(n), 0.0f);
    }
    void contacts(int k, const HairContact* c, int n) override {
      std::vector<PairResponse>& rs = w.responses[k];
      rs.clear();
      respond(P, c, n, w.volumes, rs);
      // (push: the overlap beyond the rest overlap less the slack, uncapped)
      for (const PairResponse& pr : rs) {
        if (pr.push <= 0.0f) continue;
        found[k] += 1;
        deepest[k] = std::max(deepest[k], pr.push + slack);
      }
    }
  } sink(P, w, std::max(slack, 0.0f));
  w.grid.findContacts(segs, P.cell_size, sink, w.grid_stats);
  w.response_chunks = 0;  // (the records are not this frame's response)
  HairOverlaps out;
  for (const int f : sink.found) out.count += f;
  for (const float d : sink.deepest) out.deepest = std::max(out.deepest, d);
  return out;
}

}  // namespace hairlod::collide
