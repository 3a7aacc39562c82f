// Loop subdivision surfaces of strips and clusters as stencil tables (src/geom/surface.*),
// checked against OpenSubdiv's own level-by-level refinement.

#include "geom/surface.h"

#include <gtest/gtest.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/sdc/crease.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <utility>

#include "core/types.h"

namespace hairlod::geom {
namespace {

using namespace OpenSubdiv;

// structure-of-arrays points
struct Points {
  std::vector<float> x, y, z;
  explicit Points(int n = 0)
      : x(static_cast<std::size_t>(n)),
        y(static_cast<std::size_t>(n)),
        z(static_cast<std::size_t>(n)) {}
  Vec3 at(int i) const { return {x[i], y[i], z[i]}; }
  void set(int i, const Vec3& p) {
    x[i] = p.x();
    y[i] = p.y();
    z[i] = p.z();
  }
};

Points apply(const SurfaceTable& t, const Points& in) {
  Points out(t.vertexCount());
  applySurface(t, in.x.data(), in.y.data(), in.z.data(), out.x.data(), out.y.data(), out.z.data());
  return out;
}

Points randomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1.0f, 1.0f);
  Points p(n);
  for (int i = 0; i < n; ++i) p.set(i, Vec3(d(rng), d(rng), d(rng)));
  return p;
}

// a straight tube: regular rings of radius `radius`, counter-clockwise around +z
Points cylinder(int rows, int m, float radius, float spacing) {
  Points p(rows * m);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < m; ++c) {
      const double a = 2 * std::numbers::pi * c / m;
      p.set(r * m + c, Vec3(static_cast<float>(radius * std::cos(a)),
                            static_cast<float>(radius * std::sin(a)), spacing * r));
    }
  return p;
}

// the refiner the tables are built from, rebuilt here from the public control mesh
std::unique_ptr<Far::TopologyRefiner> referenceRefiner(const SurfaceControlMesh& mesh, int depth) {
  const int nface = static_cast<int>(mesh.triangles.size() / 3);
  const std::vector<int> per_face(static_cast<std::size_t>(nface), 3);
  const std::vector<Far::Index> verts(mesh.triangles.begin(), mesh.triangles.end());
  const std::vector<float> sharp(mesh.sharp_corners.size(), Sdc::Crease::SHARPNESS_INFINITE);
  Far::TopologyDescriptor desc;
  desc.numVertices = mesh.rows * mesh.cols;
  desc.numFaces = nface;
  desc.numVertsPerFace = per_face.data();
  desc.vertIndicesPerFace = verts.data();
  desc.numCorners = static_cast<int>(mesh.sharp_corners.size());
  desc.cornerVertexIndices = mesh.sharp_corners.data();
  desc.cornerWeights = sharp.data();
  Sdc::Options sdc;
  sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  std::unique_ptr<Far::TopologyRefiner> refiner(
      Factory::Create(desc, Factory::Options(Sdc::SCHEME_LOOP, sdc)));
  refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(depth));
  return refiner;
}

// a primvar for Far::PrimvarRefiner
struct Vertex {
  Vec3d p = Vec3d::Zero();
  void Clear(void* = nullptr) { p.setZero(); }
  void AddWithWeight(const Vertex& s, float w) { p += static_cast<double>(w) * s.p; }
};

struct Shape {
  SurfaceKind kind;
  int cols;
};
const Shape kShapes[] = {{SurfaceKind::Strip, 2},
                         {SurfaceKind::Cluster, 3},
                         {SurfaceKind::Cluster, 4},
                         {SurfaceKind::Cluster, 6}};

int expectedTriangles(SurfaceKind kind, int n, int m, int d) {
  return (kind == SurfaceKind::Strip ? 2 : 2 * m) * (n - 1) * (1 << (2 * d));
}

// strip: a (2^d + 1)-column grid; cluster: an (m·2^d + 1)-column grid, its last column
// being the duplicates of the first
int expectedVertices(SurfaceKind kind, int n, int m, int d) {
  const int across = (kind == SurfaceKind::Strip ? 1 : m) * (1 << d) + 1;
  return across * ((n - 1) * (1 << d) + 1);
}

