#include "collide/collision.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "collide/lanes.h"
#include "core/frames.h"

namespace hairlod::collide {

namespace {

constexpr int kRounds = 4;        // turns of a segment out of the meshes per node
constexpr float kMargin = 0.04f;  // m, beyond its reach a query looks this far (clearance)
constexpr float kFar = 10.0f;     // m, a bound that finds the surface from anywhere
// m, a push goes this much beyond the reach: the next round's query, in float, finds the
// segment clear rather than a rounding short of it, and a segment resting on the head keeps
// a clearance that lets small motions skip the next frame's query
constexpr float kPushSlack = 2e-4f;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kTouching = 1e-7f;  // m, a core this near the surface touches or crosses it
// m, overlap beyond the rest overlap below this is float rounding (rest and current
// distances are computed along different paths), not contact
constexpr float kRestSlack = 1e-6f;

// One mesh the hair collides with, and where it is this frame.
struct Collider {
  const MeshBvh* bvh;
  const DistanceField* field;
  Mat3 R;  // mesh frame → world
  Vec3 T;
  Mat3 dR;
  Vec3 dT;
  Vec3 toLocal(const Vec3& w) const { return R.transpose() * (w - T); }
  Vec3 velocity(const Vec3& local) const { return dR * local + dT; }
};

int colliders(const CollisionWorld& world, const RigidMotion& head, Collider out[2]) {
  int n = 0;
  if (!world.head().empty())
    out[n++] = {&world.head(), &world.headField(), head.R, head.T, head.dR, head.dT};
  // the body follows the head's translation only
  if (!world.body().empty())
    out[n++] = {&world.body(), &world.bodyField(), Mat3::Identity(), head.T, Mat3::Zero(), head.dT};
  return n;
}

template <class T>
void grow(std::vector<T>& v, std::size_t n, const T& value) {
  if (v.size() < n) v.resize(n, value);
}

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
  const I8 pushes = excess > kRestSlack;
  // the approaching speed of the two volumes at their closest points, damped
  F8 vn{};
  const F8 nn[3] = {nx, ny, nz};
  for (int e = 0; e < 3; ++e) {
    const F8 vx = (1.0f - s) * x[V::kVa + e] + s * x[V::kVb + e];
    const F8 vy = (1.0f - t) * y[V::kVa + e] + t * y[V::kVb + e];
    vn += (vy - vx) * nn[e];
  }
  const F8 push = excess < P.max_push ? excess : F8{} + P.max_push;
  const F8 damp = vn < 0.0f ? -P.hair_damping * vn : F8{};
  for (int q = 0; q < n; ++q) {
    if (!pushes[q]) continue;
    PairResponse& pr = out.emplace_back();
    pr.volume[0] = c[q].a;
    pr.volume[1] = c[q].b;
    pr.at[0] = s[q];
    pr.at[1] = t[q];
    pr.normal[0] = nx[q], pr.normal[1] = ny[q], pr.normal[2] = nz[q];
    pr.push = push[q];
    pr.damp = damp[q];
    pr.allowed = allowed[q];
  }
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
  const float px = share * pr.push, pv = share * pr.damp;
  // one add of eight lanes: the seven sums depend on the last add to the node (often the
  // contact before), which eight scalar adds through memory would wait on one by one
  const CollisionScratch::NodeSum add = {px * pr.normal[0],
                                         px * pr.normal[1],
                                         px * pr.normal[2],
                                         pv * pr.normal[0],
                                         pv * pr.normal[1],
                                         pv * pr.normal[2],
                                         1.0f,
                                         0.0f};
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
  // what the responses and the sums read of each volume
  if (static_cast<int>(w.volumes.size()) < segs.count) {
    w.volumes.resize(segs.count);
    w.targets.resize(segs.count);
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, segs.count, 1024), [&](const auto& r) {
    for (int g = r.begin(); g != r.end(); ++g)
      volumeRecords(model, world, segs, g, w.volumes[g], w.targets[g]);
  });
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
  std::array<int, kParts> capped{};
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
        capped[h] += pr.push >= P.max_push ? 1 : 0;
        addCorrection(pr, 0, w.targets, w.parts[h]);
        addCorrection(pr, 1, w.targets, w.parts[h]);
      }
    }
  });
  for (const int c : capped) out.hair_pushes_capped += c;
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
        const float inv = 1.0f / sum[6];
        ns.setPosition(node, ns.position(node) + inv * Vec3(sum[0], sum[1], sum[2]));
        ns.setVelocity(node, ns.velocity(node) + inv * Vec3(sum[3], sum[4], sum[5]));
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
        const float inv = 1.0f / sum[6];
        const Vec3 dx = inv * Vec3(sum[0], sum[1], sum[2]), dv = inv * Vec3(sum[3], sum[4], sum[5]);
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

// Sets node's final position q (its parent's end p) and its velocity: no stretching velocity
// relative to the parent and, where it touched a surface (outward `normal`, moving at
// `surface_velocity`), no speed into the surface and Coulomb friction along it; with
// `stick`, no speed along it either (only away from it).
[[gnu::always_inline]] inline void setResponse(NodeState& ns, int node, const Vec3& p,
                                               const Vec3& q, bool touched, const Vec3& normal,
                                               const Vec3& surface_velocity, float friction,
                                               bool stick = false) {
  ns.setPosition(node, q);
  const Vec3 d = (q - p).normalized();
  Vec3 v = ns.velocity(node);
  v -= d * (v - ns.velocity(node - 1)).dot(d);
  if (touched) {
    Vec3 vr = v - surface_velocity;
    const float vn = vr.dot(normal);
    if (vn < 0.0f) {
      const Vec3 vt = vr - vn * normal;
      const float vt_len = vt.norm();
      const float keep = vt_len > 1e-12f ? std::max(0.0f, 1.0f - friction * -vn / vt_len) : 0.0f;
      vr = keep * vt;
    }
    if (stick) vr = std::max(0.0f, vr.dot(normal)) * normal;
    v = surface_velocity + vr;
  }
  ns.setVelocity(node, v);
}

// The tip of segment p → q (length len) turned so that the segment leaves p on the outer side
// of the tangent plane with outward normal n, by a little: outside a locally convex surface
// whenever p is outside.
[[gnu::always_inline]] inline Vec3 turnOntoTangentPlane(const Vec3& p, const Vec3& q, float len,
                                                        const Vec3& n) {
  Vec3 d = (q - p).normalized();
  d -= n * (std::min(d.dot(n), 0.0f) - 0.01f);
  return p + len * d.normalized();
}

