#include "geom/surface.h"

#include <opensubdiv/far/stencilTable.h>
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <opensubdiv/sdc/crease.h>
#include <opensubdiv/sdc/options.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hairlod::geom {
namespace {

using namespace OpenSubdiv;

void checkSizes(SurfaceKind kind, int rows, int cols) {
  if (rows < 2) throw std::invalid_argument("surface: need rows >= 2");
  if (kind == SurfaceKind::Strip && cols != 2)
    throw std::invalid_argument("surface: a strip needs cols == 2");
  if (kind == SurfaceKind::Cluster && cols < 3)
    throw std::invalid_argument("surface: a cluster needs cols >= 3");
}

std::unique_ptr<Far::TopologyRefiner> createRefiner(const SurfaceControlMesh& mesh) {
  const int nface = static_cast<int>(mesh.triangles.size() / 3);
  const std::vector<int> verts_per_face(static_cast<std::size_t>(nface), 3);
  const std::vector<Far::Index> face_verts(mesh.triangles.begin(), mesh.triangles.end());
  const std::vector<float> corner_weights(mesh.sharp_corners.size(),
                                          Sdc::Crease::SHARPNESS_INFINITE);

  Far::TopologyDescriptor desc;
  desc.numVertices = mesh.rows * mesh.cols;
  desc.numFaces = nface;
  desc.numVertsPerFace = verts_per_face.data();
  desc.vertIndicesPerFace = face_verts.data();
  desc.numCorners = static_cast<int>(mesh.sharp_corners.size());
  desc.cornerVertexIndices = mesh.sharp_corners.data();
  desc.cornerWeights = corner_weights.data();

  Sdc::Options sdc;
  sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  std::unique_ptr<Far::TopologyRefiner> refiner(
      Factory::Create(desc, Factory::Options(Sdc::SCHEME_LOOP, sdc)));
  if (!refiner) throw std::runtime_error("surface: OpenSubdiv rejected the control mesh");
  return refiner;
}

// the cluster's v of one stencil: the angle of the weighted ring directions, in [0, 1)
float ringParameter(const int* src, const float* w, int count, int cols) {
  double c = 0, s = 0;
  for (int e = 0; e < count; ++e) {
    const double a = 2 * std::numbers::pi * (src[e] % cols) / cols;
    c += w[e] * std::cos(a);
    s += w[e] * std::sin(a);
  }
  double v = std::atan2(s, c) / (2 * std::numbers::pi);
  if (v < 0) v += 1;
  // column 0's children come out at ±rounding: put them on the seam's v = 0 side
  if (v > 1 - 1e-5) v = 0;
  return static_cast<float>(v);
}

}  // namespace

SurfaceControlMesh buildSurfaceControlMesh(SurfaceKind kind, int rows, int cols) {
  checkSizes(kind, rows, cols);
  SurfaceControlMesh mesh;
  mesh.kind = kind;
  mesh.rows = rows;
  mesh.cols = cols;
  // quads between columns c and c+1; the tube also closes column m-1 onto column 0
  const int quads_across = kind == SurfaceKind::Strip ? 1 : cols;
  auto at = [cols](int r, int c) { return static_cast<std::uint32_t>(r * cols + c % cols); };
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c < quads_across; ++c) {
      const std::uint32_t a = at(r, c), b = at(r, c + 1), d = at(r + 1, c + 1), e = at(r + 1, c);
      mesh.triangles.insert(mesh.triangles.end(), {a, b, d, a, d, e});
    }
  if (kind == SurfaceKind::Strip) mesh.sharp_corners = {0, 1, 2 * (rows - 1), 2 * (rows - 1) + 1};
  return mesh;
}