Vec3 triangleNormal(const Points& p, const std::uint32_t* tri) {
  return (p.at(tri[1]) - p.at(tri[0])).cross(p.at(tri[2]) - p.at(tri[0]));
}

TEST(Surface, StencilsEqualDirectSubdivision) {
  unsigned seed = 1;
  for (const Shape& s : kShapes)
    for (int n : {2, 3, 8, 20})
      for (int d = 0; d <= 3; ++d) {
        const SurfaceTable t = buildSurfaceTable(s.kind, n, s.cols, d);
        const Points in = randomPoints(n * s.cols, seed++);
        const Points out = apply(t, in);

        // level by level with OpenSubdiv, in double
        auto refiner = referenceRefiner(buildSurfaceControlMesh(s.kind, n, s.cols), d);
        std::vector<Vertex> level(static_cast<std::size_t>(n * s.cols));
        for (int i = 0; i < n * s.cols; ++i) level[i].p = in.at(i).cast<double>();
        Far::PrimvarRefiner primvar(*refiner);
        for (int l = 1; l <= d; ++l) {
          std::vector<Vertex> next(static_cast<std::size_t>(refiner->GetLevel(l).GetNumVertices()));
          Vertex* dst = next.data();
          primvar.Interpolate(l, level.data(), dst);
          level = std::move(next);
        }
        ASSERT_EQ(t.refined_count, static_cast<int>(level.size()));
        for (int k = 0; k < t.refined_count; ++k)
          ASSERT_LT((out.at(k).cast<double>() - level[k].p).norm(), 1e-5)
              << "n " << n << " m " << s.cols << " depth " << d << " vertex " << k;
        // seam duplicates land on the vertex they copy
        for (int k = t.refined_count; k < t.vertexCount(); ++k)
          ASSERT_EQ(out.at(k), out.at(t.seam_source[k - t.refined_count]));

        // the refined level's triangles, seam duplicates mapped back
        const Far::TopologyLevel& last = refiner->GetLevel(d);
        ASSERT_EQ(t.triangleCount(), last.GetNumFaces());
        for (int f = 0; f < last.GetNumFaces(); ++f)
          for (int j = 0; j < 3; ++j) {
            int k = static_cast<int>(t.triangles[3 * f + j]);
            if (k >= t.refined_count) k = t.seam_source[k - t.refined_count];
            ASSERT_EQ(k, last.GetFaceVertices(f)[j]);
          }
      }
}

TEST(Surface, CountsQuadrupleTrianglesPerLevel) {
  for (const Shape& s : kShapes)
    for (int n : {2, 3, 8, 20})
      for (int d = 0; d <= kMaxSurfaceDepth; ++d) {
        const SurfaceTable t = buildSurfaceTable(s.kind, n, s.cols, d);
        EXPECT_EQ(t.triangleCount(), expectedTriangles(s.kind, n, s.cols, d));
        EXPECT_EQ(t.vertexCount(), expectedVertices(s.kind, n, s.cols, d));
        // duplicates: one per refined row, i.e. the refined grid's column 0
        const int dup = s.kind == SurfaceKind::Strip ? 0 : (n - 1) * (1 << d) + 1;
        EXPECT_EQ(t.vertexCount() - t.refined_count, dup);
        EXPECT_EQ(static_cast<int>(t.seam_source.size()), dup);
        EXPECT_EQ(t.control_count, n * s.cols);
        EXPECT_EQ(static_cast<int>(t.u.size()), t.vertexCount());
        EXPECT_EQ(static_cast<int>(t.v.size()), t.vertexCount());
        for (std::uint32_t i : t.triangles)
          ASSERT_LT(i, static_cast<std::uint32_t>(t.vertexCount()));
      }
}

TEST(Surface, DepthZeroIsTheControlMesh) {
  for (const Shape& s : kShapes) {
    const SurfaceTable t = buildSurfaceTable(s.kind, 5, s.cols, 0);
    const Points in = randomPoints(5 * s.cols, 7);
    const Points out = apply(t, in);
    for (int i = 0; i < t.control_count; ++i) EXPECT_EQ(out.at(i), in.at(i));
    // the control triangles, with the cluster's seam corners moved to duplicates
    std::vector<std::uint32_t> tris = t.triangles;
    for (std::uint32_t& k : tris)
      if (static_cast<int>(k) >= t.refined_count)
        k = static_cast<std::uint32_t>(t.seam_source[k - t.refined_count]);
    EXPECT_EQ(tris, buildSurfaceControlMesh(s.kind, 5, s.cols).triangles);
  }
}

