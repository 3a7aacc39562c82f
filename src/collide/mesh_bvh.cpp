#include "collide/mesh_bvh.h"

#include <immintrin.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "collide/lanes.h"

namespace hairlod::collide {
namespace {

using detail::clamp01;
using detail::kPointLength2;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kInfD = std::numeric_limits<double>::infinity();

// A triangle is degenerate (its three edges and no face) when sin² of its angle at corner 0
// is at or below this: its width is then under 1e-7 of its length, below the float rounding
// of its own corners, and the face-region arithmetic (a Gram determinant) would be noise.
constexpr double kDegenerateSin2 = 1e-14;
// Barycentric coordinates at or below this count as 0 when the closest point's feature is
// chosen. A point found in a face just beside an edge (or on an edge just beside a vertex)
// is given the edge's (vertex's) pseudo-normal: its sign is right either way, because the
// face normal and the edge's (the vertex's) pseudo-normal make an acute angle, whereas the
// converse mistake, a face normal for a point whose true feature is an edge, can flip the
// sign at a sharp edge.
constexpr double kFeatureTolerance = 1e-6;
// The float lower bounds of the search are allowed this much rounding, relative to the size
// of the coordinates (query and mesh): a volume or triangle is skipped only when it is
// farther than the best so far by more than the slack, so the search finds exactly what the
// brute force over every triangle finds. Float arithmetic on coordinates of size s errs by
// ~1e-6·s at most here; the slack (2·10⁻⁷ m for a head) costs nothing measurable.
constexpr float kSlackRelative = 4e-6f;

// The float distances that screen a leaf's triangles before the exact ones (blockDistances)
// err by rounding only: every term is a difference of nearby points or a clamped parameter
// computed from cross products, so that near parallel edges cost no precision. Measured on
// the test meshes' 5.4 M screened triangles (grazing and parallel segments included), the
// largest error was 1.7e-7 m on a query 0.7 m away, 2.6e-8 m within 3 mm of the surface. A
// triangle is skipped only when its float distance exceeds the bound by more than this
// allowance, 1e-5 of the coordinates' size (2.5 µm on a head) plus 1e-4 of the segment's
// length, so the exact search still sees every triangle that can win or tie.
constexpr float kScreenRelative = 1e-5f;
constexpr float kScreenLength = 1e-4f;

// The traversal stack: each level of wide nodes leaves at most seven entries on it (a median
// split halves the triangles at every binary level, and a wide node spans three of those, so
// 64 entries hold the nine wide levels of any mesh of up to 2^27 leaves; build() checks).
constexpr int kStackSize = 64;

// A block's lanes (one per triangle of a block) and a wide node's (one per node): lanes::F8.
constexpr int kLanes = detail::kBlockLanes;
static_assert(kLanes == 8 && detail::kNodeLanes == 8, "blocks and wide nodes: lanes::F8");
using FB = lanes::F8;
constexpr unsigned kAllLanes = (1u << kLanes) - 1u;

FB loadB(const float* p) {
  FB v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class V>
V vabs(V x) {
  return x < 0.0f ? -x : x;
}
template <class V>
V positive(V x) {
  return x > 0.0f ? x : V{};
}

// Features of a triangle that a closest point can lie on. Edge k runs from corner k to k + 1.
enum Feature : int { kFace = 0, kEdge0, kEdge1, kEdge2, kVertex0, kVertex1, kVertex2 };

struct TriangleD {
  Vec3d p[3];
  bool degenerate;
  // for pruning (not for the distances): the unit normal and the edges' unit outward
  // normals in the plane, to float precision; unused when degenerate
  Vec3d n, m[3];
};

// Sub-cases are skipped when their lower bound exceeds the best so far by more than this
// fraction of the distances the bound is computed from: the bounds use the float-rounded
// normals (errors ~1e-7), which make them too large by up to ~2e-7 of those distances.
constexpr double kPruneSlack = 1e-6;

// A point of a triangle with its barycentric coordinates.
struct TrianglePoint {
  Vec3d q;
  double w[3];
};

double dist2(const Vec3d& a, const Vec3d& b) {
  return (b - a).squaredNorm();
}

// The parameter of the point of segment a + s·d, s ∈ [0, 1], closest to p (0 for a point).
double segmentParameter(const Vec3d& p, const Vec3d& a, const Vec3d& d) {
  const double dd = d.squaredNorm();
  if (dd <= kPointLength2) return 0.0;
  return clamp01((p - a).dot(d) / dd);
}

// The point on edge k at parameter s, as a triangle point.
TrianglePoint edgePoint(const TriangleD& t, int k, double s) {
  const int k1 = (k + 1) % 3;
  TrianglePoint out;
  out.q = t.p[k] + s * (t.p[k1] - t.p[k]);
  out.w[0] = out.w[1] = out.w[2] = 0.0;
  out.w[k] = 1.0 - s;
  out.w[k1] += s;
  return out;
}

// The closest point of a degenerate triangle to p: the nearest of its three edges.
TrianglePoint closestOnEdges(const Vec3d& p, const TriangleD& t) {
  TrianglePoint best{};
  double best2 = kInfD;
  for (int k = 0; k < 3; ++k) {
    const TrianglePoint c = edgePoint(t, k, segmentParameter(p, t.p[k], t.p[(k + 1) % 3] - t.p[k]));
    const double d2 = dist2(p, c.q);
    if (d2 < best2) {
      best = c;
      best2 = d2;
    }
  }
  return best;
}

// The point of triangle t closest to p (Ericson, Real-Time Collision Detection, §5.1.5): the
// Voronoi regions of the corners, then of the edges, tested with the same six dot products;
// what is left is the face. The edge denominators are squared edge lengths (> 0 for a
// non-degenerate triangle). On a near-sliver the region tests va, vb, vc ≤ 0 can err, but
// only for points whose barycentric coordinate is within 1e-16/sin² of 0, i.e. within that
// fraction of an altitude (itself ~sin × the edges) of the edge: no error that shows in float.
TrianglePoint closestOnTriangle(const Vec3d& p, const TriangleD& t) {
  if (t.degenerate) return closestOnEdges(p, t);
  const Vec3d& a = t.p[0];
  const Vec3d& b = t.p[1];
  const Vec3d& c = t.p[2];
  const Vec3d ab = b - a;
  const Vec3d ac = c - a;
  const Vec3d ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, {1.0, 0.0, 0.0}};
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, {0.0, 1.0, 0.0}};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return {a + v * ab, {1.0 - v, v, 0.0}};
  }
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, {0.0, 0.0, 1.0}};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return {a + w * ac, {1.0 - w, 0.0, w}};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {b + w * (c - b), {0.0, 1.0 - w, w}};
  }
  // the face: p projected onto the plane. Ericson's a + v·ab + w·ac with v, w = vb, vc over
  // the Gram determinant va + vb + vc multiplies the determinant's relative error (1e-16/sin²
  // of the sharpest angle) by the edge lengths; the projection along the cross product errs
  // by 1e-16/sin of the distance instead, which keeps slivers exact to float precision
  const Vec3d n = ab.cross(ac);
  const double nn = n.squaredNorm();
  const Vec3d q = p - (ap.dot(n) / nn) * n;
  const double v = (q - a).cross(ac).dot(n) / nn;
  const double w = ab.cross(q - a).dot(n) / nn;
  return {q, {1.0 - v - w, v, w}};
}

// Closest points of a segment (or rectangle) and a triangle, with the segment parameter and
// the barycentric coordinates of the triangle's point.
struct CorePair {
  Vec3d on_query, on_mesh;
  double s;
  double w[3];
  double d2;
};

