#include "collide/hair_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "collide/lanes.h"

namespace hairlod::collide {

namespace {

// float error allowance of the lanes' closest points (lanes::closestLines: away from
// parallel the float s and t are the true ones to ~1e-6 relative, so the distance they give
// is the true one to ~1e-6 of the segments' size) for hair-sized segments, well above that
// for a few centimetres: a pair farther than its reach plus this is certainly apart, one
// nearer than its reach less this certainly overlaps
constexpr float kFloatSlack = 1e-5f;

using lanes::clamp01;
using lanes::dot3;
using lanes::F8;
using lanes::I8;
using lanes::maskBits;

}  // namespace

// One cell's entries' bounds and corner cells as structure of arrays (eight spare lanes at
// the end), for the sweep to test eight candidates at once.
struct HairGrid::CellBounds {
  std::vector<float> loy, hiy, loz, hiz;
  std::vector<int> cx, cy, cz;

  void fill(const std::vector<Entry>& cell) {
    const std::size_t n = cell.size() + 8;
    for (auto* v : {&loy, &hiy, &loz, &hiz}) v->assign(n, 0.0f);
    for (auto* v : {&cx, &cy, &cz}) v->assign(n, -1);
    for (std::size_t k = 0; k < cell.size(); ++k) {
      const Entry& e = cell[k];
      loy[k] = e.loy, hiy[k] = e.hiy, loz[k] = e.loz, hiz[k] = e.hiz;
      cx[k] = e.cx, cy[k] = e.cy, cz[k] = e.cz;
    }
  }
  // of the entries j0 .. j0 + 7, those whose bounds overlap e's in y and z (the sweep has
  // their x) and whose lower corners' cells, with e's, put the pair's in cell (x, y, z)
  unsigned pairsOwned(const Entry& e, int j0, int x, int y, int z) const {
    const auto load = [j0](const auto& v, auto lanes) {
      std::memcpy(&lanes, v.data() + j0, sizeof lanes);
      return lanes;
    };
    const F8 ly = load(loy, F8{}), hy = load(hiy, F8{}), lz = load(loz, F8{}), hz = load(hiz, F8{});
    const I8 jx = load(cx, I8{}), jy = load(cy, I8{}), jz = load(cz, I8{});
    const I8 my = jy > e.cy ? jy : I8{} + e.cy, mz = jz > e.cz ? jz : I8{} + e.cz;
    const I8 mask = (ly <= e.hiy) & (hy >= e.loy) & (lz <= e.hiz) & (hz >= e.loz) & (jx == x) &
                    (my == y) & (mz == z);
    return maskBits(mask);
  }
};

namespace {

// Parameter of point p along a → b, in [0, 1].
float along(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const float dd = d.squaredNorm();
  return dd > 1e-20f ? std::clamp((p - a).dot(d) / dd, 0.0f, 1.0f) : 0.5f;
}

// Fills `c` for volumes a < b whose cores (centre lines a0–a1, b0–b1) are d apart, when they
// overlap (nearer than reach).
bool contactFrom(const CoreDistance& d, int a, int b, const Vec3& a0, const Vec3& a1,
                 const Vec3& b0, const Vec3& b1, float reach, HairContact& c) {
  if (!(d.distance < reach)) return false;
  c.a = a;
  c.b = b;
  c.distance = d.distance - reach;
  c.on_a = d.on_a;
  c.on_b = d.on_b;
  c.normal = d.normal;
  c.at_a = along(d.on_a, a0, a1);
  c.at_b = along(d.on_b, b0, b1);
  return true;
}

// The same for two line volumes whose cores are a0–a1 and b0–b1, by their exact distance.
bool exactLineContact(int a, int b, const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1,
                      float reach, HairContact& c) {
  return contactFrom(segmentSegment(a0, a1, b0, b1), a, b, a0, a1, b0, b1, reach, c);
}

// Pairs of line volumes tested eight at a time: the closest parameters in float (Ericson
// §5.1.9) lane by lane, which decide a pair clearly apart or clearly overlapping (not near
// parallel, not within kFloatSlack of touching); the rest take the exact distance in double.
// Every line pair, the grid's and a lone one's (overlapPair), goes through these lanes, so
// the grid and the brute force agree bit for bit.
struct LineBatch {
  static constexpr int kLanes = 8;
  F8 p1[3], d1[3], p2[3], d2[3], reach;
  int a[kLanes], b[kLanes];
  Vec3 ends[kLanes][4];  // a0, a1, b0, b1: the exact test's input
  int n = 0;

