#include "collide/ssv.h"

#include <algorithm>
#include <cmath>

namespace hairlod::collide {
namespace detail {
namespace {

// The rectangle's corners counter-clockwise in (u, v); edge k runs from corner k to k + 1.
struct Corners {
  Vec3d p[4];
};

Corners corners(const RectD& r) {
  const Vec3d eu = r.hu * r.u;
  const Vec3d ev = r.hv * r.v;
  return {{r.c - eu - ev, r.c + eu - ev, r.c + eu + ev, r.c - eu + ev}};
}

double dist2(const ClosestPair& cp) {
  return (cp.on_b - cp.on_a).squaredNorm();
}

// Whether segment p–q passes through the rectangle at a single point, and where. The signed
// heights over the plane change sign (or vanish) at most once along a segment that is not in
// the plane; the crossing is then at s = hp / (hp − hq), and it is in the rectangle when its
// in-plane coordinates are within the extents. A segment lying in the plane (hp = hq = 0) is
// left to the endpoint and edge candidates, which find any contact it has (see below).
bool crossing(const Vec3d& p, const Vec3d& q, const RectD& r, ClosestPair* out) {
  const double hp = (p - r.c).dot(r.n);
  const double hq = (q - r.c).dot(r.n);
  if ((hp > 0.0 && hq > 0.0) || (hp < 0.0 && hq < 0.0) || hp == hq) return false;
  const Vec3d x = p + (hp / (hp - hq)) * (q - p);
  const Vec3d w = x - r.c;
  const double xu = w.dot(r.u);
  const double xv = w.dot(r.v);
  if (std::abs(xu) > r.hu || std::abs(xv) > r.hv) return false;
  // x is on the segment and, to rounding, on the rectangle: report it as both closest points
  // (distance exactly 0) rather than the two roundings of one point
  *out = {x, x};
  return true;
}

// Keeps the nearer of best and cand.
void keepNearer(const ClosestPair& cand, ClosestPair* best, double* best2) {
  const double d2 = dist2(cand);
  if (d2 < *best2) {
    *best = cand;
    *best2 = d2;
  }
}

typedef double D4 __attribute__((vector_size(32)));
typedef long long L4 __attribute__((vector_size(32)));

D4 clamp01(D4 x) {
  x = x < 0.0 ? D4{} : x;
  return x > 1.0 ? D4{} + 1.0 : x;
}

// The squared distances of edge i of corners a (from a.p[i] to a.p[i + 1]) against the four
// edges of corners b, four lanes at once, by the arithmetic of detail::segmentSegment (its
// cases as lane selects): to rounding what it gives for each pair.
D4 edgeEdgeDistances2(const Corners& a, int i, const Corners& b) {
  const Vec3d p1 = a.p[i], d1 = a.p[(i + 1) % 4] - a.p[i];
  D4 p2[3], d2[3];
  for (int x = 0; x < 3; ++x) {
    p2[x] = D4{b.p[0][x], b.p[1][x], b.p[2][x], b.p[3][x]};
    d2[x] = D4{b.p[1][x], b.p[2][x], b.p[3][x], b.p[0][x]} - p2[x];
  }
  D4 r[3];
  for (int x = 0; x < 3; ++x) r[x] = p1[x] - p2[x];
  const double aa = d1.squaredNorm();
  const D4 e = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2];
  const D4 f = d2[0] * r[0] + d2[1] * r[1] + d2[2] * r[2];
  const D4 c = d1[0] * r[0] + d1[1] * r[1] + d1[2] * r[2];
  const D4 bb = d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2];
  const L4 point_b = e <= kPointLength2;
  D4 s{}, t{};
  if (aa <= kPointLength2) {
    // a point against segments (or points: s = t = 0)
    t = point_b ? D4{} : clamp01(f / e);
  } else {
    const D4 s_point = clamp01(-c / aa);  // against a point of b
    const D4 denom = aa * e - bb * bb;
    const D4 s0 = denom > kParallel * aa * e ? clamp01((bb * f - c * e) / denom) : D4{};
    const D4 t0 = (bb * s0 + f) / e;
    const L4 below = t0 < 0.0;
    const L4 above = t0 > 1.0;
    const D4 s_above = clamp01((bb - c) / aa);
    s = below ? s_point : above ? s_above : s0;
    t = below ? D4{} : above ? D4{} + 1.0 : t0;
    s = point_b ? s_point : s;
    t = point_b ? D4{} : t;
  }
  D4 d2sum{};
  for (int x = 0; x < 3; ++x) {
    const D4 g = r[x] + s * d1[x] - t * d2[x];
    d2sum += g * g;
  }
  return d2sum;
}

}  // namespace

