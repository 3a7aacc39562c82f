#pragma once
// Swept-sphere volumes (SSVs) with exact core distances, after PQP (Larsen, Gottschalk,
// Lin, Manocha, "Fast proximity queries with swept sphere volumes", 2000), the bounding
// and collision volumes of Ward et al. 2003: a point, a segment or a rectangle (the
// core) swept by a sphere of radius r.
//
// The distance between two SSVs is the distance between their cores minus both radii; a
// negative value is a penetration depth along the cores' closest-point direction. So every
// query here is a core query: the minimum of |A(α) − B(β)| over the cores' parameters,
// a convex function on a box of parameters, solved exactly (no sampling, no iteration).
//
// Precision. The API is float; every query converts to double first. Differences of two
// floats are exact in double, so the only rounding is in the dot products (relative 1e-16),
// and the one ill-conditioned step, nearly parallel segments, is resolved where its error
// (about 3e-8 · segment length) is below the float rounding of the inputs themselves.
//
// Normals. `normal` is the unit vector from core a towards core b, (on_b − on_a)/distance.
// When the cores touch or cross (distance within 1e-10 of the coordinates' magnitude, where
// on_b − on_a is rounding noise) it is a fallback, still unit and deterministic:
//  - a point or segment against a rectangle, or two rectangles: the normal u × v of the
//    (first) rectangle, the separating direction of a strip's face;
//  - two segments: d_a × d_b (the normal of the plane they span), or when they are parallel
//    or points, a fixed perpendicular to the longer one ((0, 0, 1) for two points);
//  - a point on a segment: a fixed perpendicular to the segment ((0, 0, 1) for a point);
// and it is turned, where that is defined, to point from a's centre towards b's centre, so
// that swapping a and b negates it. Only for separated cores is normal(b, a) = −normal(a, b)
// guaranteed.
//
// Cost. No allocation anywhere. The point and segment queries are inline (the hair–hair
// grid calls them per segment pair); the rectangle ones are out of line: a segment against
// a rectangle is one crossing test plus six point/segment queries, two rectangles are eight
// crossing tests plus 24 queries.

#include <algorithm>

#include "core/types.h"