SurfaceTable buildSurfaceTable(SurfaceKind kind, int rows, int cols, int depth) {
  checkSizes(kind, rows, cols);
  if (depth < 0 || depth > kMaxSurfaceDepth)
    throw std::invalid_argument("surface: need 0 <= depth <= " + std::to_string(kMaxSurfaceDepth));
  const SurfaceControlMesh mesh = buildSurfaceControlMesh(kind, rows, cols);
  SurfaceTable t;
  t.kind = kind;
  t.rows = rows;
  t.cols = cols;
  t.depth = depth;
  t.control_count = rows * cols;

  // refined topology
  std::unique_ptr<Far::TopologyRefiner> refiner = createRefiner(mesh);
  refiner->RefineUniform(Far::TopologyRefiner::UniformOptions(depth));
  const Far::TopologyLevel& last = refiner->GetLevel(depth);
  t.refined_count = last.GetNumVertices();
  t.triangles.reserve(static_cast<std::size_t>(3 * last.GetNumFaces()));
  for (int f = 0; f < last.GetNumFaces(); ++f)
    for (Far::Index i : last.GetFaceVertices(f))
      t.triangles.push_back(static_cast<std::uint32_t>(i));

  // stencils of the last level over the control points (the factory yields none at depth 0)
  t.offset.push_back(0);
  if (depth == 0) {
    for (int i = 0; i < t.control_count; ++i) {
      t.source.push_back(i);
      t.weight.push_back(1.0f);
      t.offset.push_back(i + 1);
    }
  } else {
    // the templated factory itself: Far::StencilTableFactory::Create static_casts its
    // StencilTableReal<float> to the StencilTable subclass, which UBSan reports as a bad
    // downcast (inside OpenSubdiv's header); the base class has everything needed here
    using Factory = Far::StencilTableFactoryReal<float>;
    Factory::Options opt;
    opt.interpolationMode = Factory::INTERPOLATE_VERTEX;
    opt.generateIntermediateLevels = false;
    opt.factorizeIntermediateLevels = true;
    opt.maxLevel = static_cast<unsigned>(depth);
    const std::unique_ptr<const Far::StencilTableReal<float>> st(Factory::Create(*refiner, opt));
    if (st->GetNumStencils() != t.refined_count)
      throw std::logic_error("surface: stencil count differs from the refined level");
    const std::vector<int>& sizes = st->GetSizes();
    const std::vector<Far::Index>& idx = st->GetControlIndices();
    const std::vector<float>& w = st->GetWeights();
    std::size_t e = 0;
    for (int k = 0; k < t.refined_count; ++k) {
      // exact zeros only cost time in the per-frame loop
      for (int j = 0; j < sizes[k]; ++j, ++e)
        if (w[e] != 0.0f) {
          t.source.push_back(idx[e]);
          t.weight.push_back(w[e]);
        }
      t.offset.push_back(static_cast<int>(t.source.size()));
    }
  }

  // texture coordinates through the same stencils
  t.u.resize(static_cast<std::size_t>(t.refined_count));
  t.v.resize(static_cast<std::size_t>(t.refined_count));
  for (int k = 0; k < t.refined_count; ++k) {
    const int b = t.offset[k], count = t.offset[k + 1] - b;
    double u = 0, v = 0;
    for (int e = b; e < b + count; ++e) {
      u += t.weight[e] * static_cast<double>(t.source[e] / cols) / (rows - 1);
      v += t.weight[e] * static_cast<double>(t.source[e] % cols);
    }
    t.u[k] = static_cast<float>(u);
    t.v[k] = kind == SurfaceKind::Strip ? static_cast<float>(v)
                                        : ringParameter(&t.source[b], &t.weight[b], count, cols);
  }
  if (kind == SurfaceKind::Strip) return t;

  // seam duplicates: a triangle spanning more than half a turn straddles the seam (others
  // span at most 1/m ≤ 1/3), so its v < 1/2 corners move to copies at v + 1
  std::vector<int> copy_of(static_cast<std::size_t>(t.refined_count), -1);
  for (std::size_t f = 0; f < t.triangles.size(); f += 3) {
    std::uint32_t* tri = &t.triangles[f];
    const auto [lo, hi] = std::minmax({t.v[tri[0]], t.v[tri[1]], t.v[tri[2]]});
    if (hi - lo <= 0.5f) continue;
    for (int j = 0; j < 3; ++j) {
      const std::uint32_t k = tri[j];
      if (t.v[k] >= 0.5f) continue;
      if (copy_of[k] < 0) {
        copy_of[k] = static_cast<int>(t.u.size());
        t.seam_source.push_back(static_cast<int>(k));
        t.u.push_back(t.u[k]);
        t.v.push_back(t.v[k] + 1);
        for (int e = t.offset[k]; e < t.offset[k + 1]; ++e) {
          t.source.push_back(t.source[e]);
          t.weight.push_back(t.weight[e]);
        }
        t.offset.push_back(static_cast<int>(t.source.size()));
      }
      tri[j] = static_cast<std::uint32_t>(copy_of[k]);
    }
  }
  return t;
}

void applySurface(const SurfaceTable& t, const float* __restrict in_x, const float* __restrict in_y,
                  const float* __restrict in_z, float* __restrict out_x, float* __restrict out_y,
                  float* __restrict out_z) {
  const int nv = t.vertexCount();
  const int* __restrict offset = t.offset.data();
  const int* __restrict src = t.source.data();
  const float* __restrict w = t.weight.data();
  for (int k = 0; k < nv; ++k) {
    float x = 0, y = 0, z = 0;
    for (int e = offset[k]; e < offset[k + 1]; ++e) {
      const int i = src[e];
      x += w[e] * in_x[i];
      y += w[e] * in_y[i];
      z += w[e] * in_z[i];
    }
    out_x[k] = x;
    out_y[k] = y;
    out_z[k] = z;
  }
}

void SurfaceLibrary::add(SurfaceKind kind, int rows, int cols, int max_depth) {
  // validate before building, so a bad call leaves the library unchanged
  checkSizes(kind, rows, cols);
  if (max_depth < 0 || max_depth > kMaxSurfaceDepth)
    throw std::invalid_argument("surface: need 0 <= max_depth <= " +
                                std::to_string(kMaxSurfaceDepth));
  for (int d = 0; d <= max_depth; ++d) {
    const Key key{kind, rows, cols, d};
    auto it = std::lower_bound(index_.begin(), index_.end(), key,
                               [](const Entry& a, const Key& b) { return a.key < b; });
    if (it != index_.end() && it->key == key) continue;
    tables_.push_back(buildSurfaceTable(kind, rows, cols, d));
    index_.insert(it, Entry{key, static_cast<int>(tables_.size()) - 1});
  }
}

const SurfaceTable* SurfaceLibrary::find(SurfaceKind kind, int rows, int cols, int depth) const {
  const Key key{kind, rows, cols, depth};
  auto it = std::lower_bound(index_.begin(), index_.end(), key,
                             [](const Entry& a, const Key& b) { return a.key < b; });
  if (it == index_.end() || !(it->key == key)) return nullptr;
  return &tables_[static_cast<std::size_t>(it->table)];
}

}  // namespace hairlod::geom