TEST(Surface, PlanarStripStaysPlanar) {
  // random points of the plane through o spanned by a, b
  const Vec3 o(0.1f, 0.2f, -0.3f), a(1, 0.5f, 0.2f), b(-0.3f, 0.2f, 1);
  const Vec3 normal = a.cross(b).normalized();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(-1.0f, 1.0f);
  Points in(2 * 12);
  for (int i = 0; i < 24; ++i) in.set(i, o + d(rng) * a + d(rng) * b);
  for (int depth = 1; depth <= kMaxSurfaceDepth; ++depth) {
    const Points out = apply(buildSurfaceTable(SurfaceKind::Strip, 12, 2, depth), in);
    for (int k = 0; k < static_cast<int>(out.x.size()); ++k)
      ASSERT_LT(std::abs((out.at(k) - o).dot(normal)), 1e-5f) << depth << " " << k;
  }
}

TEST(Surface, StraightCylinderStaysBetweenItsBounds) {
  // Control points that depend only on the column make every Loop rule of this grid the
  // cubic B-spline rule around the ring (vertex 1/8 6/8 1/8, edge 1/2 1/2), so each refined
  // ring is the B-spline refinement of the m-gon. Corner cutting keeps it inside the
  // polygon (radius ≤ R) and outside its convex limit curve, whose smallest radius is at
  // an edge's middle: (P₋₁ + 23 P₀ + 23 P₁ + P₂) / 48, i.e. R (46 cos(π/m) + 2 cos(3π/m)) / 48.
  for (int m : {3, 4, 6, 8}) {
    const double lower =
        (46 * std::cos(std::numbers::pi / m) + 2 * std::cos(3 * std::numbers::pi / m)) / 48;
    const Points in = cylinder(10, m, 1.0f, 0.3f);
    for (int d = 1; d <= kMaxSurfaceDepth; ++d) {
      const Points out = apply(buildSurfaceTable(SurfaceKind::Cluster, 10, m, d), in);
      for (int k = 0; k < static_cast<int>(out.x.size()); ++k) {
        const double r = std::hypot(out.x[k], out.y[k]);
        ASSERT_LE(r, 1 + 1e-5) << m << " " << d << " " << k;
        ASSERT_GE(r, lower - 1e-5) << m << " " << d << " " << k;
      }
    }
  }
}

TEST(Surface, StripCornersAreInterpolated) {
  const int n = 9;
  const Points in = randomPoints(2 * n, 11);
  for (int d = 0; d <= kMaxSurfaceDepth; ++d) {
    const SurfaceTable t = buildSurfaceTable(SurfaceKind::Strip, n, 2, d);
    const Points out = apply(t, in);
    for (int c : {0, 1, 2 * n - 2, 2 * n - 1}) {
      EXPECT_LT((out.at(c) - in.at(c)).norm(), 1e-6f) << d << " " << c;
      EXPECT_EQ(t.u[c], c < 2 ? 0.0f : 1.0f);
      EXPECT_EQ(t.v[c], static_cast<float>(c % 2));
    }
  }
}

TEST(Surface, WeightsSumToOneAndTextureCoordinatesStayInRange) {
  for (const Shape& s : kShapes)
    for (int d = 0; d <= kMaxSurfaceDepth; ++d) {
      const SurfaceTable t = buildSurfaceTable(s.kind, 8, s.cols, d);
      for (int k = 0; k < t.vertexCount(); ++k) {
        float sum = 0;
        for (int e = t.offset[k]; e < t.offset[k + 1]; ++e) {
          EXPECT_GT(t.weight[e], 0.0f);  // Loop's weights are positive
          sum += t.weight[e];
        }
        ASSERT_NEAR(sum, 1.0f, 1e-5f) << k;
        EXPECT_GE(t.u[k], 0.0f);
        EXPECT_LE(t.u[k], 1.0f);
        if (k < t.refined_count) {
          EXPECT_GE(t.v[k], 0.0f);
          EXPECT_LE(t.v[k], s.kind == SurfaceKind::Strip ? 1.0f : 1.0f - 1e-5f);
        } else {  // seam duplicates copy the first column, at v = 0, to v = 1
          EXPECT_EQ(t.v[k], 1.0f);
        }
      }
    }
}