  // queues the pair a < b; true when the batch is full
  bool add(int ia, int ib, const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1,
           float r) {
    for (int x = 0; x < 3; ++x) {
      p1[x][n] = a0[x];
      d1[x][n] = a1[x] - a0[x];
      p2[x][n] = b0[x];
      d2[x][n] = b1[x] - b0[x];
    }
    reach[n] = r;
    a[n] = ia;
    b[n] = ib;
    ends[n][0] = a0, ends[n][1] = a1, ends[n][2] = b0, ends[n][3] = b1;
    return ++n == kLanes;
  }

  // tests the queued pairs; emit(contacts, n) with the overlapping ones, in the order queued
  template <class Emit>
  void flush(const Emit& emit) {
    if (n == 0) return;
    for (int k = n; k < kLanes; ++k) {  // spare lanes repeat the first pair
      for (int x = 0; x < 3; ++x) {
        p1[x][k] = p1[x][0], d1[x][k] = d1[x][0];
        p2[x][k] = p2[x][0], d2[x][k] = d2[x][0];
      }
      reach[k] = reach[0];
    }
    const lanes::ClosestLines cl = lanes::closestLines(p1, d1, p2, d2);
    const F8 d = cl.distance, s = cl.s, t = cl.t;
    const I8 valid = cl.valid;
    const F8 *pa = cl.pa, *pb = cl.pb, *diff = cl.diff;
    const I8 apart = valid & (d > reach + kFloatSlack);
    const I8 overlap = valid & (d < reach - kFloatSlack) & (d > kFloatSlack);
    HairContact found[kLanes];
    int nfound = 0;
    for (int k = 0; k < n; ++k) {
      if (apart[k]) continue;
      HairContact& c = found[nfound];
      if (overlap[k]) {
        c.a = a[k];
        c.b = b[k];
        c.distance = d[k] - reach[k];
        c.on_a = Vec3(pa[0][k], pa[1][k], pa[2][k]);
        c.on_b = Vec3(pb[0][k], pb[1][k], pb[2][k]);
        c.normal = Vec3(diff[0][k], diff[1][k], diff[2][k]) / d[k];
        c.at_a = s[k];
        c.at_b = t[k];
        ++nfound;
        continue;
      }
      const Vec3* e = ends[k];
      if (exactLineContact(a[k], b[k], e[0], e[1], e[2], e[3], reach[k], c)) ++nfound;
    }
    n = 0;
    if (nfound > 0) emit(found, nfound);
  }
};

// Pairs with a strip volume (a rectangle core; the other a rectangle too, or a line as a
// rectangle of zero width) tested eight at a time in float lanes: the least
// of the eight edge-through-rectangle crossings (distance 0), the eight corner–rectangle and
// the sixteen edge–edge distances, the terms of the exact rectangleRectangle. Each term is
// computed from points on the cores, so the float distance is the true one to float's
// rounding and, for nearly parallel edges, to |edge| · 1e-5 (the lines' parameter is taken
// from |d1 × d2|², not from a·e − b², so float stays accurate down to sin(angle) = 1e-5;
// below it s = 0, which moves the distance by at most |edge| · sin). That decides a pair
// clearly apart or clearly overlapping (not within kFloatSlack of its reach or of touching,
// where the normal would be rounding noise); the rest take the exact distance in double.
// Every pair with a strip, the grid's and a lone one's (overlapPair), goes through these
// lanes, so the grid and the brute force agree bit for bit.
struct RectLanes {
  F8 c[3], u[3], v[3], n[3], hu, hv;
};

struct RectTerms {
  F8 d2, pa[3], pb[3];
  I8 crossing;  // a clear crossing: distance 0 at pa = pb
};

[[gnu::always_inline]] inline F8 clampTo(F8 v, F8 h) {
  v = v < -h ? -h : v;
  return v > h ? h : v;
}

// Keeps (d2, pa, pb) where it is nearer than the best so far.
[[gnu::always_inline]] inline void keepNearer(RectTerms& best, F8 d2, const F8* pa, const F8* pb) {
  const I8 nearer = d2 < best.d2;
  best.d2 = nearer ? d2 : best.d2;
  for (int x = 0; x < 3; ++x) {
    best.pa[x] = nearer ? pa[x] : best.pa[x];
    best.pb[x] = nearer ? pb[x] : best.pb[x];
  }
}

// Corner k of rectangle r (counter-clockwise in (u, v), as detail::corners).
[[gnu::always_inline]] inline void corner(const RectLanes& r, int k, F8 out[3]) {
  const F8 su = k == 1 || k == 2 ? r.hu : -r.hu;
  const F8 sv = k >= 2 ? r.hv : -r.hv;
  for (int x = 0; x < 3; ++x) out[x] = r.c[x] + su * r.u[x] + sv * r.v[x];
}

// Whether segment p–q clearly passes through rectangle r (its ends strictly on both sides of
// the plane, the crossing at least kInside inside the edges), and where.
[[gnu::always_inline]] inline I8 crosses(const F8* p, const F8* q, const RectLanes& r, F8 x[3]) {
  constexpr float kInside = 1e-6f;  // m
  F8 wp[3], wq[3];
  for (int k = 0; k < 3; ++k) wp[k] = p[k] - r.c[k], wq[k] = q[k] - r.c[k];
  const F8 hp = dot3(wp, r.n), hq = dot3(wq, r.n);
  const I8 straddle = ((hp > 0.0f) & (hq < 0.0f)) | ((hp < 0.0f) & (hq > 0.0f));
  const F8 den = hp - hq;
  const F8 f = hp / (straddle ? den : F8{} + 1.0f);
  F8 w[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = p[k] + f * (q[k] - p[k]);
    w[k] = x[k] - r.c[k];
  }
  const F8 xu = dot3(w, r.u), xv = dot3(w, r.v);
  const F8 au = xu < 0.0f ? -xu : xu, av = xv < 0.0f ? -xv : xv;
  return straddle & (au < r.hu - kInside) & (av < r.hv - kInside);
}

// The point of rectangle r nearest to p.
[[gnu::always_inline]] inline void nearestOn(const F8* p, const RectLanes& r, F8 out[3]) {
  F8 w[3];
  for (int k = 0; k < 3; ++k) w[k] = p[k] - r.c[k];
  const F8 x = clampTo(dot3(w, r.u), r.hu), y = clampTo(dot3(w, r.v), r.hv);
  for (int k = 0; k < 3; ++k) out[k] = r.c[k] + x * r.u[k] + y * r.v[k];
}

// Point p (on the first core if p_first, else on the second) against rectangle r (the
// other core), into best.
[[gnu::always_inline]] inline void pointTerm(const F8* p, const RectLanes& r, bool p_first,
                                             RectTerms& best) {
  F8 on[3], dd[3];
  nearestOn(p, r, on);
  for (int k = 0; k < 3; ++k) dd[k] = on[k] - p[k];
  if (p_first)
    keepNearer(best, dot3(dd, dd), p, on);
  else
    keepNearer(best, dot3(dd, dd), on, p);
}

// The terms' least: distance 0 at the crossing's point where a lane crosses, else the
// least of the other terms.
[[gnu::always_inline]] inline RectTerms least(const RectTerms& crossing, const RectTerms& rest) {
  RectTerms out;
  out.crossing = crossing.crossing;
  out.d2 = crossing.crossing ? F8{} : rest.d2;
  for (int k = 0; k < 3; ++k) {
    out.pa[k] = crossing.crossing ? crossing.pa[k] : rest.pa[k];
    out.pb[k] = crossing.crossing ? crossing.pb[k] : rest.pb[k];
  }
  return out;
}

// The closest points of segments p1 + s·d1 and p2 + t·d2 (Ericson §5.1.9, the lines'
// parameter from the cross product), into best.
[[gnu::always_inline]] inline void edgeEdge(const F8* p1, const F8* d1, const F8* p2, const F8* d2,
                                            RectTerms& best) {
  F8 r[3], g[3], m[3];
  for (int k = 0; k < 3; ++k) r[k] = p1[k] - p2[k], g[k] = p2[k] - p1[k];
  const F8 a = dot3(d1, d1), e = dot3(d2, d2), b = dot3(d1, d2);
  const F8 c = dot3(d1, r), f = dot3(d2, r);
  // (d1 × d2) and ((p2 − p1) × d2)
  const F8 nx = d1[1] * d2[2] - d1[2] * d2[1], ny = d1[2] * d2[0] - d1[0] * d2[2],
           nz = d1[0] * d2[1] - d1[1] * d2[0];
  m[0] = g[1] * d2[2] - g[2] * d2[1], m[1] = g[2] * d2[0] - g[0] * d2[2];
  m[2] = g[0] * d2[1] - g[1] * d2[0];
  const F8 nn = nx * nx + ny * ny + nz * nz;
  constexpr float kTiny = 1e-20f;  // squared lengths at or below this are points
  const I8 line_a = a > kTiny, line_e = e > kTiny;
  const F8 one{F8{} + 1.0f};
  const F8 safe_a = line_a ? a : one, safe_e = line_e ? e : one;
  const I8 skew = nn > 1e-10f * a * e;
  F8 s = clamp01((m[0] * nx + m[1] * ny + m[2] * nz) / (skew ? nn : one));
  s = skew & line_a & line_e ? s : F8{};
  F8 t = (b * s + f) / safe_e;
  const I8 below = (t < 0.0f), above = (t > 1.0f);
  s = below ? clamp01(-c / safe_a) : above ? clamp01((b - c) / safe_a) : s;
  t = below ? F8{} : above ? one : t;
  // a point edge: the other's nearest point to it
  s = line_a ? s : F8{};
  t = line_a ? t : clamp01(f / safe_e);
  s = line_e ? s : (line_a ? clamp01(-c / safe_a) : F8{});
  t = line_e ? t : F8{};
  F8 pa[3], pb[3], dd[3];
  for (int k = 0; k < 3; ++k) {
    pa[k] = p1[k] + s * d1[k];
    pb[k] = p2[k] + t * d2[k];
    dd[k] = pb[k] - pa[k];
  }
  keepNearer(best, dot3(dd, dd), pa, pb);
}

// The least term of rectangles A and B, lane by lane (one copy of the code, so that a pair
// gives the same lanes wherever it is tested).
[[gnu::noinline]] RectTerms rectangleTerms(const RectLanes& A, const RectLanes& B) {
  F8 ka[4][3], kb[4][3];
  for (int k = 0; k < 4; ++k) corner(A, k, ka[k]), corner(B, k, kb[k]);
  RectTerms best{};
  // an edge of one clearly through the other: the first found, in rectangleRectangle's order
  for (int i = 0; i < 4; ++i) {
    F8 x[3];
    for (int side = 0; side < 2; ++side) {
      const I8 hit =
          side == 0 ? crosses(ka[i], ka[(i + 1) % 4], B, x) : crosses(kb[i], kb[(i + 1) % 4], A, x);
      const I8 first = hit & ~best.crossing;
      for (int k = 0; k < 3; ++k) {
        best.pa[k] = first ? x[k] : best.pa[k];
        best.pb[k] = first ? x[k] : best.pb[k];
      }
      best.crossing |= hit;
    }
  }
  // (lanes that cross keep their crossing: 0 is below every other term)
  RectTerms rest{};
  rest.d2 = F8{} + std::numeric_limits<float>::infinity();
  for (int k = 0; k < 4; ++k) pointTerm(ka[k], B, true, rest);
  for (int k = 0; k < 4; ++k) pointTerm(kb[k], A, false, rest);
  for (int i = 0; i < 4; ++i) {
    F8 da[3];
    for (int x = 0; x < 3; ++x) da[x] = ka[(i + 1) % 4][x] - ka[i][x];
    for (int j = 0; j < 4; ++j) {
      F8 db[3];
      for (int x = 0; x < 3; ++x) db[x] = kb[(j + 1) % 4][x] - kb[j][x];
      edgeEdge(ka[i], da, kb[j], db, rest);
    }
  }
  return least(best, rest);
}

// The same for a segment p–q and rectangle B: the terms of the exact segmentRectangle (its
// crossing, its ends against the rectangle, it against the four edges).
struct LineLanes {
  F8 p[3], q[3];
};

[[gnu::noinline]] RectTerms lineRectangleTerms(const LineLanes& L, const RectLanes& B) {
  F8 kb[4][3];
  for (int k = 0; k < 4; ++k) corner(B, k, kb[k]);
  RectTerms best{};
  best.crossing = crosses(L.p, L.q, B, best.pa);
  for (int k = 0; k < 3; ++k) best.pb[k] = best.pa[k];
  RectTerms rest{};
  rest.d2 = F8{} + std::numeric_limits<float>::infinity();
  pointTerm(L.p, B, true, rest);
  pointTerm(L.q, B, true, rest);
  F8 dl[3];
  for (int k = 0; k < 3; ++k) dl[k] = L.q[k] - L.p[k];
  for (int j = 0; j < 4; ++j) {
    F8 db[3];
    for (int k = 0; k < 3; ++k) db[k] = kb[(j + 1) % 4][k] - kb[j][k];
    edgeEdge(L.p, dl, kb[j], db, rest);
  }
  return least(best, rest);
}

// The exact closest points in double of volumes a and b, one of them a strip (the other a
// strip or a line), from a to b.
CoreDistance exactStripCores(const HairSegments& s, int a, int b) {
  if (s.isStrip(a) && s.isStrip(b)) return rectangleRectangleCores(s.rectD(a), s.rectD(b));
  if (s.isStrip(b))
    return segmentRectangleCore({s.ax[a], s.ay[a], s.az[a]}, {s.bx[a], s.by[a], s.bz[a]},
                                s.rectD(b));
  // the rectangle is b's argument: swap and turn the result back
  CoreDistance d =
      segmentRectangleCore({s.ax[b], s.ay[b], s.az[b]}, {s.bx[b], s.by[b], s.bz[b]}, s.rectD(a));
  std::swap(d.on_a, d.on_b);
  d.normal = -d.normal;
  return d;
}

// The pairs of one kind, eight at a time: two strips (kLine false: A is volume a's
// rectangle, B volume b's) or a strip and a line (kLine true: A is the line, B the strip,
// whichever of a and b each is).
template <bool kLine>
struct StripBatch {
  static constexpr int kLanes = 8;
  const HairSegments* segs = nullptr;
  std::conditional_t<kLine, LineLanes, RectLanes> A;
  RectLanes B;
  F8 reach;
  int a[kLanes], b[kLanes];
  bool line_b[kLanes];  // kLine: the line is volume b (its results turned back to a → b)
  int n = 0;