// Segment p–q against triangle t. F(s, β) = |P(s) − T(β)|² is convex on [0, 1] × triangle,
// so, as for a segment against a rectangle (ssv.cpp): some minimiser has s ∈ {0, 1} (an
// endpoint against the triangle), or β on an edge (the segment against an edge), or all are
// interior in both; then P − T ⟂ the plane and the segment, so either P ≠ T and the segment
// is parallel to the plane (sliding along it keeps the distance until one of the first two
// kinds is reached) or P = T, a crossing, unique unless the segment lies in the plane, where
// the contact set reaches an edge again. So the minimum is the least of: the crossing, two
// endpoint–triangle and three segment–edge distances, each exact.
CorePair segmentTriangle(const Vec3d& p, const Vec3d& q, const TriangleD& t,
                         double limit2 = kInfD) {
  const Vec3d d = q - p;
  CorePair best;
  best.d2 = kInfD;
  // heights over the plane (unnormalised)
  double hp = 0.0, hq = 0.0, nn = 0.0;
  if (!t.degenerate) {
    // the segment crossing the face: distance 0
    const Vec3d n = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]);
    nn = n.squaredNorm();
    hp = (p - t.p[0]).dot(n);
    hq = (q - t.p[0]).dot(n);
    if (!((hp > 0.0 && hq > 0.0) || (hp < 0.0 && hq < 0.0) || hp == hq)) {
      const double s = hp / (hp - hq);
      const Vec3d x = p + s * d;
      const double e0 = (t.p[1] - t.p[0]).cross(x - t.p[0]).dot(n);
      const double e1 = (t.p[2] - t.p[1]).cross(x - t.p[1]).dot(n);
      const double e2 = (t.p[0] - t.p[2]).cross(x - t.p[2]).dot(n);
      if (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) {
        // x is on the segment and, to rounding, on the face: both closest points (distance
        // exactly 0) rather than two roundings of one point
        return {x, x, s, {e1 / nn, e2 / nn, e0 / nn}, 0.0};
      }
    }
  }
  // what a sub-case must beat: the best of this triangle so far, and the caller's, plus the
  // bound's rounding (`extent`: the size of the vectors it is computed from)
  const auto beaten = [&](double lower2, double extent) {
    const double reach = std::sqrt(std::min(best.d2, limit2)) + kPruneSlack * extent;
    return lower2 > reach * reach;
  };
  // the endpoints against the triangle, each at least its height over the plane away
  for (int e = 0; e < 2; ++e) {
    const Vec3d& x = e == 0 ? p : q;
    const double h = e == 0 ? hp : hq;
    if (!t.degenerate && beaten(h * h / nn, (x - t.p[0]).norm())) continue;
    const TrianglePoint c = closestOnTriangle(x, t);
    const double d2 = dist2(x, c.q);
    if (d2 < best.d2) best = {x, c.q, static_cast<double>(e), {c.w[0], c.w[1], c.w[2]}, d2};
  }
  // the segment against the three edges. Projected onto n and the edge's outward normal m
  // (orthonormal), edge k is the origin and the segment the 2-D segment between its
  // endpoints' (height, clearance); their distance bounds the segment–edge distance
  for (int k = 0; k < 3; ++k) {
    const Vec3d& e0 = t.p[k];
    const Vec3d& e1 = t.p[(k + 1) % 3];
    if (!t.degenerate) {
      const Vec3d wp = p - e0, wq = q - e0;
      const double ax = wp.dot(t.n), ay = wp.dot(t.m[k]);
      const double bx = wq.dot(t.n) - ax, by = wq.dot(t.m[k]) - ay;
      const double len2 = bx * bx + by * by;
      const double s = len2 > 0.0 ? clamp01(-(ax * bx + ay * by) / len2) : 0.0;
      const double ox = ax + s * bx, oy = ay + s * by;
      if (beaten(ox * ox + oy * oy, wp.norm() + wq.norm())) continue;
    }
    const detail::ClosestPair cp = detail::segmentSegment(p, q, e0, e1);
    const double d2 = dist2(cp.on_a, cp.on_b);
    if (d2 < best.d2) {
      const TrianglePoint e = edgePoint(t, k, segmentParameter(cp.on_b, e0, e1 - e0));
      best = {cp.on_a, cp.on_b, segmentParameter(cp.on_a, p, d), {e.w[0], e.w[1], e.w[2]}, d2};
    }
  }
  return best;
}

// Rectangle r against triangle t. As for two rectangles (ssv.cpp), G over both polygons'
// parameters is convex: a minimiser with the rectangle's point on its boundary is an edge of
// the rectangle against the triangle, one with the triangle's point on its boundary an edge
// of the triangle against the rectangle, and if every minimiser is interior in both the
// planes are parallel (slide to a boundary) or the polygons touch (the contact set is convex
// and its boundary lies on one of the boundaries). So the minimum is over the four
// edge–triangle and three edge–rectangle problems, each exact.
CorePair rectangleTriangle(const detail::RectD& r, const TriangleD& t, double limit2 = kInfD) {
  const Vec3d eu = r.hu * r.u;
  const Vec3d ev = r.hv * r.v;
  const Vec3d k[4] = {r.c - eu - ev, r.c + eu - ev, r.c + eu + ev, r.c - eu + ev};
  CorePair best;
  best.d2 = kInfD;
  for (int i = 0; i < 4; ++i) {
    const CorePair c = segmentTriangle(k[i], k[(i + 1) % 4], t, std::min(limit2, best.d2));
    if (c.d2 < best.d2) best = c;
    if (best.d2 == 0.0) break;
  }
  for (int e = 0; e < 3 && best.d2 > 0.0; ++e) {
    const Vec3d& e0 = t.p[e];
    const Vec3d& e1 = t.p[(e + 1) % 3];
    const detail::ClosestPair cp = detail::segmentRectangle(e0, e1, r);
    const double d2 = dist2(cp.on_a, cp.on_b);
    if (d2 < best.d2) {
      const TrianglePoint te = edgePoint(t, e, segmentParameter(cp.on_a, e0, e1 - e0));
      best = {cp.on_b, cp.on_a, 0.0, {te.w[0], te.w[1], te.w[2]}, d2};
    }
  }
  best.s = 0.0;
  return best;
}

// The feature a point with barycentric coordinates w lies on (see kFeatureTolerance).
Feature featureOf(const double w[3]) {
  const bool zero[3] = {w[0] <= kFeatureTolerance, w[1] <= kFeatureTolerance,
                        w[2] <= kFeatureTolerance};
  const int nzero = zero[0] + zero[1] + zero[2];
  if (nzero >= 2) {
    // the corner with the largest weight
    const int k = w[0] >= w[1] && w[0] >= w[2] ? 0 : (w[1] >= w[2] ? 1 : 2);
    return static_cast<Feature>(kVertex0 + k);
  }
  if (nzero == 1) {
    // the edge opposite the zero corner: corner 2 → edge 0 (0–1), 0 → edge 1, 1 → edge 2
    const int k = zero[2] ? 0 : (zero[0] ? 1 : 2);
    return static_cast<Feature>(kEdge0 + k);
  }
  return kFace;
}

// A float no smaller than r, nor than r·(1 + 1e-6): radii rounded outward, so that a volume
// stored in float still holds what was fitted in double.
float roundUp(double r) {
  const double want = r * (1.0 + 1e-6);
  float f = static_cast<float>(want);
  while (static_cast<double>(f) < want) f = std::nextafter(f, kInf);
  return f;
}

// The unit vector n, or the fallback when n is (numerically) zero.
Vec3d unitOr(const Vec3d& n, const Vec3d& fallback) {
  const double len = n.norm();
  return len > 1e-300 && std::isfinite(len) ? Vec3d(n / len) : fallback;
}

// The bounding sphere about the volume's centre (the rectangle's): the farthest point.
void fitSphere(const std::vector<Vec3d>& pts, detail::BvhVolume& vol) {
  const Vec3d c(vol.c[0], vol.c[1], vol.c[2]);
  double r2 = 0.0;
  for (const Vec3d& p : pts) r2 = std::max(r2, dist2(p, c));
  vol.s = roundUp(std::sqrt(r2));
}

