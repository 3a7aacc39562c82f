// The head/body collision hierarchy (src/collide/mesh_bvh.*): the three queries against the
// brute force over every triangle (equal results, and the brute force's triangle distances
// against independent references), against FCL as an independent oracle, inside/outside
// against ray-crossing parity on closed meshes, and the contract: hints never change a
// result, max_distance is honoured, empty and degenerate meshes.
//
// Meshes: the built-in head (watertight, 3968 triangles) and a coarse one (rings = 8), a
// radially perturbed icosphere (star-shaped, so closed and embedded), a box subdivided
// 2 × 2 per face (sharp edges and corners), the head with its cap removed (open).

#include "collide/mesh_bvh.h"

#include <fcl/fcl.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "collide/random.h"
#include "sanitizer.h"
#include "style/head.h"

namespace hairlod::collide {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Under the address sanitizer the brute-force and probe tests run an eighth of their cases
// (tests/sanitizer.h); the Release run has the full counts (at least 10,000 cases of every
// query).
constexpr int kDivisor = test::kSanitizerDivisor;

// ---------------------------------------------------------------------------------------
// meshes

TriangleMesh icosphere(int levels, float radius, float bumps, unsigned seed) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                          {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                          {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (Vec3d& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      g.emplace_back(tri[0], a, c);
      g.emplace_back(tri[1], b, a);
      g.emplace_back(tri[2], c, b);
      g.emplace_back(a, b, c);
    }
    f = g;
  }
  // a smooth random radial bump field: the surface stays star-shaped about the origin
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<Vec3d, 6> k;
  std::array<double, 6> ph;
  for (int i = 0; i < 6; ++i) {
    k[i] = Vec3d{u(rng), u(rng), u(rng)} * 3.0;
    ph[i] = 3.0 * u(rng);
  }
  TriangleMesh m;
  for (const Vec3d& p : v) {
    double s = 0.0;
    for (int i = 0; i < 6; ++i) s += std::sin(k[i].dot(p) + ph[i]) / 6.0;
    m.positions.push_back((radius * (1.0 + bumps * s) * p).cast<float>());
  }
  m.triangles = f;
  m.computeNormals();
  return m;
}

// The box [lo, hi], each face split into n × n quads, counter-clockwise outside.
TriangleMesh boxMesh(const Vec3& lo, const Vec3& hi, int n) {
  TriangleMesh m;
  std::map<std::array<int, 3>, int> index;  // lattice point → vertex, so faces share edges
  auto vertex = [&](std::array<int, 3> g) {
    const auto it = index.find(g);
    if (it != index.end()) return it->second;
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[i] = lo[i] + (hi[i] - lo[i]) * static_cast<float>(g[i]) / n;
    m.positions.push_back(p);
    return index[g] = m.vertexCount() - 1;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto at = [&](int di, int dj) {
            std::array<int, 3> g{};
            g[axis] = side * n;
            g[a1] = i + di;
            g[a2] = j + dj;
            return vertex(g);
          };
          const int p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          // (a1, a2, axis) is right-handed: counter-clockwise in (a1, a2) faces +axis
          if (side == 1) {
            m.triangles.emplace_back(p00, p10, p11);
            m.triangles.emplace_back(p00, p11, p01);
          } else {
            m.triangles.emplace_back(p00, p11, p10);
            m.triangles.emplace_back(p00, p01, p11);
          }
        }
    }
  m.computeNormals();
  return m;
}

// The built-in head without its bottom cap: open along the neck's lower ring.
TriangleMesh openHead() {
  TriangleMesh m = style::proceduralHead();
  m.triangles.resize(m.triangles.size() - 64);
  return m;
}

struct TestMesh {
  const char* name;
  TriangleMesh mesh;
  bool closed;
  MeshBvh bvh;
};

std::vector<TestMesh>& meshes() {
  static std::vector<TestMesh> all = [] {
    std::vector<TestMesh> m;
    m.push_back({"head", style::proceduralHead(), true, {}});
    m.push_back({"coarse head", style::proceduralHead(8), true, {}});
    m.push_back({"icosphere", icosphere(3, 0.1f, 0.35f, 5), true, {}});
    m.push_back(
        {"box", boxMesh(Vec3(-0.05f, -0.03f, -0.04f), Vec3(0.06f, 0.02f, 0.05f), 2), true, {}});
    m.push_back({"open head", openHead(), false, {}});
    for (TestMesh& t : m) t.bvh.build(t.mesh);
    return m;
  }();
  return all;
}

const TestMesh& meshNamed(const std::string& name) {
  for (const TestMesh& t : meshes())
    if (name == t.name) return t;
  throw std::runtime_error("no mesh " + name);
}

// ---------------------------------------------------------------------------------------
// independent references

// Point–triangle distance without Voronoi regions: the projection onto the plane when it
// lies inside the triangle, else the nearest of the three edges (ssv.h's pointSegment).
double refPointTriangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d n = (b - a).cross(c - a);
  if (n.squaredNorm() > 1e-14 * (b - a).squaredNorm() * (c - a).squaredNorm()) {
    const Vec3d un = n.normalized();
    const double h = (p - a).dot(un);
    const Vec3d x = p - h * un;
    const bool in = (b - a).cross(x - a).dot(n) >= 0 && (c - b).cross(x - b).dot(n) >= 0 &&
                    (a - c).cross(x - c).dot(n) >= 0;
    if (in) return std::abs(h);
  }
  double best = std::numeric_limits<double>::infinity();
  const Vec3d v[3] = {a, b, c};
  for (int k = 0; k < 3; ++k) {
    const Vec3d d = v[(k + 1) % 3] - v[k];
    const double dd = d.squaredNorm();
    const double s = dd > 0 ? std::clamp((p - v[k]).dot(d) / dd, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - v[k] - s * d).norm());
  }
  return best;
}

// The minimum of a convex function on [lo, hi] by golden-section search (to ~1e-13 of the
// interval; the minimum value is what is used, which is much more accurate than the place).
template <typename F>
double goldenMin(F f, double lo, double hi, int iterations = 80) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double a = lo, b = hi;
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < iterations && b - a > 0; ++i) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  return std::min({f1, f2, f(lo), f(hi)});
}