  static void load(RectLanes& r, int k, const detail::RectD& d) {
    for (int x = 0; x < 3; ++x) {
      r.c[x][k] = static_cast<float>(d.c[x]);
      r.u[x][k] = static_cast<float>(d.u[x]);
      r.v[x][k] = static_cast<float>(d.v[x]);
      r.n[x][k] = static_cast<float>(d.n[x]);
    }
    r.hu[k] = static_cast<float>(d.hu);
    r.hv[k] = static_cast<float>(d.hv);
  }
  static void copyLane(RectLanes& r, int to, int from) {
    for (int x = 0; x < 3; ++x) {
      r.c[x][to] = r.c[x][from], r.u[x][to] = r.u[x][from];
      r.v[x][to] = r.v[x][from], r.n[x][to] = r.n[x][from];
    }
    r.hu[to] = r.hu[from], r.hv[to] = r.hv[from];
  }
  static void copyLane(LineLanes& l, int to, int from) {
    for (int x = 0; x < 3; ++x) l.p[x][to] = l.p[x][from], l.q[x][to] = l.q[x][from];
  }

  // queues the pair a < b; true when the batch is full
  bool add(int ia, int ib) {
    const HairSegments& s = *segs;
    if constexpr (kLine) {
      line_b[n] = s.isStrip(ia);
      const int line = line_b[n] ? ib : ia;
      A.p[0][n] = s.ax[line], A.p[1][n] = s.ay[line], A.p[2][n] = s.az[line];
      A.q[0][n] = s.bx[line], A.q[1][n] = s.by[line], A.q[2][n] = s.bz[line];
      load(B, n, s.rectD(line_b[n] ? ia : ib));
    } else {
      load(A, n, s.rectD(ia));
      load(B, n, s.rectD(ib));
    }
    reach[n] = s.r[ia] + s.r[ib];
    a[n] = ia;
    b[n] = ib;
    return ++n == kLanes;
  }