// The last resort for the tip q of segment p → q (length len) found inside a surface after
// the rounds: turned onto the tangent plane of each surface it is inside (insideOf(x, c,
// outward): whether x is inside surface c, and its outward normal there). With two surfaces,
// a tip still inside one sits in the concave crease where they meet (the neck entering the
// body), where a turn out of one goes into the other, or inside both where the solids
// overlap: the segment then leaves p along the bisector of the surfaces' outward directions
// at p (outwardAt(p, c), zero where there is none), the way out of the crease.
template <class InsideOf, class OutwardAt>
Vec3 turnOutOfSurfaces(const Vec3& p, Vec3 q, float len, int ncol, const InsideOf& insideOf,
                       const OutwardAt& outwardAt) {
  bool inside = false;
  Vec3 outward;
  for (int c = 0; c < ncol; ++c) {
    if (!insideOf(q, c, outward)) continue;
    q = turnOntoTangentPlane(p, q, len, outward);
    inside = true;
  }
  if (!inside || ncol < 2 || !(insideOf(q, 0, outward) || insideOf(q, 1, outward))) return q;
  Vec3 away = Vec3::Zero();
  for (int c = 0; c < ncol; ++c) away += outwardAt(p, c);
  return away.squaredNorm() > 1e-12f ? Vec3(p + len * away.normalized()) : q;
}

// Head and body for one skeleton, root outward: the segments in contact, the queries made
// and the deepest node left inside.
struct SkeletonResult {
  int contacts = 0, queries = 0;
  float penetration = 0.0f;
  void add(const SkeletonResult& r) {
    contacts += r.contacts;
    queries += r.queries;
    penetration = std::max(penetration, r.penetration);
  }
  void addTo(CollisionStats& out) const {
    out.head_contacts += contacts;
    out.head_queries += queries;
    out.max_penetration = std::max(out.max_penetration, penetration);
  }
};

// The segment ending at `node` (the index-th of its skeleton) as the head and body see it:
// its parent end (final), its rest length and its reach (the larger node radius plus the
// offset).
struct SkeletonSegment {
  int node, index;
  Vec3 p;
  float length, reach;
};

// What a segment's response found: whether it touched a surface, the outward normal there
// and the surface's velocity.
struct SurfaceContact {
  bool touched = false;
  bool stick = false;  // speed along the surface taken off too (a strip's edge: see meshesForStrip)
  Vec3 normal = Vec3::UnitY(), velocity = Vec3::Zero();
};

// How far a strand's drawn curve leaves the chord of the segment ending at `node` (the
// index-th of its skeleton, of n nodes): the four-point scheme's inserted point less the
// chord's midpoint, |p_{i−1} + p_i − p_{i−2} − p_{i+1}| / 16 (ends reflected as the scheme's,
// lod/drawn_points.h), from the nodes as they are now. Where the hair bends into a crease (the
// neck entering the shoulders) the curve bulges toward the surface by this much, so a strand
// segment keeps it beyond its reach. Strips and clusters are drawn as surfaces around their
// nodes, which their reach already holds.
inline float curveBulge(const SkeletonPool& pool, const NodeState& ns, int node, int index) {
  const Vec3 b = ns.position(node - 1), c = ns.position(node);
  const Vec3 a = index > 1 ? ns.position(node - 2) : Vec3(2.0f * b - c);
  // (a skeleton's last node has no segment of its own: length 0)
  const Vec3 d = pool.segment_length[node] > 0.0f ? ns.position(node + 1) : Vec3(2.0f * c - b);
  return (b + c - a - d).norm() * (1.0f / 16.0f);
}

// The reach of the segment ending at `node`: its larger node radius and the offset, and for a
// strand (a pool without children) the bulge of its drawn curve.
inline float segmentReach(const SkeletonPool& pool, const NodeState& ns, int node, int index,
                          const CollisionParams& P) {
  const float reach = std::max(pool.radius[node - 1], pool.radius[node]) + P.offset;
  return pool.child_begin.empty() ? reach + curveBulge(pool, ns, node, index) : reach;
}

// The segment ending at `node` (the index-th of its skeleton, its parent final):
// resolve(segment, q, contact, result) moves its tip q out of the surfaces, then the node
// takes q and its velocity response.
template <class Resolve>
void walkNode(const SkeletonPool& pool, NodeState& ns, int node, int index,
              const CollisionParams& P, const Resolve& resolve, SkeletonResult& res) {
  const SkeletonSegment seg{node, index, ns.position(node - 1), pool.segment_length[node - 1],
                            segmentReach(pool, ns, node, index, P)};
  Vec3 q = ns.position(node);
  SurfaceContact sc;
  resolve(seg, q, sc, res);
  if (sc.touched) ++res.contacts;
  setResponse(ns, node, seg.p, q, sc.touched, sc.normal, sc.velocity, P.friction, sc.stick);
}

// Walks skeleton s from the root outward, node by node (walkNode).
template <class Resolve>
SkeletonResult walkSkeleton(const SkeletonPool& pool, NodeState& ns, int s,
                            const CollisionParams& P, const Resolve& resolve) {
  SkeletonResult res;
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) walkNode(pool, ns, o + i, i, P, resolve, res);
  return res;
}