// The distance from a point moving along a segment (or over a rectangle) to a convex set is
// convex in its parameters, so golden sections over them give the core–triangle distance.
double refSegmentTriangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                          const Vec3d& c) {
  return goldenMin([&](double s) { return refPointTriangle(p + s * (q - p), a, b, c); }, 0.0, 1.0);
}

double refRectangleTriangle(const RectSSV& r, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const detail::RectD rd = detail::toRectD(r);
  return goldenMin(
      [&](double x) {
        return goldenMin(
            [&](double y) { return refPointTriangle(rd.c + x * rd.u + y * rd.v, a, b, c); }, -rd.hv,
            rd.hv, 60);
      },
      -rd.hu, rd.hu, 60);
}

// Inside a closed mesh by the parity of ray crossings (Möller–Trumbore in double) along
// `rays` (1 or 3) fixed, unaligned directions, the majority. One ray is exact unless it
// grazes an edge to rounding; callers confirm a disagreement with three.
bool insideByParity(const TriangleMesh& m, const Vec3& point, int rays = 3) {
  static const Vec3d kDirs[3] = {Vec3d(0.5773, 0.6123, 0.5402).normalized(),
                                 Vec3d(-0.3212, 0.8741, -0.3644).normalized(),
                                 Vec3d(0.7071, -0.4082, -0.5774).normalized()};
  const Vec3d p = point.cast<double>();
  int votes = 0;
  for (int r = 0; r < rays; ++r) {
    const Vec3d& d = kDirs[r];
    int crossings = 0;
    for (const auto& t : m.triangles) {
      const Vec3d a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                  c = m.positions[t[2]].cast<double>();
      const Vec3d e1 = b - a, e2 = c - a;
      const Vec3d h = d.cross(e2);
      const double det = e1.dot(h);
      if (std::abs(det) < 1e-300) continue;
      const Vec3d s = p - a;
      const double u = s.dot(h) / det;
      if (u < 0 || u > 1) continue;
      const Vec3d qv = s.cross(e1);
      const double v = d.dot(qv) / det;
      if (v < 0 || u + v > 1) continue;
      if (e2.dot(qv) / det > 0) ++crossings;
    }
    votes += crossings % 2;
  }
  return 2 * votes > rays;
}

// The parity, by one ray, confirmed by three where it disagrees with `expected`.
bool parityFor(const TriangleMesh& m, const Vec3& p, bool expected) {
  const bool one = insideByParity(m, p, 1);
  return one == expected ? one : insideByParity(m, p, 3);
}

double pointToSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  return pointSegment(p, a, b).distance;
}

// ---------------------------------------------------------------------------------------
// random queries

class Gen : public test::Random {
 public:
  using Random::Random;
  // A point of the mesh's surface, at a corner, an edge or inside a face.
  Vec3 onSurface(const TriangleMesh& m) {
    const auto& t = m.triangles[static_cast<std::size_t>(index(m.triangleCount()))];
    float w1 = uni(0, 1), w2 = uni(0, 1);
    if (w1 + w2 > 1) {
      w1 = 1 - w1;
      w2 = 1 - w2;
    }
    const int kind = index(8);
    if (kind == 0) w1 = w2 = 0;  // a corner
    if (kind == 1) w2 = 0;       // an edge
    return m.positions[t[0]] + w1 * (m.positions[t[1]] - m.positions[t[0]]) +
           w2 * (m.positions[t[2]] - m.positions[t[0]]);
  }
  // Near the surface (either side, down to 1e-7 m), inside, or far away.
  Vec3 point(const TriangleMesh& m) {
    const float k = uni(0, 1);
    if (k < 0.5f) return onSurface(m) + logUni(1e-7f, 0.02f) * dir();
    if (k < 0.75f) return onSurface(m) + uni(0.02f, 0.1f) * dir();
    if (k < 0.95f) {
      Vec3 lo, hi;
      m.bounds(lo, hi);
      return Vec3{uni(lo.x(), hi.x()), uni(lo.y(), hi.y()), uni(lo.z(), hi.z())};
    }
    return onSurface(m) + uni(0.1f, 1.0f) * dir();
  }
  // A hair-like segment near the surface; some long, some of zero length.
  std::pair<Vec3, Vec3> segment(const TriangleMesh& m) {
    const Vec3 a = point(m);
    const float k = uni(0, 1);
    const float len = k < 0.05f ? 0.0f : (k < 0.8f ? logUni(1e-4f, 0.03f) : uni(0.03f, 0.3f));
    return {a, a + len * dir()};
  }
  RectSSV rect(const TriangleMesh& m) {
    RectSSV r;
    r.c = point(m);
    r.u = dir();
    r.v = perp(r.u);
    r.hu = chance(0.1f) ? 0.0f : logUni(1e-4f, 0.02f);
    r.hv = chance(0.1f) ? 0.0f : logUni(1e-4f, 0.02f);
    r.r = 0.0f;
    return r;
  }
};

// ---------------------------------------------------------------------------------------
// the hierarchy against the brute force

// Results must be equal: the same triangle distances are computed, and the search skips a
// volume only when it is farther than the best so far (beyond the rounding slack).
bool sameContact(const MeshContact& a, const MeshContact& b) {
  return a.distance == b.distance && a.triangle == b.triangle && a.on_query == b.on_query &&
         a.on_mesh == b.on_mesh && a.normal == b.normal && a.t == b.t && a.inside == b.inside;
}

std::string describe(const MeshContact& c) {
  std::ostringstream o;
  o.precision(9);
  o << "d " << c.distance << " tri " << c.triangle << " inside " << c.inside << " on_mesh "
    << c.on_mesh.transpose() << " n " << c.normal.transpose() << " t " << c.t;
  return o.str();
}