TEST(Surface, TextureCoordinateVIsContinuousInsideTriangles) {
  // a triangle spans one refined grid column: 1/2^d across the strip, ~1/(m·2^d) around the
  // tube (exactly at depth ≤ 1; the angles of deeper B-spline refinements drift a little)
  for (const Shape& s : kShapes)
    for (int d = 0; d <= kMaxSurfaceDepth; ++d) {
      const SurfaceTable t = buildSurfaceTable(s.kind, 6, s.cols, d);
      const float column =
          1.0f / static_cast<float>((s.kind == SurfaceKind::Strip ? 1 : s.cols) * (1 << d));
      float widest = 0;
      for (int f = 0; f < t.triangleCount(); ++f) {
        const std::uint32_t* tri = &t.triangles[3 * f];
        const auto [lo, hi] = std::minmax({t.v[tri[0]], t.v[tri[1]], t.v[tri[2]]});
        widest = std::max(widest, hi - lo);
      }
      EXPECT_LE(widest, 1.25f * column) << s.cols << " " << d;
      EXPECT_GE(widest, 0.75f * column) << s.cols << " " << d;
    }
}

// the refined vertices along control edge (a, b), from a to b, at level `depth`
void refinedEdge(const Far::TopologyRefiner& refiner, int level, int depth, int a, int b,
                 std::vector<int>& chain) {
  if (level == depth) {
    if (chain.empty() || chain.back() != a) chain.push_back(a);
    chain.push_back(b);
    return;
  }
  const Far::TopologyLevel& l = refiner.GetLevel(level);
  const int mid = l.GetEdgeChildVertex(l.FindEdge(a, b));
  refinedEdge(refiner, level + 1, depth, l.GetVertexChildVertex(a), mid, chain);
  refinedEdge(refiner, level + 1, depth, mid, l.GetVertexChildVertex(b), chain);
}

TEST(Surface, UIncreasesAlongEveryRefinedControlColumn) {
  // on the strip, columns 0 and 1 are the refined boundary curves
  for (const Shape& s : kShapes)
    for (int d = 0; d <= 3; ++d) {
      const int n = 7;
      const SurfaceTable t = buildSurfaceTable(s.kind, n, s.cols, d);
      auto refiner = referenceRefiner(buildSurfaceControlMesh(s.kind, n, s.cols), d);
      for (int c = 0; c < s.cols; ++c) {
        std::vector<int> chain;
        for (int r = 0; r + 1 < n; ++r)
          refinedEdge(*refiner, 0, d, r * s.cols + c, (r + 1) * s.cols + c, chain);
        ASSERT_EQ(static_cast<int>(chain.size()), (n - 1) * (1 << d) + 1);
        EXPECT_EQ(t.u[chain.front()], 0.0f);
        EXPECT_EQ(t.u[chain.back()], 1.0f);
        for (std::size_t i = 1; i < chain.size(); ++i)
          EXPECT_GT(t.u[chain[i]], t.u[chain[i - 1]]) << s.cols << " " << d << " " << c;
      }
    }
}

// every interior edge is walked once each way: the triangles are consistently oriented
void expectConsistentlyOriented(const SurfaceTable& t) {
  std::map<std::pair<int, int>, int> directed;
  auto base = [&](std::uint32_t k) {
    const int i = static_cast<int>(k);
    return i < t.refined_count ? i : t.seam_source[i - t.refined_count];
  };
  for (int f = 0; f < t.triangleCount(); ++f)
    for (int j = 0; j < 3; ++j)
      ++directed[{base(t.triangles[3 * f + j]), base(t.triangles[3 * f + (j + 1) % 3])}];
  for (const auto& [edge, count] : directed) ASSERT_EQ(count, 1);
}