// Head and body by their hierarchies for one skeleton (see collision.h).
SkeletonResult meshesForSkeleton(const SkeletonPool& pool, NodeState& ns, int s,
                                 const Collider* cols, int ncol, const CollisionParams& P,
                                 std::array<CollisionScratch::Clearance, 2>& cache, int seed[2]) {
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  float parent_clear[2] = {-kInf, -kInf};  // per mesh: the clearance of the root (unknown)
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const int node = seg.node, i = seg.index;
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    bool &touched = sc.touched, moved = false, crossed = false;
    Vec3 &normal = sc.normal, &surface_velocity = sc.velocity;
    // the tip where the last push found the segment outside, and by how much
    Vec3 pushed_from = q;
    float pushed_clear = 0.0f;
    float seen[2] = {-kInf, -kInf};  // per mesh: the clearance found for the segment as queried
    for (int round = 0; round < kRounds; ++round) {
      // the length from the final parent first, so that what is queried is what stays
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      moved = crossed = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        CollisionScratch::Clearance& cl = cache[c];
        const Vec3 la = col.toLocal(p), lb = col.toLocal(q);
        // a lower bound of the segment's clearance now (signed distance is 1-Lipschitz):
        // it was outside by cl.distance at (cl.a, cl.b), and its ends moved by `shift`
        // since; and it lies within its length of its parent's end, whose clearance this
        // frame is at least parent_clear
        const float shift = std::max((la - cl.a[node]).norm(), (lb - cl.b[node]).norm());
        const float own = cl.distance[node] >= 0.0f ? cl.distance[node] - shift : -kInf;
        const float clear = std::max(own, parent_clear[c] - len);
        if (clear >= reach) {
          if (clear > own) cl.distance[node] = clear, cl.a[node] = la, cl.b[node] = lb;
          seen[c] = clear;
          continue;
        }
        // a segment found clear last time whose parent is clear of the surface this frame (so
        // its parent end is outside): first its bound by the field's exact vertex values (a
        // few samples along it), then by the hierarchy's float distances (below)
        if (i > 1 && parent_clear[c] >= reach && own > -kInf && !col.field->empty()) {
          const float lower = col.field->segmentClearance(la, lb, reach);
          if (lower >= reach) {
            cl.distance[node] = seen[c] = lower, cl.a[node] = la, cl.b[node] = lb;
            continue;
          }
        }
        ++res.queries;
        // not found within `look` means outside by more: the segment is not deeper inside
        // than its lower bound allows (the shift bounds that too, and looking that much
        // farther keeps a clearance that lasts)
        const float look = own > -kInf     ? reach + kMargin + shift
                           : clear > -kInf ? reach + kMargin + std::max(0.0f, -clear)
                                           : kFar;
        MeshContact hit;
        // the root segment starts on the scalp, which it always touches: only its tip is
        // queried. The hint: this segment's triangle last time, else its parent's, else (a
        // root segment) the root segment's of the skeleton before (both near it)
        const int hint = cl.hint[node] >= 0 ? cl.hint[node] : i > 1 ? cl.hint[node - 1] : seed[c];
        cl.a[node] = la;
        cl.b[node] = lb;
        // a segment found clear last time whose parent is clear of the surface this frame
        // (so its parent end is outside) is first shown clear if it can be: the float
        // distances bound its distance from below without an exact test, and a segment
        // farther than its reach from the surface lies wholly on its parent end's side of
        // it. The rest (and the few this cannot clear) take the exact query. This changes
        // the cost, never the result.
        if (i > 1 && parent_clear[c] >= reach && own > -kInf) {
          float lower;
          int triangle;
          if (!col.bvh->segmentClearance(la, lb, look, lower, triangle, hint)) {
            cl.distance[node] = seen[c] = look;
            continue;
          }
          if (lower >= reach) {
            cl.hint[node] = triangle;
            cl.distance[node] = seen[c] = lower;
            continue;
          }
        }
        const bool found = i == 1 ? col.bvh->closestToPoint(lb, look, hit, hint)
                                  : col.bvh->closestToSegment(la, lb, look, hit, hint);
        if (!found) {
          cl.distance[node] = seen[c] = look;
          continue;
        }
        cl.hint[node] = hit.triangle;
        const bool outside = hit.distance > kTouching && !hit.inside;
        if (outside && hit.distance >= reach) {
          cl.distance[node] = seen[c] = hit.distance;
          continue;
        }
        cl.distance[node] = -1.0f;  // in contact: unknown until it is queried again
        seen[c] = -kInf;
        Vec3 dq;
        if (outside) {
          // turn the segment about p so that its closest point leaves by the shortfall
          const float t = i == 1 ? 1.0f : std::max(hit.t, 0.2f);
          dq = ((reach + kPushSlack - hit.distance) / t) * hit.normal;
          pushed_from = q;
          pushed_clear = hit.distance;
        } else {
          // the core crosses the surface or lies inside: the tip node is inside (its parent
          // is outside); put it back on the surface at its reach
          MeshContact tip;
          if (i > 1 && col.bvh->closestToPoint(lb, len + look, tip, hit.triangle) && tip.inside)
            hit = tip;
          dq = hit.on_mesh + (reach + kPushSlack) * hit.normal - lb;
          crossed = true;
        }
        q += col.R * dq;
        normal = col.R * hit.normal;
        surface_velocity = col.velocity(hit.on_mesh);
        moved = touched = true;
      }
      // every mesh found the final segment clear (or skipped it); or, with one mesh, the
      // segment was outside it and only short of its reach (within its offset from the
      // surface): turned out of the nearest triangle's reach, it is not verified again this
      // frame (another triangle may still be within the offset, which the next frame's query
      // finds). Two meshes are verified: a push out of one can go into the other.
      if (!moved || (!crossed && ncol == 1)) break;
    }
    if (moved && !crossed && ncol == 1) {
      // the tip, measured (near the triangle it left, which seeds the search); unless it
      // moved less than the segment's distance from the surface where it was pushed from:
      // then no point of the straight way there can have reached the surface (distance is
      // 1-Lipschitz), so it is outside still (a shallow push, most resting hair); or the
      // field's vertex values show it outside (98 % of the rest on the shaking benchmark)
      q = p + len * (q - p).normalized();
      MeshContact chk;
      CollisionScratch::Clearance& cl = cache[0];
      constexpr float kRoundingSlack = 1e-6f;  // m, far above the float error of the two
      const Vec3 local = cols[0].toLocal(q);
      if ((q - pushed_from).norm() >= pushed_clear - kRoundingSlack &&
          !(cols[0].field->clearance(local) > 0.0f) &&
          cols[0].bvh->closestToPoint(local, kFar, chk, cl.hint[node]) && chk.inside)
        res.penetration = std::max(res.penetration, chk.distance);
    } else if (moved) {
      // the rounds ended with a move: restore the length, and if the tip is still inside
      // turn it out (turnOutOfSurfaces: onto the tangent plane there, outside a locally convex
      // surface whenever the parent is outside); then measure what is left
      q = p + len * (q - p).normalized();
      q = turnOutOfSurfaces(
          p, q, len, ncol,
          [&](const Vec3& x, int c, Vec3& outward) {
            MeshContact chk;
            if (!cols[c].bvh->closestToPoint(cols[c].toLocal(x), kFar, chk) || !chk.inside)
              return false;
            outward = cols[c].R * chk.normal;
            return true;
          },
          [&](const Vec3& x, int c) {
            MeshContact at;
            return cols[c].bvh->closestToPoint(cols[c].toLocal(x), kFar, at)
                       ? Vec3(cols[c].R * at.normal)
                       : Vec3(Vec3::Zero());
          });
      for (int c = 0; c < ncol; ++c) {
        MeshContact chk;
        cache[c].distance[node] = -1.0f;
        if (cols[c].bvh->closestToPoint(cols[c].toLocal(q), kFar, chk) && chk.inside)
          res.penetration = std::max(res.penetration, chk.distance);
      }
    }
    // the next segment's parent: what was found holds if the segment did not move after
    for (int c = 0; c < ncol; ++c) parent_clear[c] = moved ? -kInf : seen[c];
  };
  const SkeletonResult res = walkSkeleton(pool, ns, s, P, resolve);
  for (int c = 0; c < ncol && n > 1; ++c)
    if (cache[c].hint[o + 1] >= 0) seed[c] = cache[c].hint[o + 1];
  return res;
}