// The contact's own consistency: unit normal, on_mesh on its triangle, distance = the gap.
void checkContact(const TestMesh& tm, const MeshContact& c, const Vec3& on_core_ref,
                  double core_gap, int* failures, const std::string& what) {
  const auto& t = tm.mesh.triangles[static_cast<std::size_t>(c.triangle)];
  const double on_tri = refPointTriangle(
      c.on_mesh.cast<double>(), tm.mesh.positions[t[0]].cast<double>(),
      tm.mesh.positions[t[1]].cast<double>(), tm.mesh.positions[t[2]].cast<double>());
  const double gap = (c.on_query - c.on_mesh).cast<double>().norm();
  const bool ok = std::abs(c.normal.norm() - 1.0f) < 1e-5f && c.normal.allFinite() &&
                  on_tri < 1e-7 && std::abs(gap - c.distance) < 1e-7 && core_gap < 1e-7 &&
                  c.on_query.allFinite() && (c.on_query - on_core_ref).allFinite();
  if (!ok && ++*failures <= 5)
    ADD_FAILURE() << what << ": inconsistent contact " << describe(c) << " (on triangle " << on_tri
                  << ", gap " << gap << ", off the core " << core_gap << ")";
}

struct Tally {
  int cases = 0, found = 0, sign_checked = 0;
};

// The three queries, each against its brute force, with max_distance ∞ and a random bound.
template <typename MakeQuery, typename Run, typename Brute, typename OnCore>
Tally compareWithBruteForce(const TestMesh& tm, int n, unsigned seed, MakeQuery make, Run run,
                            Brute brute, OnCore on_core, const char* what) {
  Gen g(seed);
  Tally tally;
  int failures = 0;
  for (int i = 0; i < n / kDivisor; ++i) {
    const auto query = make(g, tm.mesh);
    const float bound = g.chance(0.5f) ? kInf : g.logUni(1e-5f, 0.1f);
    MeshContact fast, ref;
    fast.triangle = ref.triangle = -7;  // untouched when nothing is found
    const bool hit = run(tm.bvh, query, bound, fast, -1);
    const bool ref_hit = brute(tm.bvh, query, bound, ref);
    ++tally.cases;
    if (hit != ref_hit || (hit && !sameContact(fast, ref)) || (!hit && fast.triangle != -7)) {
      if (++failures <= 5)
        ADD_FAILURE() << what << " on " << tm.name << " case " << i << ": bvh " << hit << " "
                      << describe(fast) << "\n  brute " << ref_hit << " " << describe(ref);
      continue;
    }
    if (!hit) continue;
    ++tally.found;
    checkContact(tm, fast, fast.on_query, on_core(query, fast), &failures, what);
    // inside: the sign of the brute-force signed distance at the query's closest point
    if (fast.distance > 1e-6f) {
      ++tally.sign_checked;
      const bool brute_inside = tm.bvh.signedDistanceBruteForce(fast.on_query) < 0.0f;
      if (brute_inside != fast.inside && ++failures <= 5)
        ADD_FAILURE() << what << " on " << tm.name << " case " << i << ": inside " << fast.inside
                      << " but the signed distance says " << brute_inside << " " << describe(fast);
    }
  }
  EXPECT_EQ(failures, 0) << what << " on " << tm.name;
  return tally;
}

auto makePoint = [](Gen& g, const TriangleMesh& m) { return g.point(m); };
auto runPoint = [](const MeshBvh& b, const Vec3& p, float d, MeshContact& c, int hint) {
  return b.closestToPoint(p, d, c, hint);
};
auto brutePoint = [](const MeshBvh& b, const Vec3& p, float d, MeshContact& c) {
  return b.closestToPointBruteForce(p, d, c);
};
auto pointOnCore = [](const Vec3& p, const MeshContact& c) {
  return static_cast<double>((c.on_query - p).norm());
};

auto makeSegment = [](Gen& g, const TriangleMesh& m) { return g.segment(m); };
auto runSegment = [](const MeshBvh& b, const std::pair<Vec3, Vec3>& s, float d, MeshContact& c,
                     int hint) { return b.closestToSegment(s.first, s.second, d, c, hint); };
auto bruteSegment = [](const MeshBvh& b, const std::pair<Vec3, Vec3>& s, float d, MeshContact& c) {
  return b.closestToSegmentBruteForce(s.first, s.second, d, c);
};
auto segmentOnCore = [](const std::pair<Vec3, Vec3>& s, const MeshContact& c) {
  // on the segment, and at the parameter t
  const Vec3 at_t = s.first + c.t * (s.second - s.first);
  return std::max(pointToSegment(c.on_query, s.first, s.second),
                  static_cast<double>((at_t - c.on_query).norm()));
};

auto makeRect = [](Gen& g, const TriangleMesh& m) { return g.rect(m); };
auto runRect = [](const MeshBvh& b, const RectSSV& r, float d, MeshContact& c, int hint) {
  return b.closestToRectangle(r, d, c, hint);
};
auto bruteRect = [](const MeshBvh& b, const RectSSV& r, float d, MeshContact& c) {
  return b.closestToRectangleBruteForce(r, d, c);
};
auto rectOnCore = [](const RectSSV& r, const MeshContact& c) {
  return static_cast<double>(pointRectangle(c.on_query, r).distance);
};

// Cases per mesh: the full head gets fewer of the costly kinds (its brute force visits 3968
// triangles per query); every kind has at least 10,000 cases in all.
struct Share {
  const char* mesh;
  int points, segments, rects;
};
constexpr Share kShares[] = {{"head", 3000, 2500, 400},
                             {"coarse head", 2500, 2500, 3500},
                             {"icosphere", 2000, 2500, 1500},
                             {"box", 1500, 1500, 4300},
                             {"open head", 1000, 1000, 300}};

constexpr int totalShare(int Share::*kind) {
  int sum = 0;
  for (const Share& s : kShares) sum += s.*kind;
  return sum;
}
static_assert(totalShare(&Share::points) >= 10000 && totalShare(&Share::segments) >= 10000 &&
              totalShare(&Share::rects) >= 10000);