TEST(Surface, TubeNormalsPointOutwardAndStripNormalsAgree) {
  for (int m : {3, 4, 6, 8})
    for (int d = 0; d <= 3; ++d) {
      const SurfaceTable t = buildSurfaceTable(SurfaceKind::Cluster, 6, m, d);
      expectConsistentlyOriented(t);
      const Points out = apply(t, cylinder(6, m, 1.0f, 0.2f));
      for (int f = 0; f < t.triangleCount(); ++f) {
        const std::uint32_t* tri = &t.triangles[3 * f];
        Vec3 radial = out.at(tri[0]) + out.at(tri[1]) + out.at(tri[2]);
        radial.z() = 0;
        ASSERT_GT(triangleNormal(out, tri).normalized().dot(radial.normalized()), 0.3f)
            << m << " " << d << " " << f;
      }
    }
  // strip in the xz plane, left at x = 0, right at x = 1, rows along +z: across × along = −y
  Points in(2 * 6);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 2; ++c) in.set(2 * r + c, Vec3(static_cast<float>(c), 0, 0.3f * r));
  for (int d = 0; d <= 3; ++d) {
    const SurfaceTable t = buildSurfaceTable(SurfaceKind::Strip, 6, 2, d);
    expectConsistentlyOriented(t);
    const Points out = apply(t, in);
    for (int f = 0; f < t.triangleCount(); ++f)
      ASSERT_GT(triangleNormal(out, &t.triangles[3 * f]).normalized().dot(Vec3(0, -1, 0)), 0.999f);
  }
}

TEST(Surface, BadSizesThrow) {
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Strip, 1, 2, 1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Cluster, 1, 4, 1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Strip, 4, 3, 1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Strip, 4, 1, 1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Cluster, 4, 2, 1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Cluster, 4, 4, -1), std::invalid_argument);
  EXPECT_THROW(buildSurfaceTable(SurfaceKind::Cluster, 4, 4, kMaxSurfaceDepth + 1),
               std::invalid_argument);
  EXPECT_THROW(buildSurfaceControlMesh(SurfaceKind::Cluster, 4, 2), std::invalid_argument);
  SurfaceLibrary lib;
  EXPECT_THROW(lib.add(SurfaceKind::Cluster, 4, 4, kMaxSurfaceDepth + 1), std::invalid_argument);
  EXPECT_EQ(lib.size(), 0);  // nothing half-built
}

TEST(SurfaceLibrary, FindsWhatWasAddedAndNothingElse) {
  SurfaceLibrary lib;
  lib.add(SurfaceKind::Cluster, 8, 6, 2);
  lib.add(SurfaceKind::Strip, 8, 2, 1);
  const SurfaceTable* first = lib.find(SurfaceKind::Cluster, 8, 6, 1);
  lib.add(SurfaceKind::Cluster, 8, 6, 3);  // extends; depths 0..2 are kept
  lib.add(SurfaceKind::Cluster, 5, 4, 0);
  EXPECT_EQ(lib.size(), 4 + 2 + 1);
  EXPECT_EQ(lib.find(SurfaceKind::Cluster, 8, 6, 1), first);  // still valid
  for (int d = 0; d <= 3; ++d) {
    const SurfaceTable* t = lib.find(SurfaceKind::Cluster, 8, 6, d);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(t->kind, SurfaceKind::Cluster);
    EXPECT_EQ(t->rows, 8);
    EXPECT_EQ(t->cols, 6);
    EXPECT_EQ(t->depth, d);
    EXPECT_EQ(t->vertexCount(), expectedVertices(SurfaceKind::Cluster, 8, 6, d));
  }
  ASSERT_NE(lib.find(SurfaceKind::Strip, 8, 2, 1), nullptr);
  EXPECT_EQ(lib.find(SurfaceKind::Strip, 8, 2, 1)->kind, SurfaceKind::Strip);
  EXPECT_EQ(lib.find(SurfaceKind::Strip, 8, 2, 2), nullptr);
  EXPECT_EQ(lib.find(SurfaceKind::Cluster, 8, 6, 4), nullptr);
  EXPECT_EQ(lib.find(SurfaceKind::Cluster, 8, 4, 0), nullptr);
  EXPECT_EQ(lib.find(SurfaceKind::Cluster, 5, 4, 1), nullptr);
  EXPECT_EQ(lib.find(SurfaceKind::Strip, 8, 6, 0), nullptr);
}

}  // namespace
}  // namespace hairlod::geom