// Rectangle swept sphere of points, after PQP's RSS fit: the principal axes of the points
// (covariance eigenvectors), the rectangle in the plane of the two largest, the radius from
// the extent along the third. A point at height dz over the rectangle's plane is covered up
// to sqrt(r² − dz²) beyond an edge, which shrinks the rectangle's extents; points that are
// left uncovered past a corner pull that corner out along their diagonal. The radius is
// then re-measured against the rectangle as stored in float.
void fitRss(const std::vector<Vec3d>& pts, detail::BvhVolume& vol) {
  Vec3d mean = Vec3d::Zero();
  for (const Vec3d& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Mat3d cov = Mat3d::Zero();
  for (const Vec3d& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3d> es(cov);
  // axes: u the largest spread, v the second, n = u × v; made orthonormal in float
  const Vec3 uf = es.eigenvectors().col(2).cast<float>().normalized();
  Vec3d vd = es.eigenvectors().col(1);
  vd = (vd - vd.dot(uf.cast<double>()) * uf.cast<double>()).normalized();
  const Vec3 vf = vd.cast<float>().normalized();
  const Vec3 nf = uf.cross(vf).normalized();
  const Vec3d u = uf.cast<double>(), v = vf.cast<double>(), n = nf.cast<double>();

  // thickness: the radius and the height of the rectangle's plane
  double zmin = kInfD, zmax = -kInfD;
  for (const Vec3d& p : pts) {
    zmin = std::min(zmin, p.dot(n));
    zmax = std::max(zmax, p.dot(n));
  }
  const double cz = 0.5 * (zmin + zmax);
  const double r = 0.5 * (zmax - zmin);
  // extents, each point covered up to its allowance a = sqrt(r² − dz²) beyond an edge
  std::vector<double> allow(pts.size());
  double minx = kInfD, maxx = -kInfD, miny = kInfD, maxy = -kInfD;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double dz = pts[i].dot(n) - cz;
    allow[i] = std::sqrt(std::max(r * r - dz * dz, 0.0));
    const double x = pts[i].dot(u), y = pts[i].dot(v);
    minx = std::min(minx, x + allow[i]);
    maxx = std::max(maxx, x - allow[i]);
    miny = std::min(miny, y + allow[i]);
    maxy = std::max(maxy, y - allow[i]);
  }
  if (minx > maxx) minx = maxx = 0.5 * (minx + maxx);
  if (miny > maxy) miny = maxy = 0.5 * (miny + maxy);
  // corners: a point beyond a corner by more than its allowance pulls the corner out along
  // the diagonal to it, until it is exactly covered (the rectangle only grows)
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double x = pts[i].dot(u), y = pts[i].dot(v);
    const double dx = x < minx ? minx - x : (x > maxx ? x - maxx : 0.0);
    const double dy = y < miny ? miny - y : (y > maxy ? y - maxy : 0.0);
    const double g = std::sqrt(dx * dx + dy * dy);
    if (g <= allow[i]) continue;
    const double k = allow[i] / g;
    if (x < minx) minx = x + k * dx;
    if (x > maxx) maxx = x - k * dx;
    if (y < miny) miny = y + k * dy;
    if (y > maxy) maxy = y - k * dy;
  }
  const Vec3 c = (0.5 * (minx + maxx) * u + 0.5 * (miny + maxy) * v + cz * n).cast<float>();
  const float hu = roundUp(0.5 * (maxx - minx));
  const float hv = roundUp(0.5 * (maxy - miny));
  // the radius against the rectangle as stored, evaluated as the queries do (in double here)
  double rr = 0.0;
  for (const Vec3d& p : pts) {
    const Vec3d w = p - c.cast<double>();
    const double gx = std::max(std::abs(w.dot(u)) - hu, 0.0);
    const double gy = std::max(std::abs(w.dot(v)) - hv, 0.0);
    const double gz = w.dot(n);
    rr = std::max(rr, gx * gx + gy * gy + gz * gz);
  }
  for (int i = 0; i < 3; ++i) {
    vol.c[i] = c[i];
    vol.u[i] = uf[i];
    vol.v[i] = vf[i];
  }
  vol.hu = hu;
  vol.hv = hv;
  vol.r = roundUp(std::sqrt(rr));
}