// Every mesh's share of one query kind against brute force; all of them are compared.
template <class MakeQuery, class Run, class Brute, class OnCore>
void compareEveryShare(int Share::*kind, unsigned seed, MakeQuery make, Run run, Brute brute,
                       OnCore on_core, const char* what) {
  int total = 0, expected = 0;
  for (const Share& s : kShares) {
    const Tally t =
        compareWithBruteForce(meshNamed(s.mesh), s.*kind, seed, make, run, brute, on_core, what);
    total += t.cases;
    expected += s.*kind / kDivisor;
    std::printf("[ %s ] %-11s %5d cases, %5d found, %5d signs checked\n", what, s.mesh, t.cases,
                t.found, t.sign_checked);
  }
  EXPECT_EQ(total, expected);  // all of them: at least 10,000 in Release (static_assert above)
}

TEST(MeshBvhBruteForce, PointQueriesEqualBruteForce) {
  compareEveryShare(&Share::points, 11, makePoint, runPoint, brutePoint, pointOnCore, "point");
}

TEST(MeshBvhBruteForce, SegmentQueriesEqualBruteForce) {
  compareEveryShare(&Share::segments, 12, makeSegment, runSegment, bruteSegment, segmentOnCore,
                    "segment");
}

TEST(MeshBvhBruteForce, RectangleQueriesEqualBruteForce) {
  compareEveryShare(&Share::rects, 13, makeRect, runRect, bruteRect, rectOnCore, "rectangle");
}

// The hard cases for the float distances that screen a leaf's triangles (mesh_bvh.cpp,
// blockDistances): hair-like segments lying along the surface, a hair's breadth above or
// below it, parallel or nearly parallel to an edge or a face (where float's closest
// parameters are least certain), and ties between neighbouring triangles. The hierarchy
// must still return exactly what the brute force returns.
auto makeGrazing = [](Gen& g, const TriangleMesh& m) {
  const auto& t = m.triangles[static_cast<std::size_t>(g.index(m.triangleCount()))];
  const int k = g.index(3);
  const Vec3 a = m.positions[t[k]], b = m.positions[t[(k + 1) % 3]],
             c = m.positions[t[(k + 2) % 3]];
  Vec3 n = (b - a).cross(c - a);
  n = n.norm() > 0 ? Vec3(n.normalized()) : g.dir();
  // along an edge, or along the face in a random direction, tilted by up to ~1e-2 rad
  Vec3 along = g.chance(0.6f) ? Vec3(b - a) : Vec3(g.dir().cross(n));
  along = along.norm() > 0 ? Vec3(along.normalized()) : g.dir();
  const float tilt = g.chance(0.3f) ? 0.0f : g.logUni(1e-6f, 1e-2f);
  along = (along + tilt * g.dir()).normalized();
  const float w = g.uni(-0.2f, 1.2f);
  const float height =
      (g.chance(0.2f) ? -1.0f : 1.0f) * (g.chance(0.1f) ? 0.0f : g.logUni(1e-7f, 3e-3f));
  const Vec3 start = a + w * (b - a) + height * n;
  const float len = g.logUni(1e-3f, 0.03f);
  const float back = g.uni(0, 1) * len;
  return std::pair<Vec3, Vec3>{start - back * along, start + (len - back) * along};
};

TEST(MeshBvhBruteForce, GrazingSegmentsEqualBruteForce) {
  int total = 0;
  for (const char* mesh : {"head", "box", "icosphere", "open head"}) {
    const Tally t = compareWithBruteForce(meshNamed(mesh), 2500, 14, makeGrazing, runSegment,
                                          bruteSegment, segmentOnCore, "grazing segment");
    total += t.cases;
    std::printf("[ grazing segment ] %-11s %5d cases, %5d found\n", mesh, t.cases, t.found);
  }
  EXPECT_EQ(total, 4 * (2500 / kDivisor));
}

// ---------------------------------------------------------------------------------------
// the triangle distances against independent references, one random triangle at a time

struct TriangleCase {
  TriangleMesh mesh;
  MeshBvh bvh;
  Vec3d a, b, c;
};

// Random triangles of every shape: generic, slivers, right angles, collinear, two or three
// corners at one point.
TriangleCase randomTriangle(Gen& g, int i) {
  TriangleCase t;
  Vec3 p[3] = {0.05f * g.dir() * g.uni(0, 1), 0.05f * g.dir() * g.uni(0, 1),
               0.05f * g.dir() * g.uni(0, 1)};
  switch (i % 10) {
    case 6:  // sliver: the third corner near the first edge
      p[2] = p[0] + g.uni(-0.5f, 1.5f) * (p[1] - p[0]) + 1e-5f * g.dir();
      break;
    case 7:  // collinear
      p[2] = p[0] + g.uni(-0.5f, 1.5f) * (p[1] - p[0]);
      break;
    case 8:  // two corners at one point
      p[1] = p[0];
      break;
    case 9:  // a point
      p[1] = p[2] = p[0];
      break;
    default:
      break;
  }
  t.mesh.positions.assign(p, p + 3);
  t.mesh.triangles.emplace_back(0, 1, 2);
  t.bvh.build(t.mesh);
  t.a = p[0].cast<double>();
  t.b = p[1].cast<double>();
  t.c = p[2].cast<double>();
  return t;
}

std::string dump(const TriangleCase& t) {
  std::ostringstream o;
  o.precision(9);
  o << "\n  triangle " << t.a.transpose() << " | " << t.b.transpose() << " | " << t.c.transpose();
  return o.str();
}

// A query point around the triangle: near it, in its plane, on it, far.
Vec3 pointNear(Gen& g, const TriangleCase& t) {
  const Vec3 a = t.a.cast<float>(), b = t.b.cast<float>(), c = t.c.cast<float>();
  const Vec3 on = a + g.uni(-0.3f, 1.0f) * (b - a) + g.uni(-0.3f, 1.0f) * (c - a);
  const Vec3 n = (b - a).cross(c - a);
  const Vec3 up = n.norm() > 0 ? Vec3(n.normalized()) : g.dir();
  switch (g.index(4)) {
    case 0:
      return on;  // in the plane
    case 1:
      return on + g.logUni(1e-6f, 0.02f) * (g.chance(0.5f) ? up : Vec3(-up));
    case 2:
      return on + g.logUni(1e-6f, 0.05f) * g.dir();
    default:
      return 0.1f * g.dir() * g.uni(0, 1);
  }
}

