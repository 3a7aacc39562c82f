// The built-in collision meshes as solids (src/style/head.*): the head and the shoulders are
// closed, consistently oriented 2-manifolds (so that inside and outside are told by
// pseudo-normals), enclose a positive volume (counter-clockwise outside), have no degenerate
// triangles and do not cut through themselves; the head's cranium is exactly the first
// triangles of the full latitude-longitude ellipsoid (the scalp the roots are sampled on).

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "style/head.h"

namespace hairlod::style {
namespace {

struct Topology {
  int edges = 0;
  int bad_edges = 0;     // not used exactly once in each direction
  int bad_vertices = 0;  // whose triangles do not form one fan around them
  int unused_vertices = 0;
};

// Every directed edge once and its reverse once (two triangles per edge, opposite
// orientation); around every vertex the triangles chain into a single closed fan.
Topology topology(const TriangleMesh& m) {
  Topology out;
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    const auto rev = directed.find({e.second, e.first});
    if (n != 1 || rev == directed.end() || rev->second != 1) ++out.bad_edges;
    if (e.first < e.second) ++out.edges;
  }
  // the link of each vertex: next corner → following corner, one cycle through all of them
  std::vector<std::map<int, int>> link(static_cast<std::size_t>(m.vertexCount()));
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) link[t[k]][t[(k + 1) % 3]] = t[(k + 2) % 3];
  for (const auto& l : link) {
    if (l.empty()) {
      ++out.unused_vertices;
      continue;
    }
    int at = l.begin()->first, steps = 0;
    do {
      const auto it = l.find(at);
      if (it == l.end()) break;
      at = it->second;
      ++steps;
    } while (at != l.begin()->first && steps <= static_cast<int>(l.size()));
    if (at != l.begin()->first || steps != static_cast<int>(l.size())) ++out.bad_vertices;
  }
  return out;
}

// The volume enclosed, by the divergence theorem: positive for counter-clockwise outside.
double volume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.positions[t[0]].cast<double>().dot(
             m.positions[t[1]].cast<double>().cross(m.positions[t[2]].cast<double>())) /
         6.0;
  return v;
}

// The smallest triangle area and the smallest angle (degrees).
std::pair<double, double> worstTriangle(const TriangleMesh& m) {
  double area = 1e300, angle = 180.0;
  for (const auto& t : m.triangles) {
    const Vec3d p[3] = {m.positions[t[0]].cast<double>(), m.positions[t[1]].cast<double>(),
                        m.positions[t[2]].cast<double>()};
    area = std::min(area, 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm());
    for (int k = 0; k < 3; ++k) {
      const Vec3d a = p[(k + 1) % 3] - p[k], b = p[(k + 2) % 3] - p[k];
      angle = std::min(angle, radToDeg(std::atan2(a.cross(b).norm(), a.dot(b))));
    }
  }
  return {area, angle};
}

// Whether segment p–q crosses triangle abc (proper crossing, in double).
bool segmentCrossesTriangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b,
                            const Vec3d& c) {
  const Vec3d n = (b - a).cross(c - a);
  const double hp = (p - a).dot(n), hq = (q - a).dot(n);
  if ((hp > 0) == (hq > 0) || hp == 0 || hq == 0) return false;
  const Vec3d x = p + hp / (hp - hq) * (q - p);
  return (b - a).cross(x - a).dot(n) > 0 && (c - b).cross(x - b).dot(n) > 0 &&
         (a - c).cross(x - c).dot(n) > 0;
}

// Pairs of triangles sharing no vertex that cut through each other (an edge of one crossing
// the other), found with a bounding-box filter.
int selfIntersections(const TriangleMesh& m) {
  const int n = m.triangleCount();
  std::vector<Vec3> lo(static_cast<std::size_t>(n)), hi(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto& t = m.triangles[i];
    lo[i] = m.positions[t[0]].cwiseMin(m.positions[t[1]]).cwiseMin(m.positions[t[2]]);
    hi[i] = m.positions[t[0]].cwiseMax(m.positions[t[1]]).cwiseMax(m.positions[t[2]]);
  }
  int found = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      if ((lo[i].array() > hi[j].array()).any() || (lo[j].array() > hi[i].array()).any()) continue;
      const auto &s = m.triangles[i], &t = m.triangles[j];
      bool shared = false;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) shared = shared || s[a] == t[b];
      if (shared) continue;
      auto crosses = [&](const Eigen::Vector3i& e, const Eigen::Vector3i& f) {
        for (int k = 0; k < 3; ++k)
          if (segmentCrossesTriangle(
                  m.positions[e[k]].cast<double>(), m.positions[e[(k + 1) % 3]].cast<double>(),
                  m.positions[f[0]].cast<double>(), m.positions[f[1]].cast<double>(),
                  m.positions[f[2]].cast<double>()))
            return true;
        return false;
      };
      found += crosses(s, t) || crosses(t, s);
    }
  return found;
}