// Head and body by their hierarchies for one strip, root outward. A strip segment is the box
// of its clusters (paper §5.3) along three lines: its centre line, swept by the strip's radius
// (the reach of its middle cluster), and its two drawn edges, parent node ∓ the parent's drawn
// half width to tip ∓ the tip's (carried by the node frames, so the box's base is its parent's
// tip edge), which keep a quarter of the offset: the drawn surface stays out of the head and
// body, and the edges push only where the strip is rolled or bent across a curved surface.
// (Edges swept by the full radius, and edges at the offset, were tried: on a curved head both
// edges touch at rest, their pushes along the surface's tilted normals rolled the strip from
// edge to edge frame after frame, and a still strip chattered at ~1 m/s; an edge's contact
// also takes the speed along the surface off. The rectangle query of the whole box before that: it
// keeps the tip's width down to its base, where only the parent can move it, and its pushes there,
// amplified by turning the segment about its parent, kicked the strip by up to 46 mm.)
// Each line nearer than its reach needs the tip moved along its contact's normal (or, for a
// line whose tip end is inside, that end put back on the surface); one move gives each line
// what it needs. The width turns with the segment (its frame is carried along it). The root
// segment starts on the scalp: only its tip's three points are queried. A segment skips its
// queries while its clearance, last found, less how far its ends and widths moved since, or
// its parent's less its reach from the parent node, shows it clear.
SkeletonResult meshesForStrip(const SkeletonPool& pool, NodeState& ns, int s, const Mat3& head_R,
                              const Collider* cols, int ncol, const CollisionParams& P,
                              std::array<CollisionScratch::Clearance, 2>& cache) {
  Frame frame = rootFrame(pool, s, head_R);  // the parent node's frame (final)
  const int o = pool.node_offset[s];
  Vec3 base_w = frame.toWorld(pool.half_width[o]);  // the parent's drawn half width
  float parent_clear[2] = {-kInf, -kInf};
  const auto widthAt = [&](const Vec3& p, const Vec3& q, int node) {
    const Vec3 e = q - p;
    const float l = e.norm();
    const Frame f = l > 1e-12f ? transportFrame(frame, e / l) : frame;
    const Vec3 w = f.toWorld(pool.half_width[node]);
    return Vec3(w - w.dot(f.z) * f.z);
  };
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const int node = seg.node, i = seg.index;
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    const float edge_reach = 0.25f * P.offset;
    bool moved = false;
    float seen[2] = {-kInf, -kInf};
    for (int round = 0; round < kRounds; ++round) {
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      const Vec3 w = widthAt(p, q, node);
      moved = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        CollisionScratch::Clearance& cl = cache[c];
        const Vec3 la = col.toLocal(p), lb = col.toLocal(q);
        const Vec3 lw = col.R.transpose() * w, lw0 = col.R.transpose() * base_w;
        const float shift = std::max((la - cl.a[node]).norm(), (lb - cl.b[node]).norm()) +
                            std::max((lw - cl.w[node]).norm(), (lw0 - cl.w0[node]).norm());
        const float own = cl.distance[node] >= 0.0f ? cl.distance[node] - shift : -kInf;
        // every point of the three lines lies within len + the larger width of the parent node
        const float clear = std::max(own, parent_clear[c] - len - std::max(lw.norm(), lw0.norm()));
        if (clear >= reach) {
          if (clear > own)
            cl.distance[node] = clear, cl.a[node] = la, cl.b[node] = lb, cl.w[node] = lw,
            cl.w0[node] = lw0;
          seen[c] = clear;
          continue;
        }
        cl.a[node] = la, cl.b[node] = lb, cl.w[node] = lw, cl.w0[node] = lw0;
        const float look = own > -kInf     ? reach + kMargin + shift
                           : clear > -kInf ? reach + kMargin + std::max(0.0f, -clear)
                                           : kFar;
        // the three lines: what each needs of the tip (a move along its contact's normal, or
        // for a line whose tip end is inside, that end put back on the surface at its reach),
        // then one move that gives each line what it needs, the largest need first and each
        // other's remainder along its own normal after it (a strip lying across a curved
        // surface touches with both edges: pushed by one edge at a time it rolled from edge to
        // edge, frame after frame)
        struct Need {
          Vec3 normal, on_mesh;
          float amount;  // m, along the normal
          bool edge = false;
        };
        Need needs[3];
        int count = 0, largest = -1;
        float least = look;
        int hint = cl.hint[node] >= 0 ? cl.hint[node] : i > 1 ? cl.hint[node - 1] : -1;
        for (int k = -1; k <= 1; ++k) {
          const float f = static_cast<float>(k);
          const Vec3 a = la + f * lw0, b = lb + f * lw;
          // the centre line keeps the strip's reach, an edge a quarter of the offset (above)
          const float need = k == 0 ? reach : edge_reach;
          ++res.queries;
          MeshContact hit;
          const bool found = i == 1 ? col.bvh->closestToPoint(b, look, hit, hint)
                                    : col.bvh->closestToSegment(a, b, look, hit, hint);
          if (!found) continue;
          hint = hit.triangle;
          const bool outside = hit.distance > kTouching && !hit.inside;
          // (the clearance kept is the centre line's: an edge's counts as its distance plus
          // what its reach falls short of the centre's)
          least = std::min(least, outside ? hit.distance + (reach - need) : -1.0f);
          if (outside && hit.distance >= need) continue;
          Need& nd = needs[count];
          if (outside) {
            // the line turned about p so that its closest point leaves by the shortfall
            const float t = i == 1 ? 1.0f : std::max(hit.t, 0.2f);
            nd = {hit.normal, hit.on_mesh, (need + kPushSlack - hit.distance) / t};
          } else {
            // the line crosses the surface or lies inside. Its tip end inside: that end back
            // on the surface at its reach. Else it crosses near its base (an edge's base, its
            // parent's drawn edge, may be inside where the parent could not lift it, as at a
            // root on a curved scalp): that is the parent's to mend, and a move of the tip
            // there would throw the segment; nearer the tip it is turned out as above
            MeshContact tip;
            if (col.bvh->closestToPoint(b, len + look, tip, hit.triangle) && tip.inside) {
              const Vec3 move = tip.on_mesh + (need + kPushSlack) * tip.normal - b;
              const float ml = move.norm();
              nd = {ml > 1e-12f ? Vec3(move / ml) : tip.normal, tip.on_mesh, ml};
            } else if (i > 1 && hit.t >= 0.25f) {
              nd = {hit.normal, hit.on_mesh, (need + kPushSlack) / hit.t};
            } else {
              continue;
            }
          }
          nd.edge = k != 0;
          if (largest < 0 || nd.amount > needs[largest].amount) largest = count;
          ++count;
        }
        cl.hint[node] = hint;
        if (count == 0) {
          cl.distance[node] = seen[c] = least;
          continue;
        }
        cl.distance[node] = -1.0f;  // in contact: unknown until it is queried again
        seen[c] = -kInf;
        Vec3 dq = needs[largest].amount * needs[largest].normal;
        for (int k = 0; k < count; ++k) {
          const float rest = needs[k].amount - dq.dot(needs[k].normal);
          if (k != largest && rest > 0.0f) dq += rest * needs[k].normal;
        }
        q += col.R * dq;
        sc.normal = col.R * needs[largest].normal;
        sc.velocity = col.velocity(needs[largest].on_mesh);
        sc.stick = sc.stick || needs[largest].edge;
        moved = sc.touched = true;
      }
      if (!moved) break;
    }
    if (moved) {
      // the rounds ended with a move: the length restored, then a tip point (the node or an
      // end of its drawn width) still inside is put back on the surface (the segment turned by
      // its depth along the surface's normal, its length kept), twice at most; what is left
      // is measured (for the response's own count; the drawn measure is the step's)
      q = p + len * (q - p).normalized();
      for (int mend = 0; mend < 2; ++mend) {
        const Vec3 w = widthAt(p, q, node);
        bool inside = false;
        for (int c = 0; c < ncol; ++c) {
          cache[c].distance[node] = -1.0f;
          for (int k = -1; k <= 1; ++k) {
            MeshContact chk;
            if (!cols[c].bvh->closestToPoint(cols[c].toLocal(q + static_cast<float>(k) * w), kFar,
                                             chk) ||
                !chk.inside)
              continue;
            if (mend == 1) {
              res.penetration = std::max(res.penetration, chk.distance);
              continue;
            }
            q += (chk.distance + edge_reach + kPushSlack) * (cols[c].R * chk.normal);
            inside = true;
          }
        }
        if (!inside) break;
        q = p + len * (q - p).normalized();
      }
    }
    for (int c = 0; c < ncol; ++c) parent_clear[c] = moved ? -kInf : seen[c];
  };
  SkeletonResult res;
  const int n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) {
    walkNode(pool, ns, o + i, i, P, resolve, res);
    const Vec3 e = ns.position(o + i) - ns.position(o + i - 1);
    const float l = e.norm();
    if (l > 1e-12f) frame = transportFrame(frame, e / l);
    base_w = frame.toWorld(pool.half_width[o + i]);
    base_w -= base_w.dot(frame.z) * frame.z;
  }
  return res;
}