// float output of double maths: 2e-8 m at these coordinates (≤ 0.1 m) leaves ~20 float
// roundings of margin; the golden sections' own error is ~1e-13 here.
constexpr double kRefTol = 2e-8;

TEST(MeshBvhTriangle, PointDistanceEqualsReference) {
  Gen g(31);
  int failures = 0;
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const TriangleCase t = randomTriangle(g, i);
    const Vec3 p = pointNear(g, t);
    MeshContact c;
    ASSERT_TRUE(t.bvh.closestToPoint(p, kInf, c));
    const double ref = refPointTriangle(p.cast<double>(), t.a, t.b, t.c);
    worst = std::max(worst, std::abs(c.distance - ref));
    if (std::abs(c.distance - ref) > kRefTol && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": " << c.distance << " vs " << ref << dump(t)
                    << "\n  point " << p.transpose();
    EXPECT_TRUE(c.normal.allFinite() && std::abs(c.normal.norm() - 1) < 1e-5f) << "case " << i;
  }
  EXPECT_EQ(failures, 0);
  std::printf("[ point-triangle ] 10000 cases, max error %.3g\n", worst);
}

TEST(MeshBvhTriangle, SegmentDistanceEqualsReference) {
  Gen g(32);
  int failures = 0;
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const TriangleCase t = randomTriangle(g, i);
    const Vec3 a = pointNear(g, t);
    Vec3 b = i % 7 == 0 ? a : pointNear(g, t);
    if (i % 7 == 1) {  // parallel to the plane
      const Vec3 n = (t.b - t.a).cross(t.c - t.a).cast<float>();
      if (n.norm() > 0) b -= n.normalized() * n.normalized().dot(b - a);
    }
    MeshContact c;
    ASSERT_TRUE(t.bvh.closestToSegment(a, b, kInf, c));
    const double ref = refSegmentTriangle(a.cast<double>(), b.cast<double>(), t.a, t.b, t.c);
    worst = std::max(worst, std::abs(c.distance - ref));
    if (std::abs(c.distance - ref) > kRefTol && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": " << c.distance << " vs " << ref;
  }
  EXPECT_EQ(failures, 0);
  std::printf("[ segment-triangle ] 10000 cases, max error %.3g\n", worst);
}