void expectClosedSolid(const TriangleMesh& m, const char* what) {
  const Topology top = topology(m);
  EXPECT_EQ(top.bad_edges, 0) << what;
  EXPECT_EQ(top.bad_vertices, 0) << what;
  EXPECT_EQ(top.unused_vertices, 0) << what;
  // a sphere: V − E + F = 2
  EXPECT_EQ(m.vertexCount() - top.edges + m.triangleCount(), 2) << what;
  EXPECT_GT(volume(m), 0.0) << what;
  const auto [area, angle] = worstTriangle(m);
  EXPECT_GT(area, 1e-8) << what << ": a (nearly) degenerate triangle";
  EXPECT_GT(angle, 1.0) << what << ": a sliver";
  EXPECT_EQ(selfIntersections(m), 0) << what;
  ASSERT_EQ(m.normals.size(), m.positions.size()) << what;
  for (const Vec3& n : m.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-5f) << what;
}

TEST(HeadMesh, BuiltInHeadIsAClosedManifoldSolid) {
  expectClosedSolid(proceduralHead(), "head");
  // other resolutions too, including rings that are not multiples of 4
  for (int rings : {4, 6, 8, 10, 13}) {
    SCOPED_TRACE(rings);
    expectClosedSolid(proceduralHead(rings), "head");
  }
}

TEST(HeadMesh, VolumeIsTheCraniumCapAndTheNeck) {
  // the ellipsoid's volume above latitude −45° (the cap of a unit sphere above height −√½,
  // scaled by the radii) plus the neck below it and the collar: within 5 % of the sum of the
  // cap and the neck tube from the −45° plane down
  const double r3 = static_cast<double>(kCraniumRadii.prod());
  const double h = 1.0 + std::sqrt(0.5);  // cap height on the unit sphere
  const double cap = kPi * h * h * (3.0 - h) / 3.0 * r3;
  // (the tube down to a radius above the bottom, then a hemisphere)
  const double neck = kPi * 0.052 * 0.052 * (0.22 - 0.052 - 0.090 * std::sqrt(0.5)) +
                      2.0 / 3.0 * kPi * 0.052 * 0.052 * 0.052;
  const double v = volume(proceduralHead());
  EXPECT_NEAR(v, cap + neck, 0.05 * (cap + neck)) << "cap " << cap << " neck " << neck;
}

TEST(HeadMesh, CraniumIsTheFullEllipsoidsFirstTriangles) {
  // the full lat-long ellipsoid, as proceduralHead made it before the neck was joined
  const int rings = 32, seg = 64;
  std::vector<Vec3> full;
  for (int i = 0; i <= rings; ++i) {
    const double lat = kPi * (0.5 - static_cast<double>(i) / rings);
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      const Vec3d dir(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
      full.push_back(dir.cast<float>().cwiseProduct(kCraniumRadii));
    }
  }
  std::vector<std::array<Vec3, 3>> tris;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = i * seg + j, b = (i + 1) * seg + j, c = (i + 1) * seg + (j + 1) % seg,
                d = i * seg + (j + 1) % seg;
      if (i > 0) tris.push_back({full[a], full[b], full[d]});
      if (i < rings - 1) tris.push_back({full[d], full[b], full[c]});
    }
  const TriangleMesh m = proceduralHead();
  const int cranium = seg * (2 * craniumLastRow(rings) - 1);
  ASSERT_EQ(craniumLastRow(rings), 24);  // latitude −45°
  int exact = 0;
  for (int t = 0; t < cranium; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.positions[m.triangles[t][k]];
      const Vec3& q = tris[t][k];
      // the pole is one vertex now; the full grid's 64 pole copies differ in the 18th digit
      ASSERT_LE((p - q).norm(), p.y() == kCraniumRadii.y() ? 1e-15f : 0.0f) << t << " " << k;
      exact += p == q;
    }
  EXPECT_GE(exact, 3 * cranium - 64);
  // and nothing after them lies above latitude −45° + the collar's drop: no new scalp
  const float ring_y = static_cast<float>(kCraniumRadii.y() * std::sin(-kPi / 4));
  for (int t = cranium; t < m.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_LE(m.positions[m.triangles[t][k]].y(), ring_y + 1e-6f);
}