// Head and body by their distance fields for one skeleton, root outward: a node nearer than
// its reach is moved out along the field's gradient (turned about its final parent, its length
// kept), then measured against the true meshes (see collision.h).
constexpr int kFieldRounds = 4;
// a segment whose direction is within asin(√0.05) ≈ 13° of the gradient points into the
// surface: pushing its tip ⊥ it would take it far; it is pushed along the gradient instead
constexpr float kTurnable = 0.05f;

// The node ending segment `seg` (at q) against the true meshes: outside still while it has
// moved less than the clearance it was last measured at (1-Lipschitz), or outside for certain
// by the field's exact vertex values, else a point query near last time's triangle. `skip`:
// which meshes the caller has shown it outside of by the first test.
void measureFieldNode(int node, const Vec3& q, const Collider* cols, int ncol, unsigned skip,
                      std::array<CollisionScratch::Clearance, 2>& cache, SkeletonResult& res) {
  for (int c = 0; c < ncol; ++c) {
    if (skip >> c & 1) continue;
    CollisionScratch::Clearance& cl = cache[c];
    const Vec3 local = cols[c].toLocal(q);
    if (cl.distance[node] >= 0.0f && (local - cl.b[node]).norm() < cl.distance[node]) continue;
    cl.b[node] = local;
    // outside for certain by the field's exact vertex values (most hair near the surface)
    const float certain = cols[c].field->clearance(local);
    if (certain > 0.0f) {
      cl.distance[node] = certain;
      continue;
    }
    ++res.queries;
    MeshContact hit;
    if (!cols[c].bvh->closestToPoint(local, kFar, hit, cl.hint[node])) continue;  // (empty)
    cl.hint[node] = hit.triangle;
    cl.distance[node] = hit.inside ? -1.0f : hit.distance;
    if (hit.inside) res.penetration = std::max(res.penetration, hit.distance);
  }
}

// Segment `seg`'s tip q moved out of the fields (see collision.h), then measured.
void fieldSegment(const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc, SkeletonResult& res,
                  const Collider* cols, int ncol,
                  std::array<CollisionScratch::Clearance, 2>& cache) {
  const Vec3& p = seg.p;
  const float len = seg.length, reach = seg.reach;
  bool clear = false;  // the last round found the tip clear of every field
  for (int round = 0; round < kFieldRounds; ++round) {
    const Vec3 e = q - p;
    const float el = e.norm();
    if (el > 1e-12f) q = p + (len / el) * e;
    bool moved = false;
    for (int c = 0; c < ncol; ++c) {
      const Collider& col = cols[c];
      if (col.field->empty()) continue;
      const Vec3 local = col.toLocal(q);
      Vec3 g;
      const float d = col.field->sample(local, g);
      if (d >= reach) continue;
      // out along the gradient; where it vanishes (deep inside, where the field is flat
      // at −band), away from the mesh's centre
      const float gl = g.norm();
      const Vec3 nl =
          gl > 1e-6f ? Vec3(g / gl) : Vec3(local - col.bvh->boundingSphere().p).normalized();
      const Vec3 normal = col.R * nl;
      sc.normal = normal;
      // the segment turned about p (the tip moved ⊥ the segment) so that the tip gains the
      // shortfall along the gradient; a segment pointing into the surface is turned toward it
      const float shortfall = reach + kPushSlack - d;
      const Vec3 u = (q - p).normalized();
      const Vec3 t = normal - normal.dot(u) * u;
      const float tt = t.squaredNorm();
      q += tt > kTurnable ? Vec3((shortfall / tt) * t) : Vec3(shortfall * normal);
      sc.velocity = col.velocity(local - d * nl);
      moved = sc.touched = true;
    }
    if (!moved) {
      clear = true;
      break;
    }
  }
  if (sc.touched) {
    q = p + len * (q - p).normalized();
    // still inside: out as the exact collision turns (turnOutOfSurfaces), by the gradients.
    // Not when the last round found the tip at least its reach outside every field: the
    // length's restoring moved it by a rounding since, which leaves it outside
    if (!clear)
      q = turnOutOfSurfaces(
          p, q, len, ncol,
          [&](const Vec3& x, int c, Vec3& outward) {
            Vec3 g;
            if (cols[c].field->empty() || cols[c].field->sample(cols[c].toLocal(x), g) >= 0.0f ||
                !(g.squaredNorm() > 1e-12f))
              return false;
            outward = cols[c].R * g.normalized();
            return true;
          },
          [&](const Vec3& x, int c) {
            Vec3 g = Vec3::Zero();
            if (!cols[c].field->empty()) cols[c].field->sample(cols[c].toLocal(x), g);
            return g.squaredNorm() > 1e-12f ? Vec3(cols[c].R * g.normalized()) : Vec3(Vec3::Zero());
          });
  }
  measureFieldNode(seg.node, q, cols, ncol, 0, cache, res);
}