TEST(MeshBvhTriangle, RectangleDistanceEqualsReference) {
  Gen g(33);
  int failures = 0;
  double worst = 0;
  const int cases = 2000 / kDivisor;  // the reference is 3600 point distances a case
  for (int i = 0; i < cases; ++i) {
    const TriangleCase t = randomTriangle(g, i);
    RectSSV r;
    r.c = pointNear(g, t);
    r.u = g.dir();
    r.v = g.perp(r.u);
    r.hu = i % 9 == 0 ? 0.0f : g.logUni(1e-4f, 0.03f);
    r.hv = i % 11 == 0 ? 0.0f : g.logUni(1e-4f, 0.03f);
    r.r = 0;
    MeshContact c;
    ASSERT_TRUE(t.bvh.closestToRectangle(r, kInf, c));
    const double ref = refRectangleTriangle(r, t.a, t.b, t.c);
    worst = std::max(worst, std::abs(c.distance - ref));
    if (std::abs(c.distance - ref) > kRefTol && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": " << c.distance << " vs " << ref;
  }
  EXPECT_EQ(failures, 0);
  std::printf("[ rectangle-triangle ] %d cases, max error %.3g\n", cases, worst);
}

// ---------------------------------------------------------------------------------------
// inside and outside

// Random points by the pseudo-normal test against the parity of ray crossings, on every
// closed mesh, where the point is more than 1e-6 from the surface.
TEST(MeshBvhInside, PseudoNormalSignEqualsRayParity) {
  Gen g(41);
  int failures = 0, checked = 0;
  for (const TestMesh& tm : meshes()) {
    if (!tm.closed) continue;
    for (int i = 0; i < 3000 / kDivisor; ++i) {
      const Vec3 p = g.point(tm.mesh);
      MeshContact c;
      ASSERT_TRUE(tm.bvh.closestToPoint(p, kInf, c));
      if (c.distance <= 1e-6f) continue;
      ++checked;
      const bool parity = parityFor(tm.mesh, p, c.inside);
      if (parity != c.inside && ++failures <= 5)
        ADD_FAILURE() << tm.name << ": point " << p.transpose() << " parity " << parity << " "
                      << describe(c);
      if ((tm.bvh.signedDistanceBruteForce(p) < 0) != parity && ++failures <= 5)
        ADD_FAILURE() << tm.name << ": signed distance disagrees with parity at " << p.transpose();
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GE(checked, 9000 / kDivisor);
}

// Just inside and just outside every vertex, edge midpoint and face centre of the watertight
// head (and the box, whose edges and corners are sharp): ±ε along the area-weighted vertex
// normal, the mean of the two faces' normals, the face normal. Expected: the ray parity.
TEST(MeshBvhInside, EveryFeatureOfTheWatertightHead) {
  for (const char* name : {"head", "box"}) {
    const TestMesh& tm = meshNamed(name);
    const TriangleMesh& m = tm.mesh;
    std::vector<std::pair<Vec3, Vec3>> probes;  // point, direction
    for (int v = 0; v < m.vertexCount(); ++v) probes.push_back({m.positions[v], m.normals[v]});
    std::map<std::pair<int, int>, Vec3> edge_sum;
    for (const auto& t : m.triangles) {
      const Vec3 n = (m.positions[t[1]] - m.positions[t[0]])
                         .cross(m.positions[t[2]] - m.positions[t[0]])
                         .normalized();
      probes.push_back({(m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f, n});
      for (int k = 0; k < 3; ++k) {
        const auto key = std::minmax(t[k], t[(k + 1) % 3]);
        auto it = edge_sum.find(key);
        if (it == edge_sum.end())
          edge_sum[key] = n;
        else
          it->second += n;
      }
    }
    for (const auto& [e, n] : edge_sum)
      probes.push_back({0.5f * (m.positions[e.first] + m.positions[e.second]), n.normalized()});
    int failures = 0, checked = 0;
    for (std::size_t i = 0; i < probes.size(); i += kDivisor)
      for (const float eps : {1e-4f, -1e-4f, 3e-6f, -3e-6f}) {
        const auto& [p, n] = probes[i];
        const Vec3 q = p + eps * n;
        MeshContact c;
        ASSERT_TRUE(tm.bvh.closestToPoint(q, kInf, c));
        if (c.distance <= 1e-6f) continue;
        ++checked;
        const bool parity = parityFor(m, q, c.inside);
        if (parity != c.inside && ++failures <= 5)
          ADD_FAILURE() << name << ": probe " << p.transpose() << " eps " << eps << " parity "
                        << parity << " " << describe(c);
        // along the inward direction at a smooth surface: inside; outward: outside
        if (eps < 0 && !c.inside && std::string(name) == "head" && ++failures <= 5)
          ADD_FAILURE() << name << ": just inside " << p.transpose() << " reads outside";
      }
    EXPECT_EQ(failures, 0) << name;
    std::printf("[ features ] %s: %zu probes, %d signs checked\n", name, probes.size(), checked);
  }
}

// ---------------------------------------------------------------------------------------
// the contract

TEST(MeshBvhContract, HintsNeverChangeResults) {
  const TestMesh& tm = meshNamed("head");
  Gen g(51);
  int failures = 0;
  const int ntri = tm.bvh.triangleCount();
  for (int i = 0; i < 10000 / kDivisor; ++i) {
    const float bound = g.chance(0.5f) ? kInf : g.logUni(1e-4f, 0.05f);
    const Vec3 p = g.point(tm.mesh);
    const auto s = g.segment(tm.mesh);
    const RectSSV r = g.rect(tm.mesh);
    MeshContact p0, s0, r0;
    const bool hp = tm.bvh.closestToPoint(p, bound, p0);
    const bool hs = tm.bvh.closestToSegment(s.first, s.second, bound, s0);
    const bool hr = i % 5 == 0 && tm.bvh.closestToRectangle(r, bound, r0);
    // hints: none, random, out of range, the answer itself, its neighbour in index order
    for (const int hint : {-1, g.index(ntri), ntri + 3, -9, p0.triangle, s0.triangle,
                           std::min(ntri - 1, std::max(0, p0.triangle + 1))}) {
      MeshContact c;
      if (tm.bvh.closestToPoint(p, bound, c, hint) != hp || (hp && !sameContact(c, p0)))
        if (++failures <= 5) ADD_FAILURE() << "point case " << i << " hint " << hint;
      if (tm.bvh.closestToSegment(s.first, s.second, bound, c, hint) != hs ||
          (hs && !sameContact(c, s0)))
        if (++failures <= 5) ADD_FAILURE() << "segment case " << i << " hint " << hint;
      if (i % 5 == 0 &&
          (tm.bvh.closestToRectangle(r, bound, c, hint) != hr || (hr && !sameContact(c, r0))))
        if (++failures <= 5) ADD_FAILURE() << "rectangle case " << i << " hint " << hint;
    }
  }
  EXPECT_EQ(failures, 0);
}

TEST(MeshBvhContract, SegmentClearanceBoundsTheDistanceFromBelow) {
  // the float-only clearance against the exact query: never above the exact distance,
  // short of it by at most twice the screen's allowance (1e-5 of the coordinates' size plus
  // 1e-4 of the segment's length each: here below 2e-5 m + 2.5e-4 of the length), found
  // whenever the exact query finds a triangle; random and grazing segments, any hint
  int cases = 0, found = 0, failures = 0;
  double worst = 0.0;
  for (const char* mesh : {"head", "box", "icosphere", "open head"}) {
    const TestMesh& tm = meshNamed(mesh);
    Gen g(61);
    const int ntri = tm.bvh.triangleCount();
    for (int i = 0; i < 2500 / kDivisor; ++i) {
      const auto s = i % 2 == 0 ? g.segment(tm.mesh) : makeGrazing(g, tm.mesh);
      const float bound = g.chance(0.3f) ? kInf : g.logUni(1e-4f, 0.05f);
      MeshContact exact, nearest;
      const bool has = tm.bvh.closestToSegment(s.first, s.second, bound, exact);
      ASSERT_TRUE(tm.bvh.closestToSegment(s.first, s.second, kInf, nearest));
      for (const int hint : {-1, g.index(ntri), nearest.triangle}) {
        float lower = -1.0f;
        int tri = -1;
        const bool got = tm.bvh.segmentClearance(s.first, s.second, bound, lower, tri, hint);
        ++cases;
        bool ok = !has || got;
        if (got) {
          ok = ok && lower >= 0.0f && lower <= nearest.distance && tri >= 0 && tri < ntri;
          if (has) worst = std::max(worst, static_cast<double>(exact.distance - lower));
          const float slack = 2e-5f + 2.5e-4f * (s.second - s.first).norm();
          ok = ok && (!has || exact.distance - lower <= slack);
          found += has;
        }
        if (!ok && ++failures <= 5)
          ADD_FAILURE() << mesh << " case " << i << " hint " << hint << ": exact " << has << " "
                        << exact.distance << ", clearance " << got << " " << lower;
      }
    }
  }
  std::printf("[ clearance ] %d cases, %d found, exact − clearance at most %.3g m\n", cases, found,
              worst);
  EXPECT_EQ(failures, 0);
  EXPECT_GE(cases, 4 * 3 * (2500 / kDivisor));
  EXPECT_GT(found, cases / 4);
}

TEST(MeshBvhContract, MaxDistanceIsHonoured) {
  const TestMesh& tm = meshNamed("head");
  Gen g(52);
  int failures = 0, inside_bound = 0, outside_bound = 0;
  for (int i = 0; i < 10000; ++i) {
    const Vec3 p = g.point(tm.mesh);
    const auto s = g.segment(tm.mesh);
    MeshContact pf, sf;
    ASSERT_TRUE(tm.bvh.closestToPoint(p, kInf, pf));
    ASSERT_TRUE(tm.bvh.closestToSegment(s.first, s.second, kInf, sf));
    // bounds around the true distance: just above, exactly at, just below, and 0
    for (const float bound : {pf.distance * 1.001f, pf.distance, pf.distance * 0.999f, 0.0f}) {
      MeshContact c;
      c.triangle = -5;
      const bool hit = tm.bvh.closestToPoint(p, bound, c, g.index(tm.bvh.triangleCount()));
      const bool want = pf.distance <= bound;
      (want ? inside_bound : outside_bound)++;
      if (hit != want || (hit && !sameContact(c, pf)) || (!hit && c.triangle != -5))
        if (++failures <= 5)
          ADD_FAILURE() << "point case " << i << " bound " << bound << " distance " << pf.distance;
    }
    for (const float bound : {sf.distance * 1.001f, sf.distance, sf.distance * 0.999f}) {
      MeshContact c;
      c.triangle = -5;
      const bool hit = tm.bvh.closestToSegment(s.first, s.second, bound, c);
      const bool want = sf.distance <= bound;
      if (hit != want || (hit && !sameContact(c, sf)) || (!hit && c.triangle != -5))
        if (++failures <= 5)
          ADD_FAILURE() << "segment case " << i << " bound " << bound << " distance "
                        << sf.distance;
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(inside_bound, 10000);
  EXPECT_GT(outside_bound, 10000);
  // a negative or NaN bound finds nothing
  MeshContact c;
  EXPECT_FALSE(tm.bvh.closestToPoint(Vec3(0, 0.1f, 0), -1.0f, c));
  EXPECT_FALSE(tm.bvh.closestToPoint(Vec3(0, 0.1f, 0), std::nanf(""), c));
}

TEST(MeshBvhContract, EmptyMeshFindsNothing) {
  MeshBvh bvh;
  EXPECT_TRUE(bvh.empty());
  bvh.build(TriangleMesh{});
  EXPECT_TRUE(bvh.empty());
  EXPECT_EQ(bvh.triangleCount(), 0);
  EXPECT_EQ(bvh.nodeCount(), 0);
  MeshContact c;
  c.triangle = -3;
  EXPECT_FALSE(bvh.closestToPoint(Vec3(0, 0, 0), kInf, c, 0));
  EXPECT_FALSE(bvh.closestToSegment(Vec3(0, 0, 0), Vec3(1, 0, 0), kInf, c, 5));
  EXPECT_FALSE(bvh.closestToRectangle(RectSSV{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 1, 1, 0}, kInf, c));
  EXPECT_EQ(c.triangle, -3);
  EXPECT_EQ(bvh.signedDistanceBruteForce(Vec3(0, 0, 0)), kInf);
  // vertices without triangles are an empty mesh too
  TriangleMesh points;
  points.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  bvh.build(points);
  EXPECT_TRUE(bvh.empty());
  EXPECT_FALSE(bvh.closestToPoint(Vec3(0, 0, 0), kInf, c));
}

// A mesh mixing good and zero-area triangles (collinear, two or three corners at one point,
// a triangle repeating a neighbour's edge): finite unit normals, distances equal to the
// reference, the same results as the brute force.
TEST(MeshBvhContract, DegenerateTrianglesAreSafe) {
  TriangleMesh m = boxMesh(Vec3(-0.05f, -0.05f, -0.05f), Vec3(0.05f, 0.05f, 0.05f), 1);
  const int n0 = m.vertexCount();
  m.positions.push_back(Vec3(0.1f, 0.0f, 0.0f));
  m.positions.push_back(Vec3(0.2f, 0.0f, 0.0f));
  m.positions.push_back(Vec3(0.3f, 0.0f, 0.0f));
  m.positions.push_back(Vec3(0.0f, 0.2f, 0.0f));
  m.triangles.emplace_back(n0, n0 + 1, n0 + 2);      // collinear
  m.triangles.emplace_back(n0 + 3, n0 + 3, n0 + 1);  // two corners at one point
  m.triangles.emplace_back(n0 + 3, n0 + 3, n0 + 3);  // a point
  m.triangles.emplace_back(0, 1, 1);                 // on a box corner
  MeshBvh bvh;
  bvh.build(m, 2);
  EXPECT_EQ(bvh.triangleCount(), m.triangleCount());
  Gen g(53);
  int failures = 0;
  for (int i = 0; i < 10000; ++i) {
    const Vec3 p = Vec3(g.uni(-0.1f, 0.35f), g.uni(-0.1f, 0.25f), g.uni(-0.1f, 0.1f));
    const Vec3 q = p + g.uni(0, 0.05f) * g.dir();
    MeshContact c, b;
    ASSERT_TRUE(bvh.closestToPoint(p, kInf, c));
    ASSERT_TRUE(bvh.closestToPointBruteForce(p, kInf, b));
    double ref = std::numeric_limits<double>::infinity();
    for (const auto& t : m.triangles)
      ref = std::min(ref, refPointTriangle(p.cast<double>(), m.positions[t[0]].cast<double>(),
                                           m.positions[t[1]].cast<double>(),
                                           m.positions[t[2]].cast<double>()));
    const bool ok = sameContact(c, b) && std::abs(c.distance - ref) <= kRefTol &&
                    c.normal.allFinite() && std::abs(c.normal.norm() - 1) < 1e-5f &&
                    c.on_mesh.allFinite();
    MeshContact s, sb;
    ASSERT_TRUE(bvh.closestToSegment(p, q, kInf, s));
    ASSERT_TRUE(bvh.closestToSegmentBruteForce(p, q, kInf, sb));
    const bool sok = sameContact(s, sb) && s.normal.allFinite() && std::isfinite(s.distance);
    if ((!ok || !sok) && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": " << describe(c) << " ref " << ref << " | "
                    << describe(s);
  }
  EXPECT_EQ(failures, 0);
}

TEST(MeshBvhContract, HierarchyShape) {
  const TestMesh& tm = meshNamed("head");
  EXPECT_EQ(tm.bvh.triangleCount(), tm.mesh.triangleCount());
  // a complete binary tree over ⌈ntri / leaf⌉ or more leaves
  constexpr int leaf = MeshBvh::kLeafTriangles;
  EXPECT_GE(tm.bvh.nodeCount(), 2 * ((tm.mesh.triangleCount() + leaf - 1) / leaf) - 1);
  EXPECT_EQ(tm.bvh.nodeCount() % 2, 1);
  // the top sphere holds every vertex
  const PointSSV& s = tm.bvh.boundingSphere();
  for (const Vec3& p : tm.mesh.positions) EXPECT_LE((p - s.p).norm(), s.r);
  EXPECT_LT(s.r, 0.2f);
  // one triangle per leaf works as well
  MeshBvh fine;
  fine.build(tm.mesh, 1);
  EXPECT_EQ(fine.nodeCount(), 2 * tm.mesh.triangleCount() - 1);
  Gen g(54);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p = g.point(tm.mesh);
    MeshContact a, b;
    ASSERT_TRUE(fine.closestToPoint(p, kInf, a));
    ASSERT_TRUE(tm.bvh.closestToPoint(p, kInf, b));
    EXPECT_TRUE(sameContact(a, b)) << i;
  }
}

// ---------------------------------------------------------------------------------------
// FCL as an independent oracle
//
// A segment with a small radius is an fcl::Capsule, a point with one an fcl::Sphere; the
// head mesh is an fcl::BVHModel<OBBRSS> (FCL's own hierarchy, with its own triangle
// distances: closed-form sphere–triangle, GJK for the capsule). Only separated cases (the
// shape clear of the mesh by 1e-4) are compared; FCL's distance plus the radius must equal
// ours. FCL runs in double: in float (OBBRSSf, libccd's GJK in float) it stops early now and
// then (by 7e-5 m on one case in 10,000, where FCL in double and a dense sampling agree with
// us to 3e-9).

constexpr float kCapsuleRadius = 1e-3f;

std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> fclHead() {
  static const auto model = [] {
    const TriangleMesh& m = meshNamed("head").mesh;
    std::vector<fcl::Vector3d> v;
    for (const Vec3& p : m.positions) v.push_back(p.cast<double>());
    std::vector<fcl::Triangle> t;
    for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
    auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    bvh->beginModel();
    bvh->addSubModel(v, t);
    bvh->endModel();
    return bvh;
  }();
  return model;
}

double fclDistance(const fcl::CollisionGeometryd& shape, const fcl::Transform3d& tf) {
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  request.distance_tolerance = 1e-10;
  fcl::DistanceResultd result;
  fcl::distance(fclHead().get(), fcl::Transform3d::Identity(), &shape, tf, request, result);
  return result.min_distance;
}

TEST(MeshBvhFcl, SegmentDistanceMatchesFcl) {
  const TestMesh& tm = meshNamed("head");
  Gen g(61);
  // our float output (its rounding ~1e-8 m here) against FCL's double GJK on the capsule's
  // round support (to 1e-10): differences up to 8e-8 m seen
  constexpr double kTol = 2e-7;
  int compared = 0, failures = 0;
  double worst = 0;
  for (int i = 0; compared < 10000 && i < 40000; ++i) {
    auto [a, b] = g.segment(tm.mesh);
    if ((b - a).norm() < 1e-4f) b = a + 1e-3f * g.dir();
    MeshContact c;
    ASSERT_TRUE(tm.bvh.closestToSegment(a, b, kInf, c));
    if (c.distance < kCapsuleRadius + 1e-4f) continue;
    const Vec3d d = (b - a).cast<double>();
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = 0.5 * (a + b).cast<double>();
    tf.linear() = Quatd::FromTwoVectors(Vec3d::UnitZ(), d).toRotationMatrix();
    const fcl::Capsuled capsule(kCapsuleRadius, d.norm());
    const double df = fclDistance(capsule, tf) + kCapsuleRadius;
    ++compared;
    const double err = std::abs(df - c.distance);
    worst = std::max(worst, err);
    if (err > kTol && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": bvh " << c.distance << " fcl " << df << " segment "
                    << a.transpose() << " | " << b.transpose();
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GE(compared, 10000);
  std::printf("[ fcl capsule ] %d distances compared, max difference %.3g m\n", compared, worst);
}

TEST(MeshBvhFcl, PointDistanceMatchesFcl) {
  const TestMesh& tm = meshNamed("head");
  Gen g(62);
  constexpr double kTol = 2e-7;  // closed-form sphere–triangle in FCL: 3e-8 seen
  int compared = 0, failures = 0;
  double worst = 0;
  for (int i = 0; compared < 10000 && i < 40000; ++i) {
    const Vec3 p = g.point(tm.mesh);
    MeshContact c;
    ASSERT_TRUE(tm.bvh.closestToPoint(p, kInf, c));
    if (c.distance < kCapsuleRadius + 1e-4f) continue;
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = p.cast<double>();
    const fcl::Sphered sphere(kCapsuleRadius);
    const double df = fclDistance(sphere, tf) + kCapsuleRadius;
    ++compared;
    const double err = std::abs(df - c.distance);
    worst = std::max(worst, err);
    if (err > kTol && ++failures <= 5)
      ADD_FAILURE() << "case " << i << ": bvh " << c.distance << " fcl " << df << " point "
                    << p.transpose();
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GE(compared, 10000);
  std::printf("[ fcl sphere ] %d distances compared, max difference %.3g m\n", compared, worst);
}

}  // namespace
}  // namespace hairlod::collide