// The planes bounding a triangle, into lane k of its block: its own (unit normal n, offset
// d) and, in it, the three edges' (unit outward normals m_j, offsets o_j); all zero (no
// bound) for a degenerate triangle.
void fitTriangleBound(const TriangleD& t, const Vec3& face, detail::BvhTriangleBlock& b, int k) {
  if (t.degenerate) return;
  const Vec3d n = face.cast<double>();
  b.nx[k] = face.x();
  b.ny[k] = face.y();
  b.nz[k] = face.z();
  b.d[k] = static_cast<float>(n.dot(t.p[0]));
  for (int j = 0; j < 3; ++j) {
    // counter-clockwise about n, so edge × n points away from the opposite corner
    const Vec3 m = (t.p[(j + 1) % 3] - t.p[j]).cross(n).normalized().cast<float>();
    b.mx[j][k] = m.x();
    b.my[j][k] = m.y();
    b.mz[j][k] = m.z();
    b.mo[j][k] = static_cast<float>(m.cast<double>().dot(t.p[j]));
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------
// queries

// A query core as a zonotope: centre m plus Σ ±e_k (a point: K = 0, a segment: K = 1, a
// rectangle: K = 2), in float for the lower bounds, with the exact core in double.
template <int K>
struct MeshBvh::Query {
  float m[3];
  float e[K > 0 ? K : 1][3];
  float radius;  // of the sphere about m holding the core
  float slack;   // rounding allowance of the lower bounds
  float screen;  // error allowance of the float distances that screen triangles
  Vec3d p, q;    // point: p; segment: p–q
  detail::RectD rect;
};

struct MeshBvh::Candidate {
  double d2 = kInfD;
  Vec3d on_query{0, 0, 0}, on_mesh{0, 0, 0};
  double t = 0.0;
  double w[3] = {0.0, 0.0, 0.0};  // barycentric coordinates of on_mesh
  int triangle = -1;              // the mesh's index
};

namespace {

// The order of the results: nearer first, then the lower triangle index (so that the result
// does not depend on the order triangles are visited in, e.g. where a hint starts).
template <typename C>
bool better(const C& c, const C& best) {
  return c.d2 < best.d2 || (c.d2 == best.d2 && c.triangle < best.triangle);
}

// Within the query's bound: the distance as reported (rounded to float) at most max_distance.
template <typename C>
bool within(const C& c, float max_distance) {
  return static_cast<float>(std::sqrt(c.d2)) <= max_distance;
}

template <typename Q>
void setSlack(Q& q, float scale) {
  float s = std::max({std::abs(q.m[0]), std::abs(q.m[1]), std::abs(q.m[2])}) + q.radius;
  q.slack = kSlackRelative * (s + scale);
  q.screen = kScreenRelative * (s + scale) + kScreenLength * 2.0f * q.radius;
}

}  // namespace

template <int K>
[[gnu::always_inline]] inline int MeshBvh::wideLowerBounds(const Query<K>& q,
                                                           const detail::BvhWideNode& n,
                                                           float bound,
                                                           float lower[detail::kNodeLanes]) const {
  // the nodes' spheres against the query's sphere
  const FB wx = q.m[0] - loadB(n.cx), wy = q.m[1] - loadB(n.cy), wz = q.m[2] - loadB(n.cz);
  const FB reach = bound + loadB(n.s) + q.radius;
  const auto far_sphere = wx * wx + wy * wy + wz * wz > reach * reach;
  // the rectangle swept spheres: the query's bounding box in each rectangle's frame against
  // the rectangle (exact for a point); n = u × v, computed rather than loaded
  const FB ux = loadB(n.ux), uy = loadB(n.uy), uz = loadB(n.uz);
  const FB vx = loadB(n.vx), vy = loadB(n.vy), vz = loadB(n.vz);
  const FB nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  FB ex = FB{}, ey = FB{}, ez = FB{};
  for (int k = 0; k < K; ++k) {
    ex += vabs(q.e[k][0] * ux + q.e[k][1] * uy + q.e[k][2] * uz);
    ey += vabs(q.e[k][0] * vx + q.e[k][1] * vy + q.e[k][2] * vz);
    ez += vabs(q.e[k][0] * nx + q.e[k][1] * ny + q.e[k][2] * nz);
  }
  const FB gx = positive(vabs(wx * ux + wy * uy + wz * uz) - ex - loadB(n.hu));
  const FB gy = positive(vabs(wx * vx + wy * vy + wz * vz) - ey - loadB(n.hv));
  const FB gz = positive(vabs(wx * nx + wy * ny + wz * nz) - ez);
  const FB g2 = gx * gx + gy * gy + gz * gz;
  const FB r = loadB(n.r);
  const FB reach_rss = bound + r;
  const auto far = far_sphere | (g2 > reach_rss * reach_rss);
#if defined(__AVX__)
  FB lb = reinterpret_cast<FB>(_mm256_sqrt_ps(reinterpret_cast<__m256>(g2))) - r;
#else
  FB lb = g2;
  for (int k = 0; k < detail::kNodeLanes; ++k) lb[k] = std::sqrt(g2[k]);
  lb -= r;
#endif
  std::memcpy(lower, &lb, sizeof lb);
  // the lanes within reach, as bits (unused lanes are masked by n.live)
  return ~lanes::maskBits(far) & n.live;
}

template <int K>
[[gnu::always_inline]] inline int MeshBvh::trianglesNear(const Query<K>& q, int block,
                                                         float bound) const {
  // a triangle lies in its plane and behind its three edge planes, which are orthogonal to
  // the plane: the distance to it is at least sqrt(h² + g²), h the query's clearance from
  // the plane and g its largest clearance beyond an edge plane
  const detail::BvhTriangleBlock& b = tri_block_[block];
  const FB nx = loadB(b.nx), ny = loadB(b.ny), nz = loadB(b.nz);
  if constexpr (K == 1) {
    // a segment a–b: in the plane of n and one edge normal m_j (orthonormal), the triangle
    // lies on the half-line {h = 0, g ≤ 0} and the segment maps to the 2-D segment from
    // (h(a), g(a)) to (h(b), g(b)); their distance (a segment against a ray: the crossing,
    // or an endpoint of one against the other) bounds the 3-D one, for each edge
    const float ax = q.m[0] - q.e[0][0], ay = q.m[1] - q.e[0][1], az = q.m[2] - q.e[0][2];
    const float bx = q.m[0] + q.e[0][0], by = q.m[1] + q.e[0][1], bz = q.m[2] + q.e[0][2];
    const FB d = loadB(b.d);
    const FB h0 = ax * nx + ay * ny + az * nz - d;
    const FB h1 = bx * nx + by * ny + bz * nz - d;
    const auto crosses = (h0 <= 0.0f) == (h1 >= 0.0f);
    const FB dh = h1 - h0;
    FB worst = FB{};
    for (int j = 0; j < 3; ++j) {
      const FB mx = loadB(b.mx[j]), my = loadB(b.my[j]), mz = loadB(b.mz[j]), mo = loadB(b.mo[j]);
      const FB g0 = ax * mx + ay * my + az * mz - mo;
      const FB g1 = bx * mx + by * my + bz * mz - mo;
      const FB dg = g1 - g0;
      // the endpoints against the ray, the ray's end (the origin) against the segment
      const FB pa = positive(g0), pb = positive(g1);
      FB d2 = h0 * h0 + pa * pa;
      const FB db2 = h1 * h1 + pb * pb;
      d2 = db2 < d2 ? db2 : d2;
      const FB len2 = dh * dh + dg * dg;
      FB t = -(h0 * dh + g0 * dg) / len2;
      t = t > 0.0f ? t : FB{};
      t = t < 1.0f ? t : FB{} + 1.0f;
      const FB ox = h0 + t * dh, oy = g0 + t * dg;
      const FB o2 = ox * ox + oy * oy;
      d2 = len2 > 0.0f && o2 < d2 ? o2 : d2;
      // the segment through the ray: distance 0 (a NaN y for a degenerate lane is no crossing)
      const FB y = g0 - dg * h0 / dh;
      d2 = crosses & (y <= 0.0f) ? FB{} : d2;
      worst = d2 > worst ? d2 : worst;
    }
    const auto far = worst > bound * bound;
    return ~lanes::maskBits(far) & kAllLanes;
  }
  FB spread = FB{};
  for (int k = 0; k < K; ++k) spread += vabs(q.e[k][0] * nx + q.e[k][1] * ny + q.e[k][2] * nz);
  const FB h = positive(vabs(q.m[0] * nx + q.m[1] * ny + q.m[2] * nz - loadB(b.d)) - spread);
  FB g = FB{};
  for (int j = 0; j < 3; ++j) {
    const FB mx = loadB(b.mx[j]), my = loadB(b.my[j]), mz = loadB(b.mz[j]);
    FB beyond = q.m[0] * mx + q.m[1] * my + q.m[2] * mz - loadB(b.mo[j]);
    for (int k = 0; k < K; ++k) beyond -= vabs(q.e[k][0] * mx + q.e[k][1] * my + q.e[k][2] * mz);
    g = beyond > g ? beyond : g;
  }
  const auto far = h * h + g * g > bound * bound;
  return ~lanes::maskBits(far) & kAllLanes;
}

namespace {

// 3-vectors in a block's lanes (a triangle each); a scalar broadcasts.
struct VB {
  FB x, y, z;
};
VB sub(const VB& a, const VB& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
FB dot(const VB& a, const VB& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
VB cross(const VB& a, const VB& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
using lanes::clamp01;

// Squared distance of point x (one per lane) to the segments s + t·e, t ∈ [0, 1]
// (ee = e·e; a zero-length segment is its point).
FB pointSegment2(const VB& x, const VB& s, const VB& e, FB ee) {
  const VB r = sub(x, s);
  const FB t = ee > 0.0f ? clamp01(dot(r, e) / ee) : FB{};
  const VB d{r.x - t * e.x, r.y - t * e.y, r.z - t * e.z};
  return dot(d, d);
}

// Squared distance of the query segment p + s·dq (the same in every lane; aa = dq·dq,
// inv_aa its inverse or 0 for a point) to the segments s + t·e (Ericson §5.1.9, float).
FB segmentSegment2(const VB& p, const VB& dq, float aa, float inv_aa, const VB& s0, const VB& e) {
  const VB r = sub(p, s0);
  const FB ee = dot(e, e), b = dot(dq, e), c = dot(dq, r), f = dot(e, r);
  // s = (b·f − c·ee) / (aa·ee − b²) with both sides as cross products (Lagrange's
  // identity): n = dq × e, s = −n·(r × e) / n·n. Near parallel, aa·ee − b² cancels to a few
  // digits in float and s comes out anywhere in [0, 1] (the distance then errs by up to
  // ~sqrt(ε) of the length); the cross products keep s to ~ε / sin of the angle, which
  // moves the distance by ~ε of the length only.
  const VB n = cross(dq, e), re = cross(r, e);
  const FB nn = dot(n, n);
  FB s = nn > 1e-14f * aa * ee ? clamp01(-dot(n, re) / nn) : FB{};
  FB t = (b * s + f) / ee;
  const auto lo = t < 0.0f;
  const auto hi = t > 1.0f;
  s = lo ? clamp01(-c * inv_aa) : hi ? clamp01((b - c) * inv_aa) : s;
  t = lo ? FB{} : hi ? FB{} + 1.0f : t;
  // a zero-length edge is its first corner
  s = ee > 0.0f ? s : clamp01(-c * inv_aa);
  t = ee > 0.0f ? t : FB{};
  const VB d{r.x + s * dq.x - t * e.x, r.y + s * dq.y - t * e.y, r.z + s * dq.z - t * e.z};
  return dot(d, d);
}

}  // namespace

template <int K>
[[gnu::always_inline]] inline unsigned MeshBvh::blockDistances(const Query<K>& q, int block,
                                                               float out[kLanes]) const {
  // float distances of the query to the block's triangles: the least of the
  // distances to the three edges and, where the triangle has a face, to the face where the
  // query's point (an endpoint, the crossing of the plane) projects inside it. Every
  // branch of the closest-point problem is one of these (see segmentTriangle), and each is
  // continuous where its region ends, so misjudging a region in float costs rounding only.
  const detail::BvhTriangleCorners& tc = tri_corner_[block];
  const detail::BvhTriangleBlock& tb = tri_block_[block];
  VB v[3], e[3];
  for (int k = 0; k < 3; ++k) v[k] = {loadB(tc.x[k]), loadB(tc.y[k]), loadB(tc.z[k])};
  for (int k = 0; k < 3; ++k) e[k] = sub(v[(k + 1) % 3], v[k]);
  const VB n{loadB(tb.nx), loadB(tb.ny), loadB(tb.nz)};
  const FB nd = loadB(tb.d);
  const auto has_face = loadB(tc.face) > 0.5f;
  // inside the prism over the face: behind the three edge planes
  const auto inside = [&](const VB& x) {
    auto in = has_face;
    for (int j = 0; j < 3; ++j) {
      const VB m{loadB(tb.mx[j]), loadB(tb.my[j]), loadB(tb.mz[j])};
      in = in & (dot(m, x) - loadB(tb.mo[j]) <= 0.0f);
    }
    return in;
  };
  FB best;
  if constexpr (K == 0) {
    const VB p{FB{} + q.m[0], FB{} + q.m[1], FB{} + q.m[2]};
    best = pointSegment2(p, v[0], e[0], dot(e[0], e[0]));
    for (int k = 1; k < 3; ++k) {
      const FB d2 = pointSegment2(p, v[k], e[k], dot(e[k], e[k]));
      best = d2 < best ? d2 : best;
    }
    const FB h = dot(n, p) - nd;
    best = inside(p) && h * h < best ? h * h : best;
  } else {
    static_assert(K == 1, "rectangles are screened by their planes only");
    const float dx = 2.0f * q.e[0][0], dy = 2.0f * q.e[0][1], dz = 2.0f * q.e[0][2];
    const VB a{FB{} + (q.m[0] - q.e[0][0]), FB{} + (q.m[1] - q.e[0][1]),
               FB{} + (q.m[2] - q.e[0][2])};
    const VB b{FB{} + (q.m[0] + q.e[0][0]), FB{} + (q.m[1] + q.e[0][1]),
               FB{} + (q.m[2] + q.e[0][2])};
    const VB d{FB{} + dx, FB{} + dy, FB{} + dz};
    const float aa = dx * dx + dy * dy + dz * dz;
    const float inv_aa = aa > 0.0f ? 1.0f / aa : 0.0f;
    best = segmentSegment2(a, d, aa, inv_aa, v[0], e[0]);
    for (int k = 1; k < 3; ++k) {
      const FB d2 = segmentSegment2(a, d, aa, inv_aa, v[k], e[k]);
      best = d2 < best ? d2 : best;
    }
    const FB ha = dot(n, a) - nd, hb = dot(n, b) - nd;
    best = inside(a) && ha * ha < best ? ha * ha : best;
    best = inside(b) && hb * hb < best ? hb * hb : best;
    // the segment through the plane, at its crossing point
    const FB f = ha / (ha - hb);
    const VB x{a.x + f * d.x, a.y + f * d.y, a.z + f * d.z};
    best = ((ha <= 0.0f) == (hb >= 0.0f)) & (ha != hb) & inside(x) ? FB{} : best;
  }
  // a NaN (never seen; a degenerate case missed) must not skip a triangle: 0 sends it to
  // the exact test (and the lanes returned, so that it bounds nothing from above)
  const auto number = best == best;
  best = number ? best : FB{};
  std::memcpy(out, &best, sizeof best);
  return ~lanes::maskBits(number) & kAllLanes;
}

template <int K>
void MeshBvh::exact(const Query<K>& q, int slot, Candidate& c, double limit2) const {
  const float* v = &tri_vertex_[9 * slot];
  TriangleD t;
  for (int k = 0; k < 3; ++k) t.p[k] = Vec3d(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
  t.degenerate = tri_degenerate_[slot] != 0;
  if constexpr (K > 0) {
    const detail::BvhTriangleBlock& b = tri_block_[slot / kLanes];
    const int l = slot % kLanes;
    t.n = Vec3d(b.nx[l], b.ny[l], b.nz[l]);
    for (int j = 0; j < 3; ++j) t.m[j] = Vec3d(b.mx[j][l], b.my[j][l], b.mz[j][l]);
  }
  c.triangle = tri_index_[slot];
  if constexpr (K == 0) {
    const TrianglePoint tp = closestOnTriangle(q.p, t);
    c.d2 = dist2(q.p, tp.q);
    c.on_query = q.p;
    c.on_mesh = tp.q;
    c.t = 0.0;
    std::copy(tp.w, tp.w + 3, c.w);
  } else {
    const CorePair cp =
        K == 1 ? segmentTriangle(q.p, q.q, t, limit2) : rectangleTriangle(q.rect, t, limit2);
    c.d2 = cp.d2;
    c.on_query = cp.on_query;
    c.on_mesh = cp.on_mesh;
    c.t = cp.s;
    std::copy(cp.w, cp.w + 3, c.w);
  }
}

// The branch and bound shared by the searches: the top's sphere only (PQP's point swept
// sphere), then the wide nodes, eight lanes' lower bounds at once; the nearest lane within the
// bound is taken next, the others wait on the stack, farthest deepest, and are skipped once
// the bound (which `block(b, near)` lowers as it finds nearer triangles) is below them. A
// leaf reached goes to `block` a block at a time: b its first slot, `near` the bits of its
// triangles whose planes' bound is within the bound (blocks with none are skipped).
template <int K, class Block>
void MeshBvh::traverse(const Query<K>& q, const float& bound, const Block& block) const {
  const auto leaf = [&](int begin, int count) {
    for (int b = begin; b < begin + count; b += kLanes) {
      const int lanes = (1 << std::min(count - (b - begin), kLanes)) - 1;
      const int near = trianglesNear(q, b / kLanes, bound) & lanes;
      if (near != 0) block(b, near);
    }
  };
  const float sx = q.m[0] - bounding_sphere_.p.x(), sy = q.m[1] - bounding_sphere_.p.y(),
              sz = q.m[2] - bounding_sphere_.p.z();
  const float reach = bound + bounding_sphere_.r + q.radius;
  if (sx * sx + sy * sy + sz * sz > reach * reach) return;
  struct Entry {
    int child, begin, count;
    float lower;
  };
  Entry stack[kStackSize];
  int top = 0;
  int wide = 0;
  for (;;) {
    while (wide >= 0) {
      const detail::BvhWideNode& n = wide_nodes_[wide];
      float lower[detail::kNodeLanes];
      int live = wideLowerBounds(q, n, bound, lower);
      wide = -1;
      if (live == 0) break;
      // the live lanes, nearest first (at most eight)
      int order[detail::kNodeLanes], m = 0;
      for (; live != 0; live &= live - 1) {
        const int k = __builtin_ctz(live);
        int i = m++;
        for (; i > 0 && lower[order[i - 1]] > lower[k]; --i) order[i] = order[i - 1];
        order[i] = k;
      }
      for (int i = m - 1; i >= 1; --i)
        stack[top++] = {n.child[order[i]], n.begin[order[i]], n.count[order[i]], lower[order[i]]};
      const int k = order[0];
      if (n.count[k] > 0)
        leaf(n.begin[k], n.count[k]);
      else
        wide = n.child[k];
    }
    // the next waiting lane still within the bound
    while (top > 0 && wide < 0) {
      const Entry& e = stack[--top];
      if (e.lower > bound) continue;
      if (e.count > 0)
        leaf(e.begin, e.count);
      else
        wide = e.child;
    }
    if (wide < 0) break;
  }
}

template <int K>
bool MeshBvh::search(const Query<K>& q, float max_distance, MeshContact& out, int hint) const {
  if (empty() || !(max_distance >= 0.0f)) return false;
  Candidate best;
  // the bound: the nearest triangle so far, or max_distance, plus the rounding slack
  float bound = max_distance + q.slack;
  Candidate c;
  int seeded = -1;  // the hint's slot, once considered: the leaves skip it
  const auto consider = [&](int slot) {
    // against a contact (distance 0) only a lower index can win, and only by touching too
    if (slot == seeded || (best.d2 == 0.0 && tri_index_[slot] > best.triangle)) return;
    exact(q, slot, c, best.d2);
    if (better(c, best) && within(c, max_distance)) {
      best = c;
      bound = static_cast<float>(std::sqrt(c.d2)) + q.slack;
    }
  };
  // the hint seeds the bound. Points and segments: the float distances of the hint's block
  // (eight triangles near one another), each short of the exact one by at most the screen's
  // allowance, bound the nearest from above with no exact test (the hint is often not the
  // nearest: hair moves millimetres a frame relative to the head). Rectangles, which have no
  // float screen: the hint's exact distance
  if (hint >= 0 && hint < triangleCount()) {
    if constexpr (K <= 1) {
      float d2[kLanes];
      const int block = tri_slot_[hint] / kLanes;
      const unsigned unknown = blockDistances(q, block, d2);
      float least = kInf;
      for (int k = 0; k < kLanes; ++k)
        if (tri_index_[kLanes * block + k] >= 0 && !(unknown >> k & 1u))
          least = std::min(least, d2[k]);
      bound = std::min(bound, std::sqrt(least) + q.screen + q.slack);
    } else {
      consider(tri_slot_[hint]);
      seeded = tri_slot_[hint];
    }
  }

  if constexpr (K <= 1) {
    // the float distances screen the triangles: one whose float distance is beyond the
    // bound by more than float's error cannot be the nearest, and the others wait, each
    // lowering the bound to its float distance plus that error, until the traversal is done
    // (or kWaiting wait): then they are computed exactly, nearest float distance first, while
    // one can still win. Taking them as they came, most exact distances were of triangles
    // that a nearer one, found later, beat.
    constexpr int kWaiting = 64;
    float wait_d2[kWaiting];
    int wait_slot[kWaiting];
    int waiting = 0;
    const auto settle = [&] {
      for (int i = 1; i < waiting; ++i) {
        const float d2 = wait_d2[i];
        const int slot = wait_slot[i];
        int j = i;
        for (; j > 0 && (wait_d2[j - 1] > d2 || (wait_d2[j - 1] == d2 && wait_slot[j - 1] > slot));
             --j)
          wait_d2[j] = wait_d2[j - 1], wait_slot[j] = wait_slot[j - 1];
        wait_d2[j] = d2, wait_slot[j] = slot;
      }
      for (int i = 0; i < waiting; ++i) {
        const float limit = bound + q.screen;
        if (!(wait_d2[i] <= limit * limit)) break;  // so are the rest
        consider(wait_slot[i]);
      }
      waiting = 0;
    };
    traverse(q, bound, [&](int b, int near) {
      float d2[kLanes];
      const unsigned unknown = blockDistances(q, b / kLanes, d2);
      for (; near != 0; near &= near - 1) {
        const int k = __builtin_ctz(near);
        const float limit = bound + q.screen;
        if (!(d2[k] <= limit * limit)) continue;
        if (waiting == kWaiting) settle();
        wait_d2[waiting] = d2[k], wait_slot[waiting] = b + k, ++waiting;
        if (!(unknown >> k & 1u)) bound = std::min(bound, std::sqrt(d2[k]) + q.screen + q.slack);
      }
    });
    settle();
  } else {
    traverse(q, bound, [&](int b, int near) {
      while (near != 0) {
        const int k = __builtin_ctz(near);
        const float before = bound;
        consider(b + k);
        near &= near - 1;
        // a nearer triangle: the rest of the block against the new bound
        if (bound < before && near != 0) near &= trianglesNear(q, b / kLanes, bound);
      }
    });
  }
  if (best.triangle < 0) return false;
  finish(best, out);
  return true;
}

// The same branch and bound with the float distances alone: the least of them less their
// error allowance bounds the exact distance from below. A triangle left unvisited is beyond
// the bound (a node's, or its planes', lower bound exceeds it, or its float distance exceeds
// the bound by more than the allowance), and the bound is never below the nearest float
// distance so far, so it is no nearer than the result.
template <int K>
bool MeshBvh::searchLower(const Query<K>& q, float max_distance, float& distance, int& triangle,
                          int hint) const {
  static_assert(K <= 1, "rectangles have no float screen");
  if (empty() || !(max_distance >= 0.0f)) return false;
  float best2 = std::numeric_limits<float>::infinity();
  int best_slot = -1;
  float bound = max_distance + q.slack;
  const auto take = [&](int slot, float d2) {
    if (!(d2 < best2)) return;
    const float d = std::sqrt(d2);
    if (!(d <= max_distance + q.screen)) return;
    best2 = d2;
    best_slot = slot;
    bound = std::min(bound, d + q.slack);
  };
  if (hint >= 0 && hint < triangleCount()) {
    const int slot = tri_slot_[hint];
    float d2[kLanes];
    blockDistances(q, slot / kLanes, d2);
    take(slot, d2[slot % kLanes]);
  }
  traverse(q, bound, [&](int b, int near) {
    float d2[kLanes];
    blockDistances(q, b / kLanes, d2);
    for (; near != 0; near &= near - 1) {
      const int k = __builtin_ctz(near);
      take(b + k, d2[k]);
    }
  });
  if (best_slot < 0) return false;
  distance = std::max(std::sqrt(best2) - q.screen, 0.0f);
  triangle = tri_index_[best_slot];
  return true;
}

template <int K>
bool MeshBvh::bruteForce(const Query<K>& q, float max_distance, MeshContact& out) const {
  if (empty() || !(max_distance >= 0.0f)) return false;
  Candidate best, c;
  for (int t = 0; t < triangleCount(); ++t) {
    exact(q, tri_slot_[t], c, best.d2);
    if (better(c, best) && within(c, max_distance)) best = c;
  }
  if (best.triangle < 0) return false;
  finish(best, out);
  return true;
}

void MeshBvh::finish(const Candidate& c, MeshContact& out) const {
  const int t = c.triangle;
  const Feature f = featureOf(c.w);
  Vec3 n;
  if (f == kFace)
    n = face_normal_[t];
  else if (f <= kEdge2)
    n = edge_normal_[tri_edge_[t][f - kEdge0]];
  else
    n = vertex_normal_[tri_vertex_id_[t][f - kVertex0]];
  out.distance = static_cast<float>(std::sqrt(c.d2));
  out.on_query = c.on_query.cast<float>();
  out.on_mesh = c.on_mesh.cast<float>();
  out.normal = n;
  out.t = static_cast<float>(c.t);
  out.triangle = t;
  out.inside = out.distance > 0.0f && (c.on_query - c.on_mesh).dot(n.cast<double>()) < 0.0;
}

namespace {

template <typename Q>
void pointQuery(Q& q, const Vec3& p) {
  for (int i = 0; i < 3; ++i) q.m[i] = p[i];
  q.radius = 0.0f;
  q.p = p.cast<double>();
}

template <typename Q>
void segmentQuery(Q& q, const Vec3& a, const Vec3& b) {
  const Vec3 m = 0.5f * (a + b);
  const Vec3 e = 0.5f * (b - a);
  for (int i = 0; i < 3; ++i) {
    q.m[i] = m[i];
    q.e[0][i] = e[i];
  }
  q.radius = e.norm() * (1.0f + 1e-6f);
  q.p = a.cast<double>();
  q.q = b.cast<double>();
}

template <typename Q>
void rectangleQuery(Q& q, const RectSSV& rect) {
  const detail::RectD r = detail::toRectD(rect);
  q.rect = r;
  const Vec3 c = r.c.cast<float>();
  const Vec3 eu = (r.hu * r.u).cast<float>();
  const Vec3 ev = (r.hv * r.v).cast<float>();
  for (int i = 0; i < 3; ++i) {
    q.m[i] = c[i];
    q.e[0][i] = eu[i];
    q.e[1][i] = ev[i];
  }
  q.radius = static_cast<float>(std::hypot(r.hu, r.hv)) * (1.0f + 1e-6f);
}

}  // namespace

bool MeshBvh::closestToPoint(const Vec3& p, float max_distance, MeshContact& out, int hint) const {
  Query<0> q;
  pointQuery(q, p);
  setSlack(q, scale_);
  return search(q, max_distance, out, hint);
}

bool MeshBvh::closestToSegment(const Vec3& a, const Vec3& b, float max_distance, MeshContact& out,
                               int hint) const {
  Query<1> q;
  segmentQuery(q, a, b);
  setSlack(q, scale_);
  return search(q, max_distance, out, hint);
}

bool MeshBvh::segmentClearance(const Vec3& a, const Vec3& b, float max_distance, float& distance,
                               int& triangle, int hint) const {
  Query<1> q;
  segmentQuery(q, a, b);
  setSlack(q, scale_);
  return searchLower(q, max_distance, distance, triangle, hint);
}

bool MeshBvh::closestToRectangle(const RectSSV& rect, float max_distance, MeshContact& out,
                                 int hint) const {
  Query<2> q;
  rectangleQuery(q, rect);
  setSlack(q, scale_);
  return search(q, max_distance, out, hint);
}

bool MeshBvh::closestToPointBruteForce(const Vec3& p, float max_distance, MeshContact& out) const {
  Query<0> q;
  pointQuery(q, p);
  return bruteForce(q, max_distance, out);
}

bool MeshBvh::closestToSegmentBruteForce(const Vec3& a, const Vec3& b, float max_distance,
                                         MeshContact& out) const {
  Query<1> q;
  segmentQuery(q, a, b);
  return bruteForce(q, max_distance, out);
}

bool MeshBvh::closestToRectangleBruteForce(const RectSSV& rect, float max_distance,
                                           MeshContact& out) const {
  Query<2> q;
  rectangleQuery(q, rect);
  return bruteForce(q, max_distance, out);
}

float MeshBvh::signedDistanceBruteForce(const Vec3& p) const {
  MeshContact c;
  if (!closestToPointBruteForce(p, kInf, c)) return kInf;
  return c.inside ? -c.distance : c.distance;
}

// ---------------------------------------------------------------------------------------
// build

bool MeshBvh::empty() const {
  return tri_slot_.empty();
}
int MeshBvh::triangleCount() const {
  return static_cast<int>(tri_slot_.size());
}
int MeshBvh::nodeCount() const {
  return node_count_;
}
const PointSSV& MeshBvh::boundingSphere() const {
  return bounding_sphere_;
}

void MeshBvh::build(const TriangleMesh& mesh, int leaf_triangles) {
  *this = MeshBvh{};
  const int ntri = mesh.triangleCount();
  const int nvert = mesh.vertexCount();
  if (ntri == 0) return;
  leaf_triangles = std::max(leaf_triangles, 1);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= nvert)
        throw std::invalid_argument("MeshBvh::build: a triangle's vertex index is out of range");

  // weld vertices at the same position (an OBJ's seams split them), so that the edges and
  // corners of neighbouring triangles are shared and get one pseudo-normal
  std::vector<int> weld(nvert);
  {
    std::vector<int> byPos(nvert);
    std::iota(byPos.begin(), byPos.end(), 0);
    const auto less = [&](int a, int b) {
      const Vec3& pa = mesh.positions[a];
      const Vec3& pb = mesh.positions[b];
      if (pa.x() != pb.x()) return pa.x() < pb.x();
      if (pa.y() != pb.y()) return pa.y() < pb.y();
      if (pa.z() != pb.z()) return pa.z() < pb.z();
      return a < b;
    };
    std::sort(byPos.begin(), byPos.end(), less);
    int id = -1;
    for (std::size_t i = 0; i < byPos.size(); ++i) {
      if (i == 0 || mesh.positions[byPos[i]] != mesh.positions[byPos[i - 1]]) ++id;
      weld[byPos[i]] = id;
    }
    vertex_normal_.assign(static_cast<std::size_t>(id + 1), Vec3::Zero());
  }

  // triangles in double: face normals, degeneracy
  std::vector<TriangleD> tris(ntri);
  std::vector<Vec3d> face(ntri);
  face_normal_.resize(ntri);
  tri_vertex_id_.resize(ntri);
  for (int t = 0; t < ntri; ++t) {
    TriangleD& td = tris[t];
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[t][k];
      td.p[k] = mesh.positions[v].cast<double>();
      tri_vertex_id_[t][k] = weld[v];
    }
    const Vec3d ab = td.p[1] - td.p[0], ac = td.p[2] - td.p[0];
    const Vec3d n = ab.cross(ac);
    td.degenerate = !(n.squaredNorm() > kDegenerateSin2 * ab.squaredNorm() * ac.squaredNorm());
    face[t] = td.degenerate ? Vec3d::Zero() : Vec3d(n.normalized());
    face_normal_[t] = td.degenerate ? Vec3(0, 0, 1) : face[t].cast<float>();
  }

  // edges: shared by welded corner ids; the pseudo-normal of an edge is the mean of its
  // faces' normals (each face's angle at an edge is π, so angle weighting is plain summing);
  // a boundary edge has its one face's normal
  {
    std::unordered_map<std::uint64_t, int> edge_id;
    edge_id.reserve(static_cast<std::size_t>(3 * ntri));
    std::vector<Vec3d> sum;
    std::vector<int> first_face;
    tri_edge_.resize(ntri);
    for (int t = 0; t < ntri; ++t)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t a = static_cast<std::uint32_t>(tri_vertex_id_[t][k]);
        const std::uint32_t b = static_cast<std::uint32_t>(tri_vertex_id_[t][(k + 1) % 3]);
        const std::uint64_t key =
            (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
        const auto [it, fresh] = edge_id.emplace(key, static_cast<int>(sum.size()));
        if (fresh) {
          sum.push_back(Vec3d::Zero());
          first_face.push_back(t);
        }
        tri_edge_[t][k] = it->second;
        sum[it->second] += face[t];
      }
    edge_normal_.resize(sum.size());
    for (std::size_t e = 0; e < sum.size(); ++e) {
      // folded or all-degenerate faces: the first face's normal, which is unit
      const Vec3d fallback = face_normal_[first_face[e]].cast<double>();
      edge_normal_[e] = unitOr(sum[e], fallback).cast<float>();
    }
  }

  // corners: the angle-weighted mean of the faces' normals around each (welded) vertex
  {
    std::vector<Vec3d> sum(vertex_normal_.size(), Vec3d::Zero());
    std::vector<int> first_face(vertex_normal_.size(), -1);
    for (int t = 0; t < ntri; ++t) {
      const TriangleD& td = tris[t];
      for (int k = 0; k < 3; ++k) {
        const int v = tri_vertex_id_[t][k];
        if (first_face[v] < 0) first_face[v] = t;
        if (td.degenerate) continue;
        const Vec3d e1 = td.p[(k + 1) % 3] - td.p[k];
        const Vec3d e2 = td.p[(k + 2) % 3] - td.p[k];
        const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
        sum[v] += angle * face[t];
      }
    }
    for (std::size_t v = 0; v < sum.size(); ++v) {
      const Vec3d fallback = first_face[v] >= 0 ? Vec3d(face_normal_[first_face[v]].cast<double>())
                                                : Vec3d(Vec3d::UnitZ());
      vertex_normal_[v] = unitOr(sum[v], fallback).cast<float>();
    }
  }

  // the hierarchy, top down
  std::vector<Vec3d> centroid(ntri);
  for (int t = 0; t < ntri; ++t) {
    const TriangleD& td = tris[t];
    centroid[t] = (td.p[0] + td.p[1] + td.p[2]) / 3.0;
  }
  std::vector<int> order(ntri);
  std::iota(order.begin(), order.end(), 0);
  std::vector<detail::BvhVolume> nodes(1);
  nodes.reserve(2 * static_cast<std::size_t>(ntri));
  buildNode(nodes, 0, 0, ntri, leaf_triangles, order, centroid, mesh);
  node_count_ = static_cast<int>(nodes.size());
  const detail::BvhVolume& root = nodes[0];
  bounding_sphere_ = {Vec3(root.c[0], root.c[1], root.c[2]), root.s};
  // triangles in leaf order ("slots"), each leaf from a multiple of kLanes on, so that its
  // triangles' bounds are whole blocks; the pad slots hold no triangle (index −1)
  int nslot = 0;
  for (const detail::BvhVolume& v : nodes)
    if (v.count > 0) nslot += (v.count + kLanes - 1) / kLanes * kLanes;
  tri_index_.assign(nslot, -1);
  tri_vertex_.assign(9 * static_cast<std::size_t>(nslot), 0.0f);
  tri_degenerate_.assign(nslot, 0);
  tri_block_.assign(nslot / kLanes, detail::BvhTriangleBlock{});
  tri_corner_.assign(nslot / kLanes, detail::BvhTriangleCorners{});
  tri_slot_.resize(ntri);
  int base = 0;
  for (detail::BvhVolume& v : nodes) {
    if (v.count == 0) continue;
    for (int i = 0; i < v.count; ++i) {
      const int s = base + i;
      const int t = order[v.begin + i];
      const TriangleD& td = tris[t];
      tri_index_[s] = t;
      tri_slot_[t] = s;
      tri_degenerate_[s] = td.degenerate ? 1 : 0;
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j) tri_vertex_[9 * s + 3 * k + j] = static_cast<float>(td.p[k][j]);
      fitTriangleBound(td, face_normal_[t], tri_block_[s / kLanes], s % kLanes);
      detail::BvhTriangleCorners& corners = tri_corner_[s / kLanes];
      for (int k = 0; k < 3; ++k) {
        corners.x[k][s % kLanes] = tri_vertex_[9 * s + 3 * k];
        corners.y[k][s % kLanes] = tri_vertex_[9 * s + 3 * k + 1];
        corners.z[k][s % kLanes] = tri_vertex_[9 * s + 3 * k + 2];
      }
      corners.face[s % kLanes] = td.degenerate ? 0.0f : 1.0f;
    }
    v.begin = base;
    base += (v.count + kLanes - 1) / kLanes * kLanes;
  }
  // the wide nodes; each level of them leaves at most seven entries on the search's stack
  int depth = 0;
  collapse(nodes, 0, 1, depth);
  if ((detail::kNodeLanes - 1) * depth + 1 > kStackSize)
    throw std::length_error("MeshBvh::build: hierarchy too deep");
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k)
      scale_ = std::max(scale_, mesh.positions[t[k]].cwiseAbs().maxCoeff());
}

// Fits node `node` to triangles order[begin, end) and splits it (at the median of the
// centroids along their longest spread) until a node holds at most leaf_triangles. Returns
// the depth of the subtree.
int MeshBvh::buildNode(std::vector<detail::BvhVolume>& nodes, int node, int begin, int end,
                       int leaf_triangles, std::vector<int>& order,
                       const std::vector<Vec3d>& centroid, const TriangleMesh& mesh) {
  // volumes from the triangles' corners
  std::vector<Vec3d> pts;
  pts.reserve(3 * static_cast<std::size_t>(end - begin));
  for (int i = begin; i < end; ++i) {
    const auto& t = mesh.triangles[order[i]];
    for (int k = 0; k < 3; ++k) pts.push_back(mesh.positions[t[k]].cast<double>());
  }
  fitRss(pts, nodes[node]);
  fitSphere(pts, nodes[node]);
  if (end - begin <= leaf_triangles) {
    nodes[node].begin = begin;
    nodes[node].count = end - begin;
    return 1;
  }
  // the axis of the centroids' longest spread, split at their median
  Vec3d lo = centroid[order[begin]], hi = lo;
  for (int i = begin; i < end; ++i) {
    lo = lo.cwiseMin(centroid[order[i]]);
    hi = hi.cwiseMax(centroid[order[i]]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  // the median, rounded to a whole number of full leaves on the near side, so that leaves
  // are full (4608 triangles: 1152 leaves of 4, not 1536 of 3) and the depth stays
  // ⌈log2(leaves)⌉ + 1
  const int leaves = (end - begin + leaf_triangles - 1) / leaf_triangles;
  const int mid = begin + (leaves + 1) / 2 * leaf_triangles;
  std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                   [&](int a, int b) {
                     const double ca = centroid[a][axis];
                     const double cb = centroid[b][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  // children side by side
  const int child = static_cast<int>(nodes.size());
  nodes[node].begin = child;
  nodes[node].count = 0;
  nodes.resize(nodes.size() + 2);
  const int d0 = buildNode(nodes, child, begin, mid, leaf_triangles, order, centroid, mesh);
  const int d1 = buildNode(nodes, child + 1, mid, end, leaf_triangles, order, centroid, mesh);
  return 1 + std::max(d0, d1);
}

// The wide node of binary node `node`: its descendants as many levels down as fit eight
// lanes (a leaf stays a lane; the top node itself when it is a leaf), each lane pointing at
// its own wide node in turn. Returns the wide node's index; max_depth gets the deepest level
// of wide nodes.
int MeshBvh::collapse(const std::vector<detail::BvhVolume>& nodes, int node, int depth,
                      int& max_depth) {
  max_depth = std::max(max_depth, depth);
  // the node's descendants as far down as fit the lanes, level by level (a leaf stays)
  constexpr int W = detail::kNodeLanes;
  std::vector<int> lanes{node}, next;
  if (nodes[node].count == 0) lanes = {nodes[node].begin, nodes[node].begin + 1};
  for (;;) {
    next.clear();
    for (const int k : lanes) {
      if (nodes[k].count > 0) {
        next.push_back(k);
      } else {
        next.push_back(nodes[k].begin);
        next.push_back(nodes[k].begin + 1);
      }
    }
    if (next.size() == lanes.size() || next.size() > static_cast<std::size_t>(W)) break;
    lanes.swap(next);
  }
  const int nlanes = static_cast<int>(lanes.size());
  const int wide = static_cast<int>(wide_nodes_.size());
  wide_nodes_.emplace_back();
  detail::BvhWideNode q{};
  q.live = (1 << nlanes) - 1;
  for (int k = 0; k < W; ++k) {
    q.child[k] = -1;
    q.begin[k] = 0;
    q.count[k] = 0;
  }
  for (int k = 0; k < nlanes; ++k) {
    const detail::BvhVolume& v = nodes[lanes[k]];
    q.cx[k] = v.c[0];
    q.cy[k] = v.c[1];
    q.cz[k] = v.c[2];
    q.s[k] = v.s;
    q.ux[k] = v.u[0];
    q.uy[k] = v.u[1];
    q.uz[k] = v.u[2];
    q.hu[k] = v.hu;
    q.vx[k] = v.v[0];
    q.vy[k] = v.v[1];
    q.vz[k] = v.v[2];
    q.hv[k] = v.hv;
    q.r[k] = v.r;
    if (v.count > 0) {
      q.begin[k] = v.begin;
      q.count[k] = v.count;
    } else {
      q.child[k] = collapse(nodes, lanes[k], depth + 1, max_depth);
    }
  }
  wide_nodes_[wide] = q;
  return wide;
}

}  // namespace hairlod::collide