// The field collision of the segment ending at `node` (the index-th of its skeleton), one by
// one: moved out, measured, its node given its response.
void fieldNode(const SkeletonPool& pool, NodeState& ns, int node, int index, const Collider* cols,
               int ncol, const CollisionParams& P,
               std::array<CollisionScratch::Clearance, 2>& cache, SkeletonResult& res) {
  walkNode(
      pool, ns, node, index, P,
      [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc, SkeletonResult& r) {
        fieldSegment(seg, q, sc, r, cols, ncol, cache);
      },
      res);
}

// The field's trilinear value at eight points (the mesh's frame), +band off the grid.
F8 sampleField8(const DistanceField& field, const F8& x, const F8& y, const F8& z) {
  float xs[8], ys[8], zs[8], d[8];
  std::memcpy(xs, &x, sizeof xs);
  std::memcpy(ys, &y, sizeof ys);
  std::memcpy(zs, &z, sizeof zs);
  field.sample8(xs, ys, zs, d);
  F8 out;
  std::memcpy(&out, d, sizeof out);
  return out;
}

// Head and body by their distance fields for up to eight skeletons at once (skel[0 .. count),
// one a lane), root outward. A node whose field value (after its length is restored from its
// final parent) is at least its reach on every mesh is left where it is: its measurement's
// first test and its velocity response run in lanes. The rest take fieldNode, one by one. A
// lane computes what fieldNode would (the same arithmetic, to rounding): the result depends on
// the skeleton and its inputs, not on which lanes it shares.
SkeletonResult fieldsForSkeletons(const SkeletonPool& pool, NodeState& ns, const int* skel,
                                  int count, const Collider* cols, int ncol,
                                  const CollisionParams& P,
                                  std::array<CollisionScratch::Clearance, 2>& cache) {
  SkeletonResult res;
  int o[8], n[8], most = 0;
  for (int q = 0; q < 8; ++q) {
    const int s = skel[q < count ? q : 0];  // spare lanes repeat the first (never written)
    o[q] = pool.node_offset[s];
    n[q] = q < count ? pool.nodeCount(s) : 0;
    most = std::max(most, n[q]);
  }
  for (int i = 1; i < most; ++i) {
    // the lanes whose skeleton has ended (or that have none) read a live lane's node
    int live = 0;
    while (n[live] <= i) ++live;
    int node[8];
    F8 px, py, pz, qx, qy, qz, len, reach;
    for (int q = 0; q < 8; ++q) {
      node[q] = i < n[q] ? o[q] + i : o[live] + i;
      const int k = node[q];
      px[q] = ns.px[k - 1], py[q] = ns.py[k - 1], pz[q] = ns.pz[k - 1];
      qx[q] = ns.px[k], qy[q] = ns.py[k], qz[q] = ns.pz[k];
      len[q] = pool.segment_length[k - 1];
      reach[q] = segmentReach(pool, ns, k, i, P);
    }
    // the length from the final parent
    const F8 ex = qx - px, ey = qy - py, ez = qz - pz;
    F8 el;
    for (int q = 0; q < 8; ++q) el[q] = std::sqrt(ex[q] * ex[q] + ey[q] * ey[q] + ez[q] * ez[q]);
    const I8 long_enough = el > 1e-12f;
    const F8 f = long_enough ? len / el : F8{} + 1.0f;
    const F8 rx = px + f * ex, ry = py + f * ey, rz = pz + f * ez;
    // near a surface (by the field), or not a lane this time
    I8 near = I8{} + 0;
    for (int q = 0; q < 8; ++q) near[q] = i < n[q] ? 0 : -1;
    F8 lx[2], ly[2], lz[2];
    for (int c = 0; c < ncol; ++c) {
      const Collider& col = cols[c];
      const F8 wx = rx - col.T.x(), wy = ry - col.T.y(), wz = rz - col.T.z();
      lx[c] = col.R(0, 0) * wx + col.R(1, 0) * wy + col.R(2, 0) * wz;
      ly[c] = col.R(0, 1) * wx + col.R(1, 1) * wy + col.R(2, 1) * wz;
      lz[c] = col.R(0, 2) * wx + col.R(1, 2) * wy + col.R(2, 2) * wz;
      if (col.field->empty()) continue;
      near |= sampleField8(*col.field, lx[c], ly[c], lz[c]) < reach;
    }
    // the measurement's first test: moved less than the clearance last measured
    unsigned measured[8] = {};
    for (int c = 0; c < ncol; ++c) {
      const CollisionScratch::Clearance& cl = cache[c];
      F8 dist, bx, by, bz;
      for (int q = 0; q < 8; ++q) {
        const int k = node[q];
        dist[q] = cl.distance[k];
        bx[q] = cl.b[k].x(), by[q] = cl.b[k].y(), bz[q] = cl.b[k].z();
      }
      const F8 mx = lx[c] - bx, my = ly[c] - by, mz = lz[c] - bz;
      F8 moved;
      for (int q = 0; q < 8; ++q)
        moved[q] = std::sqrt(mx[q] * mx[q] + my[q] * my[q] + mz[q] * mz[q]);
      const I8 still = (dist >= 0.0f) & (moved < dist);
      for (int q = 0; q < 8; ++q) measured[q] |= still[q] ? 1u << c : 0u;
    }
    // the velocity: no stretching speed relative to the parent
    F8 vx, vy, vz, wx, wy, wz;
    for (int q = 0; q < 8; ++q) {
      const int k = node[q];
      vx[q] = ns.vx[k], vy[q] = ns.vy[k], vz[q] = ns.vz[k];
      wx[q] = ns.vx[k - 1], wy[q] = ns.vy[k - 1], wz[q] = ns.vz[k - 1];
    }
    const F8 dx = rx - px, dy = ry - py, dz = rz - pz;
    F8 dl;
    for (int q = 0; q < 8; ++q) dl[q] = std::sqrt(dx[q] * dx[q] + dy[q] * dy[q] + dz[q] * dz[q]);
    const F8 inv = dl > 0.0f ? 1.0f / dl : F8{} + 1.0f;
    const F8 ux = dx * inv, uy = dy * inv, uz = dz * inv;
    const F8 stretch = (vx - wx) * ux + (vy - wy) * uy + (vz - wz) * uz;
    const F8 nvx = vx - ux * stretch, nvy = vy - uy * stretch, nvz = vz - uz * stretch;
    for (int q = 0; q < 8; ++q) {
      if (i >= n[q]) continue;
      const int k = node[q];
      if (near[q]) {
        fieldNode(pool, ns, k, i, cols, ncol, P, cache, res);
        continue;
      }
      ns.px[k] = rx[q], ns.py[k] = ry[q], ns.pz[k] = rz[q];
      ns.vx[k] = nvx[q], ns.vy[k] = nvy[q], ns.vz[k] = nvz[q];
      if (measured[q] != (1u << ncol) - 1)
        measureFieldNode(k, Vec3(rx[q], ry[q], rz[q]), cols, ncol, measured[q], cache, res);
    }
  }
  return res;
}