// F(s, x, y) = |P(s) − R(x, y)|² is convex on the box [0, 1] × [−hu, hu] × [−hv, hv], so its
// minimisers form a convex set. Either some minimiser has s ∈ {0, 1} (an endpoint against the
// rectangle), or (x, y) on the rectangle's boundary (the segment against an edge), or all of
// them are interior. In the last case the gradient vanishes there: P − R ⟂ u, v, d. If
// P − R ≠ 0 then d ⟂ n, so sliding (s, x, y) along d keeps P − R constant until the box's
// boundary, a minimiser of one of the first two kinds; if d = 0 the endpoint covers it. If
// P = R (contact) and the segment is not in the plane the contact point is unique, which is
// the crossing test; in the plane the contact set is a segment reaching the boundary again.
// So the minimum is the least of: the crossing, two endpoint–rectangle and four
// segment–edge distances, each exact.
ClosestPair segmentRectangle(const Vec3d& p, const Vec3d& q, const RectD& rect) {
  // the segment crossing the rectangle: distance 0
  ClosestPair best;
  if (crossing(p, q, rect, &best)) return best;

  // the endpoints against the rectangle
  best = pointRectangle(p, rect);
  double best2 = dist2(best);
  keepNearer(pointRectangle(q, rect), &best, &best2);

  // the segment against the four edges (zero-length edges of a degenerate rectangle are
  // points, which segmentSegment handles)
  const Corners k = corners(rect);
  for (int i = 0; i < 4; ++i)
    keepNearer(segmentSegment(p, q, k.p[i], k.p[(i + 1) % 4]), &best, &best2);
  return best;
}

// G(α, β) = |A(α) − B(β)|² over the 4-box of both rectangles' coordinates is convex. A
// minimiser with α on A's boundary is an edge of A against B, one with β on B's boundary an
// edge of B against A: segmentRectangle solves each exactly. If every minimiser is interior
// in both, the gradient vanishes: A − B ⟂ both planes, so for A ≠ B the planes are parallel
// and sliding both points together in the plane keeps A − B until a boundary is reached;
// for A = B the contact set (a segment where the planes cross, or a polygon when coplanar)
// is convex and its boundary lies on a rectangle's boundary. So the minimum is over the
// eight edge–rectangle problems. Expanded, they share their edge–edge pairs: 8 crossing
// tests (edge through the other rectangle, the intersection test), 16 edge–edge and 8
// corner–rectangle distances.
ClosestPair rectangleRectangle(const RectD& a, const RectD& b) {
  const Corners ka = corners(a);
  const Corners kb = corners(b);

  // an edge of one passing through the other: distance 0
  ClosestPair best;
  for (int i = 0; i < 4; ++i) {
    if (crossing(ka.p[i], ka.p[(i + 1) % 4], b, &best)) return best;
    if (crossing(kb.p[i], kb.p[(i + 1) % 4], a, &best)) return {best.on_b, best.on_a};
  }

  // corners against the other rectangle
  best = pointRectangle(ka.p[0], b);
  double best2 = dist2(best);
  for (int i = 1; i < 4; ++i) keepNearer(pointRectangle(ka.p[i], b), &best, &best2);
  for (int i = 0; i < 4; ++i) {
    const ClosestPair cp = pointRectangle(kb.p[i], a);
    keepNearer({cp.on_b, cp.on_a}, &best, &best2);
  }

  // edge against edge: the sixteen distances four at a time first, then exactly (in order,
  // as the full search would) only the pairs within kScreen of the least found. The lanes
  // differ from the exact distances by their rounding (their products may be contracted
  // otherwise), which a nearly parallel pair's ill-conditioned parameters turn into at most
  // about length × √ε_double ≈ 1.5e-8 × length of distance: far below kScreen for edges up to
  // a metre, so a pair screened out cannot be the nearest, and the result is what the search
  // over all sixteen gives, bit for bit
  constexpr double kScreen = 1e-7;  // m
  D4 lane2[4];
  double least2 = best2;
  for (int i = 0; i < 4; ++i) {
    lane2[i] = edgeEdgeDistances2(ka, i, kb);
    for (int j = 0; j < 4; ++j) least2 = std::min(least2, lane2[i][j]);
  }
  const double reach = std::sqrt(least2) + kScreen;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (lane2[i][j] <= reach * reach)
        keepNearer(segmentSegment(ka.p[i], ka.p[(i + 1) % 4], kb.p[j], kb.p[(j + 1) % 4]), &best,
                   &best2);
  return best;
}

}  // namespace detail

CoreDistance segmentRectangleCore(const Vec3& a0, const Vec3& a1, const detail::RectD& r) {
  const Vec3d p = a0.cast<double>();
  const Vec3d q = a1.cast<double>();
  return detail::finish(detail::segmentRectangle(p, q, r), r.n, r.c - 0.5 * (p + q));
}

CoreDistance segmentRectangle(const Vec3& a0, const Vec3& a1, const RectSSV& rect) {
  return segmentRectangleCore(a0, a1, detail::toRectD(rect));
}

CoreDistance rectangleRectangleCores(const detail::RectD& ra, const detail::RectD& rb) {
  return detail::finish(detail::rectangleRectangle(ra, rb), ra.n, rb.c - ra.c);
}

CoreDistance rectangleRectangle(const RectSSV& a, const RectSSV& b) {
  return rectangleRectangleCores(detail::toRectD(a), detail::toRectD(b));
}

}  // namespace hairlod::collide