namespace hairlod::collide {

/// A sphere of radius r at p.
struct PointSSV {
  Vec3 p;
  float r;
};

/// The segment a–b swept by a sphere of radius r: a capsule. a = b is a sphere.
struct LineSSV {
  Vec3 a, b;
  float r;
};

/// The rectangle {c + x·u + y·v : |x| ≤ hu, |y| ≤ hv} swept by a sphere of radius r (PQP's
/// rectangle swept sphere; a strip segment). u and v are orthonormal (to float rounding; they
/// are re-orthonormalised in double), hu, hv ≥ 0: hu = 0 or hv = 0 is a segment, both a point.
struct RectSSV {
  Vec3 c;
  Vec3 u, v;
  float hu, hv;
  float r;
};

/// The closest points of two cores a and b. distance = |on_b − on_a| ≥ 0, on_a on core a,
/// on_b on core b, normal the unit direction from a to b (see the header comment for the
/// fallback when the cores touch or cross).
struct CoreDistance {
  float distance;
  Vec3 on_a, on_b;
  Vec3 normal;
};

namespace detail {

// Closest points in double, before the normal is chosen.
struct ClosestPair {
  Vec3d on_a, on_b;
};

// A rectangle in double with an exactly orthonormal frame (n = u × v).
struct RectD {
  Vec3d c, u, v, n;
  double hu, hv;
};

// Squared lengths at or below this (lengths ≤ 1e-15) are points: we divide only by larger.
inline constexpr double kPointLength2 = 1e-30;
// Segments with sin²(angle) = (ae − b²)/(ae) ≤ kParallel are treated as parallel. Above it
// the line–line solution has relative error ≲ 1e-16/sin² and moves the distance by about
// 1e-16/sin · |r|; below it taking s = 0 moves it by at most sin · |d1| ≈ 3e-8 · |d1|.
inline constexpr double kParallel = 1e-15;
// Closest points nearer than this fraction of their coordinates' magnitude are touching:
// their difference is rounding noise and gives no direction.
inline constexpr double kTouchRelative = 1e-10;

inline double clamp01(double x) {
  return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}

// A fixed unit vector perpendicular to d: d × (the axis d has least of); +z if d is a point.
inline Vec3d anyPerpendicular(const Vec3d& d) {
  if (d.squaredNorm() <= kPointLength2) return Vec3d::UnitZ();
  const Vec3d m = d.cwiseAbs();
  const Vec3d axis = m.x() <= m.y() && m.x() <= m.z()
                         ? Vec3d::UnitX()
                         : (m.y() <= m.z() ? Vec3d::UnitY() : Vec3d::UnitZ());
  return d.cross(axis).normalized();
}

// The result from closest points, with `fallback` (unit) turned towards `a_to_b` used as the
// normal when the points touch.
inline CoreDistance finish(const ClosestPair& cp, const Vec3d& fallback, const Vec3d& a_to_b) {
  const Vec3d diff = cp.on_b - cp.on_a;
  const double dist = diff.norm();
  const double noise =
      kTouchRelative * std::max(cp.on_a.cwiseAbs().maxCoeff(), cp.on_b.cwiseAbs().maxCoeff());
  Vec3d n;
  if (dist > noise) {
    n = diff / dist;
  } else {
    n = fallback.dot(a_to_b) < 0.0 ? Vec3d(-fallback) : fallback;
  }
  return {static_cast<float>(dist), cp.on_a.cast<float>(), cp.on_b.cast<float>(), n.cast<float>()};
}

// The point of segment a + t·d, t ∈ [0, 1], closest to p. |p − a − t·d|² is a convex
// parabola in t with its minimum at (p − a)·d / d·d; clamping it to [0, 1] is exact because
// a parabola increases away from its vertex.
inline Vec3d closestOnSegment(const Vec3d& p, const Vec3d& a, const Vec3d& d) {
  const double dd = d.squaredNorm();
  if (dd <= kPointLength2) return a;
  return a + clamp01((p - a).dot(d) / dd) * d;
}

// Closest points of segments p1–q1 and p2–q2 (Ericson, Real-Time Collision Detection,
// §5.1.9). f(s, t) = |r + s·d1 − t·d2|², r = p1 − p2, is a convex quadratic on [0, 1]².
inline ClosestPair segmentSegment(const Vec3d& p1, const Vec3d& q1, const Vec3d& p2,
                                  const Vec3d& q2) {
  const Vec3d d1 = q1 - p1;
  const Vec3d d2 = q2 - p2;
  const Vec3d r = p1 - p2;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  double s = 0.0;
  double t = 0.0;
  if (a <= kPointLength2 && e <= kPointLength2) {
    // two points
  } else if (a <= kPointLength2) {
    // a point against a segment: the clamped parabola vertex
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= kPointLength2) {
      s = clamp01(-c / a);
    } else {
      // s0: the lines' closest parameter on line 1, clamped (any s0 for parallel lines,
      // where f depends only on s·d1 − t·d2 along their common direction).
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > kParallel * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
      // t1 = argmin_t f(s0, t) over all t. (s0, t1) minimises f over the strip [0, 1] × R:
      // ∂f/∂t = 0 there, and along the valley t(s) the reduced convex function has its
      // minimum at the unclamped s, so ∂f/∂s has the sign that keeps s at the clamped end
      // (KKT). If t1 ∈ [0, 1] it is therefore the minimum over the square.
      t = (b * s + f) / e;
      // Otherwise g(t) = min over s ∈ [0, 1] of f is convex with its minimum at t1 outside
      // [0, 1], so on [0, 1] it is least at the nearer end: clamp t and minimise s there.
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  return {p1 + s * d1, p2 + t * d2};
}

// The rectangle in double, u normalised and v made orthogonal to it (Gram–Schmidt), so that
// in-plane coordinates are plain projections.
inline RectD toRectD(const RectSSV& rect) {
  RectD out;
  out.c = rect.c.cast<double>();
  out.u = rect.u.cast<double>().normalized();
  const Vec3d v = rect.v.cast<double>();
  out.v = (v - v.dot(out.u) * out.u).normalized();
  out.n = out.u.cross(out.v);
  out.hu = std::max(0.0, static_cast<double>(rect.hu));
  out.hv = std::max(0.0, static_cast<double>(rect.hv));
  return out;
}

// The point of the rectangle closest to p. In the frame (u, v, n) the squared distance is
// (x − wu)² + (y − wv)² + wn², separable in x and y, so clamping each in-plane coordinate of
// w = p − c to its extent is exact.
inline ClosestPair pointRectangle(const Vec3d& p, const RectD& rect) {
  const Vec3d w = p - rect.c;
  const double x = std::clamp(w.dot(rect.u), -rect.hu, rect.hu);
  const double y = std::clamp(w.dot(rect.v), -rect.hv, rect.hv);
  return {p, rect.c + x * rect.u + y * rect.v};
}

ClosestPair segmentRectangle(const Vec3d& p, const Vec3d& q, const RectD& rect);
ClosestPair rectangleRectangle(const RectD& a, const RectD& b);

}  // namespace detail

/// Closest points of point p and segment a–b (a = b allowed).
inline CoreDistance pointSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3d pd = p.cast<double>();
  const Vec3d ad = a.cast<double>();
  const Vec3d d = b.cast<double>() - ad;
  const detail::ClosestPair cp{pd, detail::closestOnSegment(pd, ad, d)};
  return detail::finish(cp, detail::anyPerpendicular(d), ad + 0.5 * d - pd);
}

/// Closest points of segments a0–a1 and b0–b1: exact for crossing, parallel, collinear and
/// zero-length segments.
inline CoreDistance segmentSegment(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1) {
  const Vec3d p1 = a0.cast<double>();
  const Vec3d q1 = a1.cast<double>();
  const Vec3d p2 = b0.cast<double>();
  const Vec3d q2 = b1.cast<double>();
  const detail::ClosestPair cp = detail::segmentSegment(p1, q1, p2, q2);
  // fallback: the normal of the plane the segments span, else perpendicular to the longer
  const Vec3d d1 = q1 - p1;
  const Vec3d d2 = q2 - p2;
  const Vec3d m = d1.cross(d2);
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const Vec3d fallback = m.squaredNorm() > detail::kParallel * a * e && m.squaredNorm() > 0.0
                             ? Vec3d(m.normalized())
                             : detail::anyPerpendicular(a >= e ? d1 : d2);
  return detail::finish(cp, fallback, 0.5 * ((p2 + q2) - (p1 + q1)));
}

/// Closest points of point p and the core of `rect` (rect.r is not used).
inline CoreDistance pointRectangle(const Vec3& p, const RectSSV& rect) {
  const detail::RectD r = detail::toRectD(rect);
  const Vec3d pd = p.cast<double>();
  return detail::finish(detail::pointRectangle(pd, r), r.n, r.c - pd);
}

/// Closest points of segment a0–a1 and the core of `rect` (rect.r is not used).
CoreDistance segmentRectangle(const Vec3& a0, const Vec3& a1, const RectSSV& rect);
/// The same for the core in double (detail::toRectD of the rectangle, built once).
CoreDistance segmentRectangleCore(const Vec3& a0, const Vec3& a1, const detail::RectD& rect);

/// Closest points of the cores of two rectangles (their radii are not used).
CoreDistance rectangleRectangle(const RectSSV& a, const RectSSV& b);
/// The same for the cores in double (detail::toRectD of each, built once).
CoreDistance rectangleRectangleCores(const detail::RectD& a, const detail::RectD& b);

/// SSV distances: core distance − r_a − r_b; negative is a penetration depth.
inline float distance(const PointSSV& a, const PointSSV& b) {
  return static_cast<float>((b.p.cast<double>() - a.p.cast<double>()).norm()) - a.r - b.r;
}
inline float distance(const PointSSV& a, const LineSSV& b) {
  return pointSegment(a.p, b.a, b.b).distance - a.r - b.r;
}
inline float distance(const LineSSV& a, const PointSSV& b) {
  return distance(b, a);
}
inline float distance(const LineSSV& a, const LineSSV& b) {
  return segmentSegment(a.a, a.b, b.a, b.b).distance - a.r - b.r;
}
inline float distance(const PointSSV& a, const RectSSV& b) {
  return pointRectangle(a.p, b).distance - a.r - b.r;
}
inline float distance(const RectSSV& a, const PointSSV& b) {
  return distance(b, a);
}
inline float distance(const LineSSV& a, const RectSSV& b) {
  return segmentRectangle(a.a, a.b, b).distance - a.r - b.r;
}
inline float distance(const RectSSV& a, const LineSSV& b) {
  return distance(b, a);
}
inline float distance(const RectSSV& a, const RectSSV& b) {
  return rectangleRectangle(a, b).distance - a.r - b.r;
}

}  // namespace hairlod::collide