// Head and body by their distance fields for one strip, root outward: the segment's three
// lines (meshesForStrip: the centre with the strip's reach, the drawn edges with a quarter of
// the offset) sampled at their tip ends and midpoints, each nearer than its reach
// turning the segment about its parent node by its shortfall over where along it lies; then
// the tip node measured as fieldSegment does.
SkeletonResult fieldsForStrip(const SkeletonPool& pool, NodeState& ns, int s, const Mat3& head_R,
                              const Collider* cols, int ncol, const CollisionParams& P,
                              std::array<CollisionScratch::Clearance, 2>& cache) {
  Frame frame = rootFrame(pool, s, head_R);
  const int o = pool.node_offset[s];
  Vec3 base_w = frame.toWorld(pool.half_width[o]);
  const auto resolve = [&](const SkeletonSegment& seg, Vec3& q, SurfaceContact& sc,
                           SkeletonResult& res) {
    const Vec3& p = seg.p;
    const float len = seg.length, reach = seg.reach;
    for (int round = 0; round < kFieldRounds; ++round) {
      const Vec3 e = q - p;
      const float el = e.norm();
      if (el > 1e-12f) q = p + (len / el) * e;
      const Frame f = transportFrame(frame, (q - p).normalized());
      Vec3 w = f.toWorld(pool.half_width[seg.node]);
      w -= w.dot(f.z) * f.z;
      bool moved = false;
      for (int c = 0; c < ncol; ++c) {
        const Collider& col = cols[c];
        if (col.field->empty()) continue;
        for (int j = 0; j < (seg.index == 1 ? 3 : 6); ++j) {
          const float k = static_cast<float>(j % 3 - 1);
          const float along = j < 3 ? 1.0f : 0.5f;
          const Vec3 x = j < 3 ? Vec3(q + k * w) : Vec3(0.5f * (p + q) + 0.5f * k * (base_w + w));
          const Vec3 local = col.toLocal(x);
          Vec3 g;
          const float dist = col.field->sample(local, g);
          // the centre keeps the strip's reach, the drawn edges a quarter of the offset (as
          // meshesForStrip)
          const float need = j % 3 == 1 ? reach : std::min(0.25f * P.offset, reach);
          if (dist >= need) continue;
          const float gl = g.norm();
          const Vec3 nl =
              gl > 1e-6f ? Vec3(g / gl) : Vec3(local - col.bvh->boundingSphere().p).normalized();
          const Vec3 normal = col.R * nl;
          q += ((need + kPushSlack - dist) / along) * normal;
          sc.normal = normal;
          sc.velocity = col.velocity(local - dist * nl);
          moved = sc.touched = true;
          break;  // the next round measures the moved segment
        }
      }
      if (!moved) break;
    }
    q = p + len * (q - p).normalized();
    measureFieldNode(seg.node, q, cols, ncol, 0, cache, res);
  };
  SkeletonResult res;
  const int n = pool.nodeCount(s);
  for (int i = 1; i < n; ++i) {
    walkNode(pool, ns, o + i, i, P, resolve, res);
    const Vec3 e = ns.position(o + i) - ns.position(o + i - 1);
    const float l = e.norm();
    if (l > 1e-12f) frame = transportFrame(frame, e / l);
    base_w = frame.toWorld(pool.half_width[o + i]);
    base_w -= base_w.dot(frame.z) * frame.z;
  }
  return res;
}

}  // namespace

void CollisionWorld::build(const Model& model) {
  model_ = &model;
  model_id_ = model.id;
  head_.build(model.head.mesh);
  body_.build(model.head.body);
  head_field_ = DistanceField{};
  body_field_ = DistanceField{};
  if (model.scene.physics.collision_surface == PhysicsDesc::CollisionSurface::Field)
    buildFields(model.scene.physics.field_spacing);
  const SkeletonPool& strips = model.pool(Level::Strip);
  rest_strip_width_.assign(static_cast<std::size_t>(strips.node_total), Vec3::Zero());
  if (strips.half_width.empty()) return;
  Frame frames[kMaxNodes];
  for (int s = 0; s < strips.skeleton_count; ++s) {
    restFrames(strips, s, frames);
    const int o = strips.node_offset[s];
    for (int i = 1; i < strips.nodeCount(s); ++i) {
      Vec3 w = frames[i].toWorld(stripCoreHalfWidth(strips, o + i));
      w -= w.dot(frames[i].z) * frames[i].z;
      rest_strip_width_[o + i] = w;
    }
  }
}

void CollisionWorld::buildFields(float spacing) {
  const float band = std::max(kFieldBand, 4.0f * spacing);
  head_field_.build(model_->head.mesh, head_, spacing, band);
  body_field_.build(model_->head.body, body_, spacing, band);
}

void CollisionWorld::buildClearanceFields() {
  // with the meshes the fields only bound clearances, for which a coarse grid does as well
  // (and builds in a fraction of the time). (With no meshes there is nothing to build: the
  // fields stay empty and this costs a check a frame.)
  if (model_ != nullptr && head_field_.empty() && body_field_.empty())
    buildFields(kClearanceFieldSpacing);
}

namespace {

// The clearances kept between frames, sized for the model and forgotten when the world was
// built for another (they hold for the meshes they were found against).
void prepareClearances(const Model& model, const CollisionWorld& world, CollisionScratch& w) {
  if (w.world_model != world.modelId()) {
    for (auto& level : w.clearance)
      for (CollisionScratch::Clearance& cl : level) cl = CollisionScratch::Clearance{};
    w.world_model = world.modelId();
  }
  for (int li = 0; li < kLevelCount; ++li) {
    const std::size_t nn = static_cast<std::size_t>(model.pools[li].node_total);
    for (CollisionScratch::Clearance& cl : w.clearance[li]) {
      grow(cl.distance, nn, -1.0f);
      grow(cl.a, nn, Vec3(Vec3::Zero()));
      grow(cl.b, nn, Vec3(Vec3::Zero()));
      if (li == levelIndex(Level::Strip)) {
        grow(cl.w, nn, Vec3(Vec3::Zero()));
        grow(cl.w0, nn, Vec3(Vec3::Zero()));
      }
      grow(cl.hint, nn, -1);
    }
  }
}

}  // namespace

