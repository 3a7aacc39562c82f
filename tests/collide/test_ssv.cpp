// Swept-sphere volumes and their exact core distances (src/collide/ssv.*): against dense
// sampling of both cores, against FCL as an independent oracle, and for the invariants
// (symmetry, closest points on the cores, normals, rigid-motion invariance).
//
// Every generator mixes generic random cases with forced special ones: parallel, collinear,
// coplanar, zero-length segments, rectangles with hu = 0 and/or hv = 0, touching and
// crossing cores. Coordinates are in [−1, 1], so absolute tolerances are relative ones.

#include "collide/random.h"
#include "collide/ssv.h"
#include "sanitizer.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace hairlod::collide {
namespace {

constexpr int kCases = 10000;

// every eighth case under the sanitizer (tests/sanitizer.h); all 10,000 in Release
constexpr int kSampleStride = test::kSanitizerDivisor;

// ---------------------------------------------------------------------------------------
// random cases

class Gen : public test::Random {
 public:
  using Random::Random;

  Vec3 point() { return {uni(-1, 1), uni(-1, 1), uni(-1, 1)}; }
  float radius() { return uni(0.0f, 0.1f); }

  PointSSV pointSsv() { return {point(), radius()}; }
  LineSSV line() {
    const Vec3 a = point();
    const float len = chance(0.05f) ? 0.0f : uni(0.0f, 1.2f);
    return {a, a + len * dir(), radius()};
  }
  RectSSV rect() {
    RectSSV r;
    r.c = point();
    r.u = dir();
    r.v = perp(r.u);
    r.hu = chance(0.1f) ? 0.0f : uni(0.0f, 0.6f);
    r.hv = chance(0.1f) ? 0.0f : uni(0.0f, 0.6f);
    r.r = radius();
    return r;
  }
  // A point of the rectangle, at in-plane coordinates (x, y) ∈ [−1, 1]² of its extents.
  Vec3 onRect(const RectSSV& r) { return r.c + uni(-1, 1) * r.hu * r.u + uni(-1, 1) * r.hv * r.v; }
  Vec3 onLine(const LineSSV& l) { return l.a + uni(0, 1) * (l.b - l.a); }
};

using PointLine = std::pair<PointSSV, LineSSV>;
using LineLine = std::pair<LineSSV, LineSSV>;
using PointRect = std::pair<PointSSV, RectSSV>;
using LineRect = std::pair<LineSSV, RectSSV>;
using RectRect = std::pair<RectSSV, RectSSV>;

std::vector<PointLine> pointLineCases(unsigned seed, int n = kCases) {
  Gen g(seed);
  std::vector<PointLine> out;
  for (int i = 0; i < n; ++i) {
    PointSSV p = g.pointSsv();
    LineSSV l = g.line();
    switch (i % 8) {
      case 4:  // on the segment
        p.p = g.onLine(l);
        break;
      case 5:  // on the segment's line, beyond an end
        p.p = l.a + g.uni(-1.0f, 2.0f) * (l.b - l.a);
        break;
      case 6:  // a zero-length segment
        l.b = l.a;
        break;
      case 7:  // at an endpoint
        p.p = g.chance(0.5f) ? l.a : l.b;
        break;
      default:
        break;
    }
    out.push_back({p, l});
  }
  return out;
}

std::vector<LineLine> lineLineCases(unsigned seed, int n = kCases) {
  Gen g(seed);
  std::vector<LineLine> out;
  for (int i = 0; i < n; ++i) {
    LineSSV a = g.line();
    LineSSV b = g.line();
    const Vec3 d = a.b - a.a;
    switch (i % 12) {
      case 4:  // parallel or anti-parallel
        b.b = b.a + g.uni(-1.5f, 1.5f) * d;
        break;
      case 5:  // collinear: the same line, overlapping or not
        b.a = a.a + g.uni(-1.0f, 2.0f) * d;
        b.b = b.a + g.uni(-1.5f, 1.5f) * d;
        break;
      case 6:  // zero-length, one or both
        if (g.chance(0.5f)) a.b = a.a;
        if (g.chance(0.7f)) b.b = b.a;
        break;
      case 7:  // touching: b starts on a
        b.a = g.onLine(a);
        break;
      case 8: {  // crossing: b passes through a point of a
        const Vec3 x = g.onLine(a);
        const Vec3 w = g.dir();
        b.a = x - g.uni(0.0f, 0.6f) * w;
        b.b = x + g.uni(0.0f, 0.6f) * w;
        break;
      }
      case 9:  // nearly parallel, near each other
        b.a = a.a + 0.01f * g.point();
        b.b = b.a + g.uni(-1.5f, 1.5f) * d + 1e-5f * g.point();
        break;
      case 10:  // identical
        b.a = a.a;
        b.b = a.b;
        break;
      default:
        break;
    }
    out.push_back({a, b});
  }
  return out;
}

std::vector<PointRect> pointRectCases(unsigned seed, int n = kCases) {
  Gen g(seed);
  std::vector<PointRect> out;
  for (int i = 0; i < n; ++i) {
    PointSSV p = g.pointSsv();
    RectSSV r = g.rect();
    switch (i % 8) {
      case 4:  // in the plane, inside or outside
        p.p = r.c + g.uni(-1.5f, 1.5f) * r.u + g.uni(-1.5f, 1.5f) * r.v;
        break;
      case 5:  // on the rectangle
        p.p = g.onRect(r);
        break;
      case 6:  // above the rectangle
        p.p = g.onRect(r) + g.uni(-0.5f, 0.5f) * r.u.cross(r.v);
        break;
      case 7:  // a point or a segment rectangle
        r.hu = 0.0f;
        if (g.chance(0.5f)) r.hv = 0.0f;
        break;
      default:
        break;
    }
    out.push_back({p, r});
  }
  return out;
}

std::vector<LineRect> lineRectCases(unsigned seed, int n = kCases) {
  Gen g(seed);
  std::vector<LineRect> out;
  for (int i = 0; i < n; ++i) {
    LineSSV l = g.line();
    RectSSV r = g.rect();
    const Vec3 nrm = r.u.cross(r.v);
    const float len = (l.b - l.a).norm();
    switch (i % 12) {
      case 4: {  // parallel to the plane, above or below it
        const Vec3 d = g.uni(-1, 1) * r.u + g.uni(-1, 1) * r.v;
        l.a = g.onRect(r) + 0.5f * g.point() + g.uni(-0.3f, 0.3f) * nrm;
        l.a -= (l.a - r.c).dot(nrm) * nrm - g.uni(-0.3f, 0.3f) * nrm;
        l.b = l.a + d;
        break;
      }
      case 5: {  // in the plane
        const Vec3 d = g.uni(-1, 1) * r.u + g.uni(-1, 1) * r.v;
        l.a = r.c + g.uni(-1, 1) * r.u + g.uni(-1, 1) * r.v;
        l.b = l.a + d;
        break;
      }
      case 6: {  // crossing the rectangle
        const Vec3 x = g.onRect(r);
        const Vec3 w = g.dir();
        l.a = x - g.uni(0.0f, 0.6f) * w;
        l.b = x + g.uni(0.0f, 0.6f) * w;
        break;
      }
      case 7:  // touching: an endpoint on the rectangle
        l.a = g.onRect(r);
        break;
      case 8:  // parallel to an edge
        l.b = l.a + len * (g.chance(0.5f) ? r.u : r.v);
        break;
      case 9:  // degenerate rectangle
        r.hu = 0.0f;
        if (g.chance(0.5f)) r.hv = 0.0f;
        break;
      case 10:  // zero-length segment
        l.b = l.a;
        break;
      case 11: {  // crossing near an edge of the rectangle
        const Vec3 x = r.c + (g.chance(0.5f) ? r.hu : -r.hu) * r.u + g.uni(-1, 1) * r.hv * r.v +
                       1e-4f * g.point();
        const Vec3 w = g.dir();
        l.a = x - g.uni(0.0f, 0.6f) * w;
        l.b = x + g.uni(0.0f, 0.6f) * w;
        break;
      }
      default:
        break;
    }
    out.push_back({l, r});
  }
  return out;
}

std::vector<RectRect> rectRectCases(unsigned seed, int n = kCases) {
  Gen g(seed);
  std::vector<RectRect> out;
  for (int i = 0; i < n; ++i) {
    RectSSV a = g.rect();
    RectSSV b = g.rect();
    const Vec3 na = a.u.cross(a.v);
    switch (i % 12) {
      case 4: {  // parallel planes, b turned in its plane
        const float ang = g.uni(0.0f, 6.3f);
        b.u = std::cos(ang) * a.u + std::sin(ang) * a.v;
        b.v = na.cross(b.u);
        b.c = a.c + g.uni(-0.8f, 0.8f) * a.u + g.uni(-0.8f, 0.8f) * a.v + g.uni(-0.3f, 0.3f) * na;
        break;
      }
      case 5: {  // coplanar
        const float ang = g.uni(0.0f, 6.3f);
        b.u = std::cos(ang) * a.u + std::sin(ang) * a.v;
        b.v = na.cross(b.u);
        b.c = a.c + g.uni(-1.2f, 1.2f) * a.u + g.uni(-1.2f, 1.2f) * a.v;
        break;
      }
      case 6:  // crossing: b's centre on a
        b.c = g.onRect(a);
        break;
      case 7:  // parallel edges, aligned frames
        b.u = a.u;
        b.v = a.v;
        if (g.chance(0.5f)) b.v = na;
        break;
      case 8:  // degenerate rectangles
        a.hu = 0.0f;
        if (g.chance(0.5f)) b.hv = 0.0f;
        if (g.chance(0.3f)) b.hu = 0.0f;
        break;
      case 9:  // b touches a with a corner
        b.c = g.onRect(a) - b.hu * b.u - b.hv * b.v;
        break;
      case 10:  // identical
        b = a;
        break;
      default:
        break;
    }
    out.push_back({a, b});
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// the cores as parametric maps, and plain distances to them

// A core as o + s·e1 + t·e2 with dim parameters s, t ∈ [0, 1].
struct Param {
  Vec3d o, e1, e2;
  int dim;
};

Param param(const PointSSV& p) {
  return {p.p.cast<double>(), Vec3d::Zero(), Vec3d::Zero(), 0};
}
Param param(const LineSSV& l) {
  return {l.a.cast<double>(), (l.b - l.a).cast<double>(), Vec3d::Zero(), 1};
}
// Frame of a rectangle, u normalised and v orthogonalised in double.
void frame(const RectSSV& r, Vec3d* u, Vec3d* v) {
  *u = r.u.cast<double>().normalized();
  const Vec3d w = r.v.cast<double>();
  *v = (w - w.dot(*u) * *u).normalized();
}
Param param(const RectSSV& r) {
  Vec3d u, v;
  frame(r, &u, &v);
  const Vec3d eu = r.hu * u;
  const Vec3d ev = r.hv * v;
  return {r.c.cast<double>() - eu - ev, 2.0 * eu, 2.0 * ev, 2};
}

// The distance from x to a core, written independently of the library.
double distToCore(const Vec3& x, const PointSSV& p) {
  return (x - p.p).cast<double>().norm();
}
double distToCore(const Vec3& x, const LineSSV& l) {
  const Vec3d a = l.a.cast<double>();
  const Vec3d d = (l.b - l.a).cast<double>();
  const Vec3d w = x.cast<double>() - a;
  const double t = d.squaredNorm() > 0 ? std::clamp(w.dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (w - t * d).norm();
}
double distToCore(const Vec3& x, const RectSSV& r) {
  Vec3d u, v;
  frame(r, &u, &v);
  const Vec3d w = x.cast<double>() - r.c.cast<double>();
  const double du = std::max(0.0, std::abs(w.dot(u)) - r.hu);
  const double dv = std::max(0.0, std::abs(w.dot(v)) - r.hv);
  const double dn = w.dot(u.cross(v));
  return std::sqrt(du * du + dv * dv + dn * dn);
}

// The core queries by argument types.
CoreDistance core(const PointSSV& a, const LineSSV& b) {
  return pointSegment(a.p, b.a, b.b);
}
CoreDistance core(const LineSSV& a, const LineSSV& b) {
  return segmentSegment(a.a, a.b, b.a, b.b);
}
CoreDistance core(const PointSSV& a, const RectSSV& b) {
  return pointRectangle(a.p, b);
}
CoreDistance core(const LineSSV& a, const RectSSV& b) {
  return segmentRectangle(a.a, a.b, b);
}
CoreDistance core(const RectSSV& a, const RectSSV& b) {
  return rectangleRectangle(a, b);
}

// ---------------------------------------------------------------------------------------
// brute force: dense grids over both cores' parameters, then zooming in

struct Sampled {
  double coarse;   // min over the first, uniform grid
  double covered;  // the first grid's covering radius on both cores: true min ≥ coarse − covered
  double refined;  // min after zooming in (an attained distance, so ≥ the true min)
};

// One grid over the parameter box [lo, hi] (nA + nB parameters) with n points a side.
void sampleGrid(const Param& A, const Param& B, int n, const double* lo, const double* hi,
                double* best2, double* bx) {
  const int na = A.dim == 0 ? 1 : (A.dim == 1 ? n : n * n);
  const int nb = B.dim == 0 ? 1 : (B.dim == 1 ? n : n * n);
  const double step = 1.0 / (n - 1);
  auto coord = [&](int k, int i) { return lo[k] + (hi[k] - lo[k]) * step * i; };
  for (int ia = 0; ia < na; ++ia) {
    double x[4] = {0, 0, 0, 0};
    if (A.dim >= 1) x[0] = coord(0, ia % n);
    if (A.dim == 2) x[1] = coord(1, ia / n);
    const Vec3d pa = A.o + x[0] * A.e1 + x[1] * A.e2;
    for (int ib = 0; ib < nb; ++ib) {
      const int kb = A.dim;
      if (B.dim >= 1) x[kb] = coord(kb, ib % n);
      if (B.dim == 2) x[kb + 1] = coord(kb + 1, ib / n);
      const double s = B.dim >= 1 ? x[kb] : 0.0;
      const double t = B.dim == 2 ? x[kb + 1] : 0.0;
      const double d2 = (B.o + s * B.e1 + t * B.e2 - pa).squaredNorm();
      if (d2 < *best2) {
        *best2 = d2;
        std::copy(x, x + 4, bx);
      }
    }
  }
}

Sampled sampledMin(const Param& A, const Param& B, int n, int levels) {
  const int dims = A.dim + B.dim;
  double lo[4] = {0, 0, 0, 0};
  double hi[4] = {1, 1, 1, 1};
  double bx[4] = {0, 0, 0, 0};
  double best2 = std::numeric_limits<double>::infinity();
  Sampled out{};
  auto cover = [n](const Param& c) {
    return std::sqrt(c.e1.squaredNorm() + c.e2.squaredNorm()) / (2.0 * (n - 1));
  };
  out.covered = cover(A) + cover(B);
  for (int level = 0; level < levels; ++level) {
    sampleGrid(A, B, n, lo, hi, &best2, bx);
    if (level == 0) out.coarse = std::sqrt(best2);
    // zoom (a pattern search): recentre on the best sample so far; shrink to two grid steps
    // either side where it is inside the window, keep the width where it is on the window's
    // edge (the minimum may lie beyond it, along a valley running across the window)
    for (int k = 0; k < dims; ++k) {
      const bool at_edge = (bx[k] <= lo[k] && lo[k] > 0.0) || (bx[k] >= hi[k] && hi[k] < 1.0);
      const double half = at_edge ? 0.5 * (hi[k] - lo[k]) : 2.0 * (hi[k] - lo[k]) / (n - 1);
      lo[k] = std::max(0.0, bx[k] - half);
      hi[k] = std::min(1.0, bx[k] + half);
    }
  }
  out.refined = std::sqrt(best2);
  return out;
}

// Checks exact ≤ refined + tiny (the exact result misses no nearer pair of points) and
// exact ≥ coarse − covering radius (it is not below what the cores allow) for every case.
// The search gets within 1e-5 of the exact distance in all but ~2% of the segment–rectangle
// and rectangle–rectangle cases; those are crossing or nearly touching cores, where the
// minimum is the tip of a cone the grid resolves slowly (ConstructedContactsAreZero checks
// them directly, and the closest points being on the cores bounds exact from below).
template <typename A, typename B>
void checkAgainstSampling(const std::vector<std::pair<A, B>>& cases, int n, int levels,
                          const char* what) {
  // float output of coordinates in [−1, 1] plus double sampling: 1e-6 is ~10 float ulps
  constexpr double kTiny = 1e-6;
  double worst_over = -1e30;   // max exact − refined (must be ≤ kTiny)
  double worst_under = -1e30;  // max refined − exact (how close sampling got)
  int loose = 0;               // cases where sampling stayed more than 1e-5 above exact
  int failures = 0, checked = 0;
  for (std::size_t i = 0; i < cases.size(); i += kSampleStride) {
    ++checked;
    const auto& [a, b] = cases[i];
    const double exact = core(a, b).distance;
    const Sampled s = sampledMin(param(a), param(b), n, levels);
    worst_over = std::max(worst_over, exact - s.refined);
    worst_under = std::max(worst_under, s.refined - exact);
    loose += s.refined - exact > 1e-5;
    const bool ok = exact <= s.refined + kTiny && exact >= s.coarse - s.covered - kTiny;
    if (!ok && ++failures <= 5) {
      ADD_FAILURE() << what << " case " << i << ": exact " << exact << " sampled " << s.refined
                    << " coarse " << s.coarse << " covering " << s.covered;
    }
  }
  EXPECT_EQ(failures, 0);
  std::printf(
      "[ %s ] %d cases: max exact - sampled = %.3g, max sampled - exact = %.3g (above 1e-5 in "
      "%d cases)\n",
      what, checked, worst_over, worst_under, loose);
}

TEST(SsvBruteForce, PointSegment) {
  checkAgainstSampling(pointLineCases(11), 65, 30, "pointSegment");
}
TEST(SsvBruteForce, SegmentSegment) {
  checkAgainstSampling(lineLineCases(12), 25, 30, "segmentSegment");
}
TEST(SsvBruteForce, PointRectangle) {
  checkAgainstSampling(pointRectCases(13), 25, 30, "pointRectangle");
}
TEST(SsvBruteForce, SegmentRectangle) {
  checkAgainstSampling(lineRectCases(14), 9, 24, "segmentRectangle");
}
TEST(SsvBruteForce, RectangleRectangle) {
  checkAgainstSampling(rectRectCases(15), 7, 24, "rectangleRectangle");
}

// ---------------------------------------------------------------------------------------
// FCL as an oracle
//
// What is compared. A PointSSV is exactly an fcl::Sphere and a LineSSV exactly an
// fcl::Capsule, so for those the SSV distance itself is compared. A rectangle swept by a
// sphere is not a box, so rectangles are compared by their CORE: a box of sides
// max(2hu, τ) × max(2hv, τ) × τ contains the rectangle and lies within δ = √3·τ/2 of it,
// so d_box ≤ d_rect ≤ d_box + δ for each rectangle involved. FCL's sphere–sphere,
// sphere–capsule, capsule–capsule and sphere–box distances are closed form (its
// capsule–capsule is Ericson's algorithm too, written separately); capsule–box and box–box
// go through FCL's own GJK (GST_INDEP), iterated to distance_tolerance = 1e-9. To have one
// segment–segment oracle that shares no algorithm with ours, SegmentSegmentMatchesFclGjk
// models the second segment as a τ × τ × |d| box (within δ' = τ/√2 of the segment), so FCL
// runs GJK on it. Only separated cases (both sides > 1e-4) are compared by distance; the
// others are compared by FCL's collision flag.

// 20,000 cases each, so that at least 10,000 are separated and compared by distance.
constexpr int kFclCases = 20000;
constexpr int kFclCompared = 10000;
constexpr double kTau = 1e-5;
const double kBoxSlack = std::sqrt(3.0) * kTau / 2.0;

struct FclShape {
  std::shared_ptr<fcl::CollisionGeometryd> geom;
  fcl::Transform3d tf;
  double slack;  // how far the FCL shape reaches beyond what it models
};

fcl::Transform3d segmentFrame(const LineSSV& l) {
  const Vec3d a = l.a.cast<double>();
  const Vec3d d = (l.b - l.a).cast<double>();
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = a + 0.5 * d;
  if (d.norm() > 0) tf.linear() = Quatd::FromTwoVectors(Vec3d::UnitZ(), d).toRotationMatrix();
  return tf;
}

FclShape fclShape(const PointSSV& p) {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = p.p.cast<double>();
  return {std::make_shared<fcl::Sphered>(p.r), tf, 0.0};
}
FclShape fclShape(const LineSSV& l) {
  return {std::make_shared<fcl::Capsuled>(l.r, (l.b - l.a).cast<double>().norm()), segmentFrame(l),
          0.0};
}
FclShape fclShape(const RectSSV& r) {
  Vec3d u, v;
  frame(r, &u, &v);
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = r.c.cast<double>();
  tf.linear().col(0) = u;
  tf.linear().col(1) = v;
  tf.linear().col(2) = u.cross(v);
  return {std::make_shared<fcl::Boxd>(std::max(2.0 * r.hu, kTau), std::max(2.0 * r.hv, kTau), kTau),
          tf, kBoxSlack};
}
// A segment's core as a thin box, so that FCL uses GJK.
FclShape fclThinBox(const LineSSV& l) {
  return {
      std::make_shared<fcl::Boxd>(kTau, kTau, std::max(kTau, (l.b - l.a).cast<double>().norm())),
      segmentFrame(l), kTau / std::sqrt(2.0) + kTau / 2.0};
}

// A case's shapes for failure messages.
std::string dump(const PointSSV& p) {
  std::ostringstream o;
  o.precision(9);
  o << "\n  point " << p.p.transpose() << " r " << p.r;
  return o.str();
}
std::string dump(const LineSSV& l) {
  std::ostringstream o;
  o.precision(9);
  o << "\n  line " << l.a.transpose() << " | " << l.b.transpose() << " r " << l.r;
  return o.str();
}
std::string dump(const RectSSV& r) {
  std::ostringstream o;
  o.precision(9);
  o << "\n  rect c " << r.c.transpose() << " u " << r.u.transpose() << " v " << r.v.transpose()
    << " hu " << r.hu << " hv " << r.hv << " r " << r.r;
  return o.str();
}

double fclDistance(const FclShape& a, const FclShape& b, fcl::GJKSolverType solver) {
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  request.gjk_solver_type = solver;
  // FCL's own GJK stops when a new support point is within sqrt(tolerance) of an old one
  // (it compares a squared norm with the tolerance), so 1e-13 is needed for τ = 1e-5 boxes.
  request.distance_tolerance = 1e-13;
  fcl::DistanceResultd result;
  fcl::distance(a.geom.get(), a.tf, b.geom.get(), b.tf, request, result);
  return result.min_distance;
}

bool fclCollide(const FclShape& a, const FclShape& b, fcl::GJKSolverType solver) {
  fcl::CollisionRequestd request;
  request.gjk_solver_type = solver;
  fcl::CollisionResultd result;
  fcl::collide(a.geom.get(), a.tf, b.geom.get(), b.tf, request, result);
  return result.isCollision();
}

// The SSV distance with rectangles at radius 0 (their cores, see above).
template <typename T>
T coreOnlyIfRect(T x) {
  if constexpr (std::is_same_v<T, RectSSV>) x.r = 0.0f;
  return x;
}

// Compares the SSV distance d with FCL's on every case: d_fcl ≤ d ≤ d_fcl + slack within tol.
//
// d_fcl is the lesser of FCL's two solvers, GST_INDEP and GST_LIBCCD. Both are exact in
// closed form for the sphere/capsule/sphere–box pairs. Where GJK runs, every value it returns
// is the length of a point of the Minkowski difference, so an upper bound on the true
// distance: taking the lesser of the two only discards a solver's early stop. GST_INDEP alone
// does stop early on a few thin-box pairs (by up to 3e-3 on rectangle pairs where libccd is
// right; counted and printed as "indep off"), which is why both are run.
// tol: our float output (~1e-7 of coordinates ≤ 2) and FCL's double closed forms agree to
// ~3e-7; GJK on polytopes ends on an exact face, on the capsule's round support within the
// 1e-13 tolerance: 2e-6 leaves a margin over the 3e-7 seen.
//
// Penetration (d < −1e-4) must be seen by FCL as contact: fcl::collide with either solver
// says so, or fcl::distance returns ≤ 0. (GST_INDEP's collide alone misses a few contacts
// that FCL's own distance reports, for capsules whose end lies on the other's segment and for
// capsules crossing thin boxes; counted and printed as "indep collide missed".) Separated
// cases must not collide for either solver.
template <typename A, typename B, typename MakeB>
void checkAgainstFcl(const std::vector<std::pair<A, B>>& cases, MakeB makeB, const char* what) {
  constexpr double kTol = 2e-6;
  constexpr double kSeparated = 1e-4;
  double worst = 0.0;  // max error beyond the slack
  int compared = 0, penetrating = 0, indep_off = 0, collide_missed = 0, failures = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const A a = coreOnlyIfRect(cases[i].first);
    const B b = coreOnlyIfRect(cases[i].second);
    const double d = distance(a, b);
    const FclShape fa = fclShape(a);
    const FclShape fb = makeB(b);
    const double slack = fa.slack + fb.slack;
    if (d > kSeparated + slack) {
      const double indep = fclDistance(fa, fb, fcl::GST_INDEP);
      const double df = std::min(indep, fclDistance(fa, fb, fcl::GST_LIBCCD));
      indep_off += indep > df + kTol;
      const bool hit = fclCollide(fa, fb, fcl::GST_INDEP) || fclCollide(fa, fb, fcl::GST_LIBCCD);
      const double err = std::max(df - d, d - df - slack);
      if (df > kSeparated) {
        ++compared;
        worst = std::max(worst, err);
      }
      if ((err > kTol || hit) && ++failures <= 5) {
        ADD_FAILURE() << what << " case " << i << ": ssv " << d << " fcl " << df << " (indep "
                      << indep << ") collision " << hit << dump(cases[i].first)
                      << dump(cases[i].second);
      }
    } else if (d < -kSeparated) {
      ++penetrating;
      const bool indep = fclCollide(fa, fb, fcl::GST_INDEP);
      collide_missed += !indep;
      const bool collide = indep || fclCollide(fa, fb, fcl::GST_LIBCCD);
      const bool contact = collide || fclDistance(fa, fb, fcl::GST_INDEP) <= 0.0 ||
                           fclDistance(fa, fb, fcl::GST_LIBCCD) <= 0.0;
      if (!contact && ++failures <= 5) {
        ADD_FAILURE() << what << " case " << i << ": ssv " << d << " but fcl sees no contact"
                      << dump(cases[i].first) << dump(cases[i].second);
      }
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GE(compared, kFclCompared);
  std::printf(
      "[ %s ] %d distances compared, max error %.3g (indep off %d); %d penetrations agreed "
      "(indep collide missed %d)\n",
      what, compared, worst, indep_off, penetrating, collide_missed);
}

auto plainShape = [](const auto& x) { return fclShape(x); };

std::vector<std::pair<PointSSV, PointSSV>> pointPointCases(unsigned seed, int n) {
  Gen g(seed);
  std::vector<std::pair<PointSSV, PointSSV>> out;
  for (int i = 0; i < n; ++i) out.push_back({g.pointSsv(), g.pointSsv()});
  return out;
}

TEST(SsvFcl, PointPointMatchesFcl) {
  checkAgainstFcl(pointPointCases(21, kFclCases), plainShape, "point-point");
}
TEST(SsvFcl, PointSegmentMatchesFcl) {
  checkAgainstFcl(pointLineCases(22, kFclCases), plainShape, "point-line");
}
TEST(SsvFcl, SegmentSegmentMatchesFcl) {
  checkAgainstFcl(lineLineCases(23, kFclCases), plainShape, "line-line");
}
TEST(SsvFcl, SegmentSegmentMatchesFclGjk) {
  auto cases = lineLineCases(24, kFclCases);
  for (auto& c : cases) c.second.r = 0.0f;  // b is its core, a thin box
  checkAgainstFcl(
      cases, [](const LineSSV& l) { return fclThinBox(l); }, "line-line (gjk)");
}
TEST(SsvFcl, PointRectangleMatchesFcl) {
  checkAgainstFcl(pointRectCases(25, kFclCases), plainShape, "point-rect");
}
TEST(SsvFcl, SegmentRectangleMatchesFcl) {
  checkAgainstFcl(lineRectCases(26, kFclCases), plainShape, "line-rect");
}
TEST(SsvFcl, RectangleRectangleMatchesFcl) {
  checkAgainstFcl(rectRectCases(27, kFclCases), plainShape, "rect-rect");
}

// ---------------------------------------------------------------------------------------
// invariants

// The closest points are on the cores, |on_b − on_a| = distance, the normal is unit and,
// for separated cores, (on_b − on_a)/distance.
template <typename A, typename B>
void checkResult(const A& a, const B& b, const CoreDistance& r, std::size_t i, int* failures) {
  constexpr double kOn = 1e-5;
  const double gap = (r.on_b - r.on_a).cast<double>().norm();
  const bool on_cores = distToCore(r.on_a, a) <= kOn && distToCore(r.on_b, b) <= kOn;
  const bool consistent = std::abs(gap - r.distance) <= kOn && r.distance >= 0.0f;
  const bool unit = std::abs(r.normal.norm() - 1.0f) <= kOn;
  const bool along = r.distance <= 1e-4f ||
                     (r.normal * r.distance - (r.on_b - r.on_a)).norm() <= static_cast<float>(kOn);
  if (!(on_cores && consistent && unit && along) && ++*failures <= 5) {
    ADD_FAILURE() << "case " << i << ": on cores " << on_cores << " consistent " << consistent
                  << " unit " << unit << " along " << along << " (distance " << r.distance << ")";
  }
}

template <typename A, typename B>
void checkResults(const std::vector<std::pair<A, B>>& cases) {
  int failures = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    checkResult(cases[i].first, cases[i].second, core(cases[i].first, cases[i].second), i,
                &failures);
  }
  EXPECT_EQ(failures, 0);
}

TEST(SsvProperties, ClosestPointsOnCoresAndNormals) {
  checkResults(pointLineCases(31));
  checkResults(lineLineCases(32));
  checkResults(pointRectCases(33));
  checkResults(lineRectCases(34));
  checkResults(rectRectCases(35));
}

// rectangleRectangle takes the exact edge–edge distance only for the edge pairs its lanes find
// near the least: the distance it returns is the least over all its candidates (the eight
// corners against the other rectangle, the sixteen edge pairs), to rounding. Cases: the
// random ones, and stacked strips (a second rectangle turned by 1e-7 … 1e-2 rad and moved off
// the first by up to 5 mm, at hair scale), where parallel edges tie and the lanes'
// parameters are ill-conditioned.
TEST(SsvProperties, RectangleRectangleIsTheLeastOverAllItsCandidates) {
  std::vector<RectRect> cases = rectRectCases(41);
  Gen g(42);
  for (int i = 0; i < kCases; ++i) {
    RectSSV a = g.rect();
    a.c *= 0.1f, a.hu *= 0.02f, a.hv *= 0.05f;
    RectSSV b = a;
    const Vec3 axis = g.dir();
    const float angle = std::pow(10.0f, g.uni(-7.0f, -2.0f));
    b.u = Eigen::AngleAxisf(angle, axis) * a.u;
    b.v = Eigen::AngleAxisf(angle, axis) * a.v;
    b.c = a.c + g.uni(-0.005f, 0.005f) * g.dir() + g.uni(-1.5f, 1.5f) * a.hu * a.u;
    if (g.chance(0.3f)) b.hu = a.hu * g.uni(0.5f, 1.5f);
    cases.push_back({a, b});
  }
  const auto cornersOf = [](const detail::RectD& r, Vec3d k[4]) {
    // as rectangleRectangle builds them
    const Vec3d eu = r.hu * r.u, ev = r.hv * r.v;
    k[0] = r.c - eu - ev, k[1] = r.c + eu - ev, k[2] = r.c + eu + ev, k[3] = r.c - eu + ev;
  };
  const auto dist2 = [](const detail::ClosestPair& cp) {
    return (cp.on_b - cp.on_a).squaredNorm();
  };
  int failures = 0, compared = 0;
  for (std::size_t n = 0; n < cases.size(); n += kSampleStride) {
    const detail::RectD ra = detail::toRectD(cases[n].first), rb = detail::toRectD(cases[n].second);
    const double got = dist2(detail::rectangleRectangle(ra, rb));
    if (got == 0.0) continue;  // an edge through the other: the crossing test, before the edges
    Vec3d ka[4], kb[4];
    cornersOf(ra, ka);
    cornersOf(rb, kb);
    double least = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k) {
      least = std::min(least, dist2(detail::pointRectangle(ka[k], rb)));
      least = std::min(least, dist2(detail::pointRectangle(kb[k], ra)));
      for (int j = 0; j < 4; ++j)
        least = std::min(
            least, dist2(detail::segmentSegment(ka[k], ka[(k + 1) % 4], kb[j], kb[(j + 1) % 4])));
    }
    ++compared;
    // (to rounding, 1e-12 of the unit cases' metre: the library and the test may contract
    // the corners' products differently)
    if (!(std::abs(std::sqrt(got) - std::sqrt(least)) <= 1e-12) && ++failures <= 5)
      ADD_FAILURE() << "case " << n << ": " << got << " against " << least;
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(compared, static_cast<int>(cases.size() / kSampleStride) / 2);
}

TEST(SsvProperties, SymmetricInArguments) {
  constexpr float kSym = 1e-6f;
  for (const auto& [a, b] : lineLineCases(41)) {
    const CoreDistance ab = segmentSegment(a.a, a.b, b.a, b.b);
    const CoreDistance ba = segmentSegment(b.a, b.b, a.a, a.b);
    ASSERT_NEAR(ab.distance, ba.distance, kSym);
    if (ab.distance > 1e-4f) {
      ASSERT_LE((ab.normal + ba.normal).norm(), 1e-5f);
    }
    ASSERT_NEAR(distance(a, b), distance(b, a), kSym);
  }
  for (const auto& [a, b] : rectRectCases(42)) {
    const CoreDistance ab = rectangleRectangle(a, b);
    const CoreDistance ba = rectangleRectangle(b, a);
    ASSERT_NEAR(ab.distance, ba.distance, kSym);
    if (ab.distance > 1e-4f) {
      ASSERT_LE((ab.normal + ba.normal).norm(), 1e-5f);
    }
    ASSERT_NEAR(distance(a, b), distance(b, a), kSym);
  }
  // the mixed pairs' reversed overloads call the same query
  for (const auto& [p, l] : pointLineCases(43)) ASSERT_EQ(distance(p, l), distance(l, p));
  for (const auto& [p, r] : pointRectCases(44)) ASSERT_EQ(distance(p, r), distance(r, p));
  for (const auto& [l, r] : lineRectCases(45)) ASSERT_EQ(distance(l, r), distance(r, l));
}

// A point is a zero-length segment, a segment a degenerate rectangle: the queries agree.
TEST(SsvProperties, DegenerateShapesAgreeAcrossQueries) {
  constexpr float kAgree = 1e-6f;
  for (const auto& [p, l] : pointLineCases(51)) {
    ASSERT_NEAR(pointSegment(p.p, l.a, l.b).distance, segmentSegment(p.p, p.p, l.a, l.b).distance,
                kAgree);
  }
  Gen g(52);
  for (const auto& [l, r] : lineRectCases(53)) {
    const Vec3 d = l.b - l.a;
    const float len = d.norm();
    if (len <= 1e-3f) continue;
    // the segment as a rectangle of width 0
    RectSSV s;
    s.c = 0.5f * (l.a + l.b);
    s.u = d / len;
    s.v = g.perp(s.u);
    s.hu = 0.5f * len;
    s.hv = 0.0f;
    s.r = 0.0f;
    ASSERT_NEAR(segmentRectangle(l.a, l.b, r).distance, rectangleRectangle(s, r).distance, kAgree);
    ASSERT_NEAR(pointRectangle(l.a, r).distance, segmentRectangle(l.a, l.a, r).distance, kAgree);
  }
}

// Cases built to touch or cross (a point of one core placed on the other) are at distance 0
// up to the float rounding of that construction. The grid search of SsvBruteForce resolves
// the cone-shaped minimum of such cases only coarsely, so they are checked here directly.
TEST(SsvProperties, ConstructedContactsAreZero) {
  constexpr float kContact = 1e-6f;
  int checked = 0;
  auto expectContact = [&](float d, std::size_t i, const char* what) {
    ++checked;
    ASSERT_LE(d, kContact) << what << " case " << i;
  };
  const auto pl = pointLineCases(81);
  for (std::size_t i = 0; i < pl.size(); ++i) {
    if (i % 8 == 4 || i % 8 == 7) expectContact(core(pl[i].first, pl[i].second).distance, i, "pl");
  }
  const auto ll = lineLineCases(82);
  for (std::size_t i = 0; i < ll.size(); ++i) {
    if (i % 12 == 7 || i % 12 == 8 || i % 12 == 10) {
      expectContact(core(ll[i].first, ll[i].second).distance, i, "ll");
    }
  }
  const auto pr = pointRectCases(83);
  for (std::size_t i = 0; i < pr.size(); ++i) {
    if (i % 8 == 5) expectContact(core(pr[i].first, pr[i].second).distance, i, "pr");
  }
  const auto lr = lineRectCases(84);
  for (std::size_t i = 0; i < lr.size(); ++i) {
    if (i % 12 == 6 || i % 12 == 7)
      expectContact(core(lr[i].first, lr[i].second).distance, i, "lr");
  }
  const auto rr = rectRectCases(85);
  for (std::size_t i = 0; i < rr.size(); ++i) {
    if (i % 12 == 6 || i % 12 == 9 || i % 12 == 10) {
      expectContact(core(rr[i].first, rr[i].second).distance, i, "rr");
    }
  }
  EXPECT_GT(checked, 8000);
}

TEST(SsvProperties, RigidMotionInvariance) {
  // float inputs moved by a rotation and a translation of size ~1 carry ~1e-7 each
  constexpr float kInvariant = 4e-6f;
  Gen g(61);
  auto motion = [&g]() {
    Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
    m.linear() = Eigen::AngleAxisf(g.uni(0.0f, 6.3f), g.dir()).toRotationMatrix();
    m.translation() = g.point();
    return m;
  };
  auto moved = [](const Eigen::Isometry3f& m, auto x) {
    using T = decltype(x);
    if constexpr (std::is_same_v<T, PointSSV>) {
      x.p = m * x.p;
    } else if constexpr (std::is_same_v<T, LineSSV>) {
      x.a = m * x.a;
      x.b = m * x.b;
    } else {
      x.c = m * x.c;
      x.u = m.linear() * x.u;
      x.v = m.linear() * x.v;
    }
    return x;
  };
  auto check = [&](const auto& cases) {
    for (const auto& [a, b] : cases) {
      const Eigen::Isometry3f m = motion();
      const CoreDistance r0 = core(a, b);
      const CoreDistance r1 = core(moved(m, a), moved(m, b));
      ASSERT_NEAR(r0.distance, r1.distance, kInvariant);
      if (r0.distance > 1e-3f) {
        ASSERT_LE((m.linear() * r0.normal - r1.normal).norm(), 1e-2f);
      }
    }
  };
  check(pointLineCases(62));
  check(lineLineCases(63));
  check(pointRectCases(64));
  check(lineRectCases(65));
  check(rectRectCases(66));
}

// ---------------------------------------------------------------------------------------
// known answers and the fallback normals

TEST(SsvDistance, KnownAnswers) {
  constexpr float kEps = 1e-6f;
  // skew segments one apart along z
  const CoreDistance s = segmentSegment({-1, 0, 0}, {1, 0, 0}, {0, -1, 1}, {0, 1, 1});
  EXPECT_NEAR(s.distance, 1.0f, kEps);
  EXPECT_LE((s.on_a - Vec3(0, 0, 0)).norm(), kEps);
  EXPECT_LE((s.normal - Vec3(0, 0, 1)).norm(), kEps);
  // parallel, overlapping by half: any closest pair, distance 0.5
  EXPECT_NEAR(segmentSegment({0, 0, 0}, {1, 0, 0}, {0.5f, 0.5f, 0}, {1.5f, 0.5f, 0}).distance, 0.5f,
              kEps);
  // collinear with a gap of 0.25
  EXPECT_NEAR(segmentSegment({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {1.25f, 0, 0}).distance, 0.25f, kEps);
  // a unit square in z = 0; a point above its interior, a segment beside a corner
  const RectSSV sq{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.5f, 0.5f, 0.1f};
  EXPECT_NEAR(pointRectangle({0.2f, -0.1f, 0.3f}, sq).distance, 0.3f, kEps);
  EXPECT_NEAR(segmentRectangle({1.5f, 0.5f, -1}, {1.5f, 0.5f, 1}, sq).distance, 1.0f, kEps);
  // a parallel square 0.4 above, shifted: the faces overlap
  const RectSSV up{{0.3f, 0.2f, 0.4f}, {0, 1, 0}, {-1, 0, 0}, 0.5f, 0.5f, 0.05f};
  EXPECT_NEAR(rectangleRectangle(sq, up).distance, 0.4f, kEps);
  EXPECT_NEAR(distance(sq, up), 0.4f - 0.1f - 0.05f, kEps);
  // SSV distances subtract the radii, negative inside
  const LineSSV l1{{-1, 0, 0}, {1, 0, 0}, 0.2f};
  const LineSSV l2{{0, -1, 0.3f}, {0, 1, 0.3f}, 0.2f};
  EXPECT_NEAR(distance(l1, l2), -0.1f, kEps);
  EXPECT_NEAR(distance(PointSSV{{0, 0, 2}, 0.5f}, PointSSV{{0, 0, -1}, 0.5f}), 2.0f, kEps);
  EXPECT_NEAR(distance(PointSSV{{0, 0, 0.3f}, 0.1f}, sq), 0.3f - 0.2f, kEps);
}

TEST(SsvDistance, FallbackNormalsWhenCoresCross) {
  // crossing segments: ±(d_a × d_b), and swapping negates it
  const CoreDistance x = segmentSegment({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0});
  EXPECT_EQ(x.distance, 0.0f);
  EXPECT_NEAR(std::abs(x.normal.z()), 1.0f, 1e-6f);
  const CoreDistance y = segmentSegment({0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(std::abs(y.normal.z()), 1.0f, 1e-6f);
  // collinear overlapping segments: a unit perpendicular
  const CoreDistance c = segmentSegment({0, 0, 0}, {1, 0, 0}, {0.5f, 0, 0}, {2, 0, 0});
  EXPECT_EQ(c.distance, 0.0f);
  EXPECT_NEAR(c.normal.norm(), 1.0f, 1e-6f);
  EXPECT_NEAR(c.normal.x(), 0.0f, 1e-6f);
  // two coincident points
  const CoreDistance pp = pointSegment({1, 2, 3}, {1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(pp.distance, 0.0f);
  EXPECT_NEAR(pp.normal.norm(), 1.0f, 1e-6f);
  // a segment through a rectangle: the rectangle's normal, towards the rectangle's centre
  const RectSSV sq{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0.5f, 0.5f, 0.0f};
  const CoreDistance sr = segmentRectangle({0.1f, 0.1f, -1}, {0.1f, 0.1f, 0.5f}, sq);
  EXPECT_EQ(sr.distance, 0.0f);
  EXPECT_NEAR(sr.normal.z(), 1.0f, 1e-6f);
  const CoreDistance sr2 = segmentRectangle({0.1f, 0.1f, 1}, {0.1f, 0.1f, -0.5f}, sq);
  EXPECT_NEAR(sr2.normal.z(), -1.0f, 1e-6f);
  // crossing rectangles: the first one's normal
  const RectSSV wall{{0.1f, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.3f, 0.3f, 0.0f};
  const CoreDistance rr = rectangleRectangle(sq, wall);
  EXPECT_EQ(rr.distance, 0.0f);
  EXPECT_NEAR(std::abs(rr.normal.z()), 1.0f, 1e-6f);
  // a random sample of crossings: always unit
  for (const auto& [l, r] : lineRectCases(71)) {
    const CoreDistance d = segmentRectangle(l.a, l.b, r);
    ASSERT_NEAR(d.normal.norm(), 1.0f, 1e-5f);
  }
}

}  // namespace
}  // namespace hairlod::collide