  // tests the queued pairs; emit(contacts, n) with the overlapping ones, in the order queued
  template <class Emit>
  void flush(const Emit& emit) {
    if (n == 0) return;
    for (int k = n; k < kLanes; ++k) {  // spare lanes repeat the first pair
      copyLane(A, k, 0);
      copyLane(B, k, 0);
      reach[k] = reach[0];
    }
    RectTerms t;
    if constexpr (kLine)
      t = lineRectangleTerms(A, B);
    else
      t = rectangleTerms(A, B);
    F8 d;
    for (int k = 0; k < kLanes; ++k) d[k] = std::sqrt(t.d2[k]);
    const I8 apart = ~t.crossing & (d > reach + kFloatSlack);
    const I8 overlap =
        (t.crossing & (reach > kFloatSlack)) | ((d < reach - kFloatSlack) & (d > kFloatSlack));
    const HairSegments& s = *segs;
    HairContact found[kLanes];
    int nfound = 0;
    for (int k = 0; k < n; ++k) {
      if (apart[k]) continue;
      const int ia = a[k], ib = b[k];
      const Vec3 a0(s.ax[ia], s.ay[ia], s.az[ia]), a1(s.bx[ia], s.by[ia], s.bz[ia]);
      const Vec3 b0(s.ax[ib], s.ay[ib], s.az[ib]), b1(s.bx[ib], s.by[ib], s.bz[ib]);
      CoreDistance cd;
      if (overlap[k]) {
        // from A to B
        cd.distance = t.crossing[k] ? 0.0f : d[k];
        cd.on_a = Vec3(t.pa[0][k], t.pa[1][k], t.pa[2][k]);
        cd.on_b = Vec3(t.pb[0][k], t.pb[1][k], t.pb[2][k]);
        if (t.crossing[k]) {
          // touching: the normal of A's rectangle (of B's when A is a line) turned towards
          // B, detail::finish's fallback
          Vec3 nr, ab(B.c[0][k], B.c[1][k], B.c[2][k]);
          if constexpr (kLine) {
            nr = Vec3(B.n[0][k], B.n[1][k], B.n[2][k]);
            ab -= 0.5f * Vec3(A.p[0][k] + A.q[0][k], A.p[1][k] + A.q[1][k], A.p[2][k] + A.q[2][k]);
          } else {
            nr = Vec3(A.n[0][k], A.n[1][k], A.n[2][k]);
            ab -= Vec3(A.c[0][k], A.c[1][k], A.c[2][k]);
          }
          cd.normal = nr.dot(ab) < 0.0f ? Vec3(-nr) : nr;
        } else {
          cd.normal = (cd.on_b - cd.on_a) / d[k];
        }
        if (kLine && line_b[k]) {
          // A was volume b: from a to b
          std::swap(cd.on_a, cd.on_b);
          cd.normal = -cd.normal;
        }
      } else {
        cd = exactStripCores(s, ia, ib);
      }
      if (contactFrom(cd, ia, ib, a0, a1, b0, b1, reach[k], found[nfound])) ++nfound;
    }
    n = 0;
    if (nfound > 0) emit(found, nfound);
  }
};

// The three batches of a cell's pairs (two lines, two strips, a strip and a line), each
// flushed when full and at the cell's end: the contacts come in an order fixed by the
// cell's entries, whatever the threads.
struct PairBatches {
  LineBatch lines;
  StripBatch<false> strips;
  StripBatch<true> mixed;