CollisionStats resolveSkeletons(const Model& model, const CollisionWorld& world, State& state,
                                const RigidMotion& head, const CollisionParams& P, Level level,
                                const std::vector<int>& skeletons, CollisionScratch& w) {
  CollisionStats out;
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (ncol == 0 || skeletons.empty()) return out;
  prepareClearances(model, world, w);
  const int li = levelIndex(level);
  const SkeletonPool& pool = model.pools[li];
  NodeState& ns = state.nodes[li];
  const bool strip = level == Level::Strip && !pool.half_width.empty();
  tbb::combinable<SkeletonResult> acc;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, skeletons.size(), 16), [&](const auto& r) {
    SkeletonResult& a = acc.local();
    int seed[2] = {-1, -1};
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const int s = skeletons[k];
      const SkeletonResult res =
          strip && P.field ? fieldsForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
          : strip          ? meshesForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
          : P.field        ? fieldsForSkeletons(pool, ns, &s, 1, cols, ncol, P, w.clearance[li])
                           : meshesForSkeleton(pool, ns, s, cols, ncol, P, w.clearance[li], seed);
      a.add(res);
    }
  });
  acc.combine_each([&](const SkeletonResult& a) { a.addTo(out); });
  return out;
}

CollisionStats collide(const Model& model, const CollisionWorld& world, State& state,
                       const RigidMotion& head, const CollisionParams& P, CollisionScratch& w) {
  CollisionStats out;
  if (P.hair) {
    w.segments.gather(model, state, P.strands_as);
    out.segments = w.segments.count;
    hairHair(model, world, state, P, w, out);
  }
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (ncol == 0) return out;
  prepareClearances(model, world, w);
  for (int li = 0; li < kLevelCount; ++li) {
    const Level lv = static_cast<Level>(li);
    const SkeletonPool& pool = model.pools[li];
    NodeState& ns = state.nodes[li];
    tbb::combinable<SkeletonResult> acc;
    if (P.field) {
      // eight skeletons at a time, in fixed groups (lanes change the cost, never the result)
      const int groups = (pool.skeleton_count + 7) / 8;
      tbb::parallel_for(tbb::blocked_range<int>(0, groups, 8), [&](const auto& r) {
        SkeletonResult& a = acc.local();
        for (int g = r.begin(); g != r.end(); ++g) {
          int skel[8], count = 0;
          for (int s = 8 * g; s < std::min(8 * g + 8, pool.skeleton_count); ++s)
            if (sectionSimulated(state, lv, pool.section[s])) skel[count++] = s;
          if (count == 0) continue;
          if (lv == Level::Strip && !pool.half_width.empty()) {
            for (int k = 0; k < count; ++k)
              a.add(fieldsForStrip(pool, ns, skel[k], head.R, cols, ncol, P, w.clearance[li]));
            continue;
          }
          a.add(fieldsForSkeletons(pool, ns, skel, count, cols, ncol, P, w.clearance[li]));
        }
      });
    } else {
      tbb::parallel_for(tbb::blocked_range<int>(0, pool.skeleton_count, 64), [&](const auto& r) {
        SkeletonResult& a = acc.local();
        int seed[2] = {-1, -1};  // hints for root segments never queried (they change the cost)
        for (int s = r.begin(); s != r.end(); ++s) {
          if (!sectionSimulated(state, lv, pool.section[s])) continue;
          a.add(lv == Level::Strip && !pool.half_width.empty()
                    ? meshesForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
                    : meshesForSkeleton(pool, ns, s, cols, ncol, P, w.clearance[li], seed));
        }
      });
    }
    acc.combine_each([&](const SkeletonResult& a) { a.addTo(out); });
  }
  return out;
}

int keepMorphsOutside(const Model& model, const CollisionWorld& world, State& state,
                      const RigidMotion& head, const CollisionParams& P) {
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (ncol == 0) return 0;
  const int ns = static_cast<int>(model.sections.size());
  tbb::combinable<int> moved(0);
  tbb::parallel_for(0, ns, [&](int sec) {
    const SectionLod& L = state.section_lod[sec];
    if (L.morph <= 0.0f || L.hidden) return;
    const Level level = state.section_level[sec];
    const int li = levelIndex(level);
    std::vector<Vec3>& off = state.morph_offset[li];
    if (off.empty()) return;
    const SkeletonPool& pool = model.pools[li];
    const bool strip = level == Level::Strip && !pool.half_width.empty();
    const Section& S = model.sections[sec];
    const int first = strip ? S.strip : S.cluster_begin, end = strip ? S.strip + 1 : S.cluster_end;
    const float m = L.morph;
    std::array<Vec3, kMaxNodes> x;
    std::array<Frame, kMaxNodes> f;
    int& count = moved.local();
    for (int k = first; k < end; ++k) {
      const int o = pool.node_offset[k], n = pool.nodeCount(k);
      for (int i = 0; i < n; ++i) x[i] = state.level(level).position(o + i) + m * off[o + i];
      if (strip) nodeFrames([&](int i) { return x[i]; }, n, rootFrame(pool, k, head.R), f.data());
      for (int i = 1; i < n; ++i) {
        const float reach = std::max(pool.radius[o + i - 1], pool.radius[o + i]) + P.offset;
        Vec3 w = Vec3::Zero();
        if (strip) {
          w = f[i].toWorld(stripCoreHalfWidth(pool, o + i));
          w -= w.dot(f[i].z) * f[i].z;
        }
        Vec3 push = Vec3::Zero();
        for (int c = 0; c < ncol; ++c)
          for (int e = strip ? -1 : 0; e <= (strip ? 1 : 0); ++e) {
            MeshContact hit;
            const Vec3 local = cols[c].toLocal(x[i] + push + static_cast<float>(e) * w);
            if (!cols[c].bvh->closestToPoint(local, kFar, hit)) continue;
            const float d = hit.inside ? -hit.distance : hit.distance;
            if (d >= reach) continue;
            push += (reach - d) * (cols[c].R * hit.normal);
          }
        if (push.squaredNorm() == 0.0f) continue;
        off[o + i] += push / m;
        ++count;
      }
    }
  });
  return moved.combine([](int a, int b) { return a + b; });
}

float hairOverlap(const Model& model, const State& state, const CollisionParams& P,
                  CollisionScratch& w) {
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