TEST(HeadMesh, CollarFacesDownAndNeckStartsInsideTheLastRing) {
  const TriangleMesh m = proceduralHead();
  const int seg = 64;
  const int collar = seg * (2 * craniumLastRow(32) - 1);
  for (int t = collar; t < collar + 2 * seg; ++t) {
    const auto& tri = m.triangles[t];
    const Vec3 n = (m.positions[tri[1]] - m.positions[tri[0]])
                       .cross(m.positions[tri[2]] - m.positions[tri[0]]);
    EXPECT_LT(n.y(), 0.0f) << "collar triangle " << t;
  }
  // the neck's top ring lies below the −45° ring and inside it seen from above, so that the
  // collar band between them turns inward without folding
  const int neck_top = 1 + craniumLastRow(32) * seg;
  const float c45 = static_cast<float>(std::sqrt(0.5));
  for (int j = 0; j < seg; ++j) {
    const Vec3& p = m.positions[neck_top + j];
    EXPECT_LT(std::hypot(p.x() / (c45 * kCraniumRadii.x()), p.z() / (c45 * kCraniumRadii.z())),
              1.0f);
    EXPECT_LT(p.y(), -c45 * kCraniumRadii.y() - 0.01f);
  }
  Vec3 lo, hi;
  ASSERT_TRUE(m.bounds(lo, hi));
  EXPECT_FLOAT_EQ(lo.y(), -0.22f);
}

TEST(ShouldersMesh, IsAClosedConvexSolidUnderTheNeck) {
  const TriangleMesh m = proceduralShoulders();
  expectClosedSolid(m, "shoulders");
  EXPECT_GE(m.triangleCount(), 1000);
  EXPECT_LE(m.triangleCount(), 2000);
  Vec3 lo, hi;
  ASSERT_TRUE(m.bounds(lo, hi));
  EXPECT_NEAR(lo.x(), -0.20f, 1e-3f);
  EXPECT_NEAR(hi.x(), 0.20f, 1e-3f);
  EXPECT_NEAR(lo.y(), -0.40f, 1e-3f);
  EXPECT_NEAR(hi.y(), -0.21f, 1e-3f);
  // convex: every vertex on or behind every face's plane
  int outside = 0;
  for (const auto& t : m.triangles) {
    const Vec3d a = m.positions[t[0]].cast<double>();
    const Vec3d n = (m.positions[t[1]].cast<double>() - a)
                        .cross(m.positions[t[2]].cast<double>() - a)
                        .normalized();
    for (const Vec3& p : m.positions) outside += (p.cast<double>() - a).dot(n) > 1e-7;
  }
  EXPECT_EQ(outside, 0);
  // the bottom ring of the built-in neck (y = −0.22) is inside it
  const TriangleMesh head = proceduralHead();
  for (int v = head.vertexCount() - 1 - 64; v < head.vertexCount(); ++v) {
    const Vec3d p = head.positions[v].cast<double>();
    for (const auto& t : m.triangles) {
      const Vec3d a = m.positions[t[0]].cast<double>();
      const Vec3d n =
          (m.positions[t[1]].cast<double>() - a).cross(m.positions[t[2]].cast<double>() - a);
      ASSERT_LT((p - a).dot(n), 0.0) << "neck vertex " << v << " is outside the shoulders";
    }
  }
}

TEST(BuildHead, BodyFromTheScene) {
  HeadDesc desc;
  // none by default
  EXPECT_TRUE(buildHead(desc, nullptr).body.positions.empty());
  // the built-in shoulders, scaled and offset
  BodyDesc body;
  body.mesh = kBuiltInShoulders;
  body.scale = 2.0f;
  body.offset = Vec3(0.0f, 0.1f, 0.0f);
  const Head h = buildHead(desc, nullptr, body);
  const TriangleMesh s = proceduralShoulders();
  ASSERT_EQ(h.body.vertexCount(), s.vertexCount());
  ASSERT_EQ(h.body.normals.size(), h.body.positions.size());
  for (int v = 0; v < s.vertexCount(); ++v)
    EXPECT_EQ(h.body.positions[v], s.positions[v] * 2.0f + Vec3(0.0f, 0.1f, 0.0f));
  // an OBJ mesh as given (the app scales and offsets it), normals computed when missing
  TriangleMesh obj;
  obj.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  obj.triangles = {Eigen::Vector3i(0, 1, 2)};
  body.mesh = "torso.obj";
  const Head o = buildHead(desc, nullptr, body, &obj);
  EXPECT_EQ(o.body.positions, obj.positions);
  ASSERT_EQ(o.body.normals.size(), 3u);
  EXPECT_EQ(o.body.normals[0], Vec3(0, 0, 1));
  // an OBJ path without its mesh gives no body
  EXPECT_TRUE(buildHead(desc, nullptr, body).body.positions.empty());
}

}  // namespace
}  // namespace hairlod::style