  explicit PairBatches(const HairSegments& s) { strips.segs = mixed.segs = &s; }
  // the pair ia < ib, whether each is a strip, the lines' ends and the pair's reach
  template <class Emit>
  void add(int ia, int ib, bool strip_a, bool strip_b, const Vec3& a0, const Vec3& a1,
           const Vec3& b0, const Vec3& b1, float reach, const Emit& emit) {
    if (strip_a && strip_b) {
      if (strips.add(ia, ib)) strips.flush(emit);
    } else if (strip_a || strip_b) {
      if (mixed.add(ia, ib)) mixed.flush(emit);
    } else if (lines.add(ia, ib, a0, a1, b0, b1, reach)) {
      lines.flush(emit);
    }
  }
  template <class Emit>
  void flush(const Emit& emit) {
    lines.flush(emit);
    strips.flush(emit);
    mixed.flush(emit);
  }
};

}  // namespace

bool overlapPair(const HairSegments& s, int a, int b, HairContact& c) {
  PairBatches one(s);
  bool hit = false;
  const auto take = [&](const HairContact* found, int) {
    c = found[0];
    hit = true;
  };
  one.add(a, b, s.isStrip(a), s.isStrip(b), {s.ax[a], s.ay[a], s.az[a]},
          {s.bx[a], s.by[a], s.bz[a]}, {s.ax[b], s.ay[b], s.az[b]}, {s.bx[b], s.by[b], s.bz[b]},
          s.r[a] + s.r[b], take);
  one.flush(take);
  return hit;
}

void bruteForceContacts(const HairSegments& segs, std::vector<HairContact>& out) {
  out.clear();
  HairContact c;
  for (int a = 0; a < segs.count; ++a)
    for (int b = a + 1; b < segs.count; ++b)
      if (pairEligible(segs, a, b) && overlapPair(segs, a, b, c)) out.push_back(c);
}

void HairGrid::findContacts(const HairSegments& segs, float cell_size,
                            std::vector<HairContact>& out, GridStats& stats) {
  struct Collect final : ContactSink {
    std::vector<std::vector<HairContact>>& found;
    int count = 0;
    explicit Collect(std::vector<std::vector<HairContact>>& f) : found(f) {}
    void chunks(int n) override {
      count = n;
      if (static_cast<int>(found.size()) < n) found.resize(n);
      for (int k = 0; k < n; ++k) found[k].clear();
    }
    void contacts(int k, const HairContact* c, int n) override {
      found[k].insert(found[k].end(), c, c + n);
    }
  } collect(found_);
  findContacts(segs, cell_size, collect, stats);
  out.clear();
  for (int k = 0; k < collect.count; ++k) out.insert(out.end(), found_[k].begin(), found_[k].end());
}

void HairGrid::findContacts(const HairSegments& segs, float cell_size, ContactSink& sink,
                            GridStats& stats) {
  stats = GridStats{};
  const int n = segs.count;
  if (n < 2) {
    sink.chunks(0);
    return;
  }
  // bounds of the hair
  float lo[3] = {segs.lox[0], segs.loy[0], segs.loz[0]};
  float hi[3] = {segs.hix[0], segs.hiy[0], segs.hiz[0]};
  for (int s = 1; s < n; ++s) {
    lo[0] = std::min(lo[0], segs.lox[s]), hi[0] = std::max(hi[0], segs.hix[s]);
    lo[1] = std::min(lo[1], segs.loy[s]), hi[1] = std::max(hi[1], segs.hiy[s]);
    lo[2] = std::min(lo[2], segs.loz[s]), hi[2] = std::max(hi[2], segs.hiz[s]);
  }
  float h = cell_size > 0.0f ? cell_size : segs.mean_length;
  h = std::max(h, 1e-4f);
  int dim[3];
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      dim[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k]) / h)));
      cells *= dim[k];
    }
    if (cells <= kMaxCells) break;
    h *= 1.25f;
  }
  const float inv_h = 1.0f / h;
  const int ncell = dim[0] * dim[1] * dim[2];
  stats.cells = ncell;
  stats.cell_size = h;
  auto cellOf = [&](float v, int k) {
    return std::clamp(static_cast<int>((v - lo[k]) * inv_h), 0, dim[k] - 1);
  };
  // each segment's cells (its bounds' corners'), once: the counting sort's two passes and
  // the sweep's owner test read them; and what the sweep and the tests read of it, in one
  // record (a cell copies its entries' records: one read each instead of one per array)
  seg_cells_.resize(static_cast<std::size_t>(n));
  packed_.resize(static_cast<std::size_t>(n));
  by_lox_.resize(static_cast<std::size_t>(n));
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int s = r.begin(); s != r.end(); ++s) {
      const SegmentCells sc = {
          {cellOf(segs.lox[s], 0), cellOf(segs.loy[s], 1), cellOf(segs.loz[s], 2)},
          {cellOf(segs.hix[s], 0), cellOf(segs.hiy[s], 1), cellOf(segs.hiz[s], 2)}};
      seg_cells_[s] = sc;
      packed_[s] = {segs.lox[s],
                    segs.hix[s],
                    segs.loy[s],
                    segs.hiy[s],
                    segs.loz[s],
                    segs.hiz[s],
                    s,
                    sc.lo[0],
                    sc.lo[1],
                    sc.lo[2],
                    {segs.ax[s], segs.ay[s], segs.az[s]},
                    {segs.bx[s], segs.by[s], segs.bz[s]},
                    segs.r[s],
                    segs.skeleton[s],
                    segs.section[s],
                    segs.level[s],
                    segs.isStrip(s)};
      by_lox_[s] = {segs.lox[s], s};
    }
  });
  // the segments by the lower x of their bounds (then index: a total order, so the sort's
  // result is unique): the counting sort below, taking them in this order, leaves every
  // cell's entries sorted for the sweep
  tbb::parallel_sort(by_lox_.begin(), by_lox_.end());
  // counting sort of (cell, segment) entries
  cell_start_.assign(static_cast<std::size_t>(ncell) + 1, 0);
  for (int s = 0; s < n; ++s) {
    const int *c0 = seg_cells_[s].lo, *c1 = seg_cells_[s].hi;
    for (int z = c0[2]; z <= c1[2]; ++z)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int x = c0[0]; x <= c1[0]; ++x) ++cell_start_[(z * dim[1] + y) * dim[0] + x + 1];
  }
  busy_cells_.clear();
  for (int c = 0; c < ncell; ++c) {
    if (cell_start_[c + 1] >= 2) busy_cells_.push_back(c);
    cell_start_[c + 1] += cell_start_[c];
  }
  const int entries = cell_start_[ncell];
  stats.entries = entries;
  if (static_cast<int>(cell_entries_.size()) < entries) cell_entries_.resize(entries);
  cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (const auto& [lox, s] : by_lox_) {
    const int *c0 = seg_cells_[s].lo, *c1 = seg_cells_[s].hi;
    for (int z = c0[2]; z <= c1[2]; ++z)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int x = c0[0]; x <= c1[0]; ++x)
          cell_entries_[cursor_[(z * dim[1] + y) * dim[0] + x]++] = s;
  }

  // pairs, cell by cell in parallel: busy cells in fixed chunks, each chunk's contacts handed
  // to the sink in order (chunk by chunk: the same order for any thread count)
  constexpr int kChunk = 32;
  const int nchunk = (static_cast<int>(busy_cells_.size()) + kChunk - 1) / kChunk;
  chunks_.assign(static_cast<std::size_t>(nchunk), Chunk{});
  sink.chunks(nchunk);
  tbb::parallel_for(tbb::blocked_range<int>(0, nchunk, 1), [&](const tbb::blocked_range<int>& r) {
    // one cell's entries, sorted by the lower x of their bounds, with what the sweep and
    // the test of two lines read (kept per thread)
    static thread_local std::vector<Entry> cell;
    static thread_local CellBounds bounds;
    PairBatches batches(segs);
    for (int k = r.begin(); k != r.end(); ++k) {
      Chunk& out_k = chunks_[k];
      const auto emit = [&](const HairContact* found, int nfound) {
        out_k.contacts += nfound;
        sink.contacts(k, found, nfound);
      };
      const int end = std::min<int>(static_cast<int>(busy_cells_.size()), (k + 1) * kChunk);
      for (int q = k * kChunk; q < end; ++q) {
        const int id = busy_cells_[q];
        const int cx = id % dim[0], cy = (id / dim[0]) % dim[1], cz = id / (dim[0] * dim[1]);
        cell.clear();
        for (int e = cell_start_[id]; e < cell_start_[id + 1]; ++e)
          cell.push_back(packed_[cell_entries_[e]]);
        const int m = static_cast<int>(cell.size());
        bounds.fill(cell);
        // the entries whose bounds start in this cell along x come last (sorted by lower x); a
        // pair of two that start before it is owned by a cell before it
        int native = 0;
        while (native < m && cell[native].cx < cx) ++native;
        for (int i = 0; i < m; ++i) {
          const Entry& ei = cell[i];
          // sweep: only the entries whose x extent starts inside this one's (and, for one that
          // starts before this cell, in this cell)
          const int jbegin = ei.cx == cx ? i + 1 : std::max(i + 1, native);
          int jend = jbegin;
          while (jend < m && cell[jend].lox <= ei.hix) ++jend;
          out_k.candidates += jend - jbegin;
          for (int j0 = jbegin; j0 < jend; j0 += 8) {
            // of eight candidates, those whose bounds overlap this one's and whose pair this
            // cell owns: it holds the lower corner of the bounds' intersection (whose cell is
            // the larger of the two lower corners', cellOf being monotonic)
            unsigned hits = bounds.pairsOwned(ei, j0, cx, cy, cz);
            if (jend - j0 < 8) hits &= (1u << (jend - j0)) - 1u;
            for (; hits != 0; hits &= hits - 1) {
              const Entry& ej = cell[j0 + __builtin_ctz(hits)];
              // pairEligible
              if (ei.level == ej.level ? ei.skeleton == ej.skeleton : ei.section == ej.section)
                continue;
              ++out_k.tested;
              const bool i_first = ei.seg < ej.seg;
              const Entry& ea = i_first ? ei : ej;
              const Entry& eb = i_first ? ej : ei;
              batches.add(ea.seg, eb.seg, ea.strip, eb.strip, ea.a, ea.b, eb.a, eb.b, ea.r + eb.r,
                          emit);
            }
          }
        }
        batches.flush(emit);
      }
    }
  });
  for (const Chunk& chunk : chunks_) {
    stats.candidates += chunk.candidates;
    stats.tested += chunk.tested;
    stats.contacts += static_cast<int>(chunk.contacts);
  }
}

}  // namespace hairlod::collide
