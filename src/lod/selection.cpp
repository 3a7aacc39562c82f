#include "lod/selection.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/frames.h"

namespace hairlod::lod {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// cells: how far past its bounds a mark or a query reaches, so that float rounding of the
// projections only ever loses cover
constexpr float kCellSlack = 0.01f;

float cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// the cells [lo, hi] (clamped to the grid; hi < lo: none) that the interval [a, b] of
// cell coordinates touches, with the slack
void cellRange(float a, float b, int n, int& lo, int& hi) {
  lo = static_cast<int>(std::floor(std::clamp(a - kCellSlack, -1.0f, static_cast<float>(n))));
  hi = static_cast<int>(std::floor(std::clamp(b + kCellSlack, -1.0f, static_cast<float>(n))));
  lo = std::max(lo, 0);
  hi = std::min(hi, n - 1);
}

// the segment p→q clipped to the box [lo, hi]² (Liang–Barsky); false if it misses it
bool clipSegment(Vec2& p, Vec2& q, float lo, float hi) {
  float t0 = 0.0f, t1 = 1.0f;
  const Vec2 d = q - p;
  for (int k = 0; k < 2; ++k) {
    for (const float bound : {lo, hi}) {
      const float den = bound == lo ? -d[k] : d[k];
      const float num = bound == lo ? p[k] - lo : hi - p[k];
      if (den == 0.0f) {
        if (num < 0.0f) return false;
      } else {
        const float t = num / den;
        if (den < 0.0f)
          t0 = std::max(t0, t);
        else
          t1 = std::min(t1, t);
      }
    }
  }
  if (t0 > t1) return false;
  const Vec2 a = p + t0 * d, b = p + t1 * d;
  p = a;
  q = b;
  return true;
}

// whether the sphere (p, r) is hidden from the eye e behind the sphere (c, rho)
bool behindSphere(const Vec3& e, const Vec3& c, float rho, const Vec3& p, float r) {
  const Vec3 vc = c - e;
  const float dc = vc.norm();
  if (dc <= rho) return false;  // the eye is inside the occluder
  const Vec3 vp = p - e;
  const float dp = vp.norm();
  if (dp <= r) return false;
  // farther than where the occluder's silhouette touches, and inside its cone
  const float tangent = std::sqrt(dc * dc - rho * rho);
  if (dp - r < tangent) return false;
  const float cos_theta = std::clamp(vp.dot(vc) / (dp * dc), -1.0f, 1.0f);
  const float theta = std::acos(cos_theta);
  const float alpha = std::asin(rho / dc);
  const float beta = std::asin(std::min(1.0f, r / dp));
  return theta + beta <= alpha;
}

// the frustum's planes (bits: near, far, left, right, bottom, top) that camera-space point
// c lies more than `margin` outside of; cos_x, cos_y: the side planes' normals' z scale
unsigned planesOutside(const CameraView& camera, const Vec3& c, float margin, float cos_x,
                       float cos_y) {
  unsigned bits = 0;
  if (c.z() < camera.near - margin) bits |= 1u;
  if (c.z() > camera.far + margin) bits |= 2u;
  if ((-c.x() - c.z() * camera.tan_half_x) * cos_x > margin) bits |= 4u;
  if ((c.x() - c.z() * camera.tan_half_x) * cos_x > margin) bits |= 8u;
  if ((-c.y() - c.z() * camera.tan_half_y) * cos_y > margin) bits |= 16u;
  if ((c.y() - c.z() * camera.tan_half_y) * cos_y > margin) bits |= 32u;
  return bits;
}

// a world direction in camera axes (right, up, forward)
Vec3 toCameraAxes(const CameraView& camera, const Vec3& d) {
  return {camera.right.dot(d), camera.up.dot(d), camera.forward.dot(d)};
}

// what the culling knows of one node's box as the camera sees it
struct NodeView {
  OcclusionBuffer::Footprint footprint;
  unsigned outside = 0;  // frustum planes the whole box lies outside of
  bool shaded = false;   // the sphere around the box lies behind the inner sphere
};

// the radius of a cluster tube's control ring / the cluster's radius (lod/geometry's
// ringScale: the subdivided tube lies within its control points' hull)
float tubeScale(int ring_points) {
  return 6.0f /
         (4.0f + 2.0f * std::cos(static_cast<float>(2.0 * kPi) / static_cast<float>(ring_points)));
}

// the ends of one edge of a triangle, for the edge lists
struct EdgeUse {
  std::uint64_t key;  // smaller vertex << 32 | larger
  int triangle;
  bool ascending;  // the triangle runs along it from the smaller vertex to the larger
};

Level step(Level l, int by) {
  return static_cast<Level>(std::clamp(levelIndex(l) + by, 0, kLevelCount - 1));
}

}  // namespace

void OcclusionBuffer::prepare(const Head& head) {
  // the head's points and triangles, then the body's
  points = head.mesh.positions;
  head_points = head.mesh.vertexCount();
  points.insert(points.end(), head.body.positions.begin(), head.body.positions.end());
  const int np = static_cast<int>(points.size());
  std::vector<Eigen::Vector3i> all = head.mesh.triangles;
  for (const Eigen::Vector3i& t : head.body.triangles)
    all.push_back(t + Eigen::Vector3i::Constant(head_points));
  // weld points at the same place on the same mesh (an OBJ splits its vertices along texture
  // seams; unwelded, a seam would be an open edge, on the silhouette)
  std::vector<int> order(np), weld(np);
  for (int i = 0; i < np; ++i) order[i] = i;
  const auto before = [&](int a, int b) {
    const bool ha = a < head_points, hb = b < head_points;
    if (ha != hb) return ha;
    const Vec3 &p = points[a], &q = points[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  std::sort(order.begin(), order.end(), before);
  for (int k = 0; k < np; ++k) {
    const int i = order[k], prev = k > 0 ? order[k - 1] : -1;
    weld[i] = prev >= 0 && (prev < head_points) == (i < head_points) && points[prev] == points[i]
                  ? weld[prev]
                  : i;
  }
  triangles = all;
  // edges: the uses of each undirected (welded) edge side by side; two uses in opposite
  // directions are a manifold edge, any other count (an open edge, a non-manifold one, two
  // triangles that disagree on orientation) gives one edge per use, on the silhouette
  // whenever its triangle is in front
  std::vector<EdgeUse> uses;
  uses.reserve(3 * triangles.size());
  for (int t = 0; t < static_cast<int>(triangles.size()); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(weld[triangles[t][k]]);
      const auto b = static_cast<std::uint32_t>(weld[triangles[t][(k + 1) % 3]]);
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      uses.push_back({key, t, a < b});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return x.key != y.key ? x.key < y.key : x.triangle < y.triangle;
  });
  edges.clear();
  for (std::size_t u = 0; u < uses.size();) {
    std::size_t end = u + 1;
    while (end < uses.size() && uses[end].key == uses[u].key) ++end;
    const int a = static_cast<int>(uses[u].key >> 32);
    const int b = static_cast<int>(uses[u].key & 0xffffffffu);
    if (end - u == 2 && uses[u].ascending != uses[u + 1].ascending) {
      edges.push_back({a, b, uses[u].triangle, uses[u + 1].triangle});
    } else {
      for (std::size_t w = u; w < end; ++w) edges.push_back({a, b, uses[w].triangle, -1});
    }
    u = end;
  }
  // this frame's buffers
  const std::size_t nt = triangles.size();
  screen.assign(points.size(), Vec3::Zero());
  front.assign(nt, 0);
  patch.assign(nt, 0);
  triangle_cells.assign(nt, Eigen::Vector4i::Zero());
  patch_triangles.assign(nt, 0);
  patch_begin.assign(nt + 1, 0);
  patch_edges.assign(edges.size(), 0);
  patch_edge_begin.assign(nt + 1, 0);
  depth.assign(kCells * kCells, 0.0f);
  flags.assign(kCells * kCells, 0);
  row_max.assign(static_cast<std::size_t>(kLevels) * kCells * kCells, kInf);
  valid = false;
}

void OcclusionBuffer::build(const CameraView& camera, const Mat3& rotation, const Vec3& translation,
                            float margin) {
  valid = false;
  if (triangles.empty()) return;
  view_u = camera.tan_half_x;
  view_v = camera.tan_half_y;
  view_u_slope = margin * std::sqrt(1.0f + view_u * view_u);
  view_v_slope = margin * std::sqrt(1.0f + view_v * view_v);
  // the points in camera space and on the image plane, and their bounds there
  float u_lo = kInf, u_hi = -kInf, v_lo = kInf, v_hi = -kInf, z_lo = kInf;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const Vec3 w =
        i < head_points ? Vec3(rotation * points[i] + translation) : Vec3(points[i] + translation);
    const Vec3 c = camera.toCamera(w);
    if (!(c.z() > camera.near)) {
      screen[i] = Vec3(0.0f, 0.0f, -1.0f);  // at or behind the near plane: not projected
      continue;
    }
    screen[i] = Vec3(c.x() / c.z(), c.y() / c.z(), c.z());
    z_lo = std::min(z_lo, c.z());
    u_lo = std::min(u_lo, screen[i].x());
    u_hi = std::max(u_hi, screen[i].x());
    v_lo = std::min(v_lo, screen[i].y());
    v_hi = std::max(v_hi, screen[i].y());
  }
  // the grid over those bounds, clipped to what is in sight at the meshes' nearest depth
  // (hair nearer than that is not behind them)
  if (!(z_lo < kInf)) return;
  const float u_clip = view_u + view_u_slope / z_lo, v_clip = view_v + view_v_slope / z_lo;
  u_lo = std::max(u_lo, -u_clip);
  u_hi = std::min(u_hi, u_clip);
  v_lo = std::max(v_lo, -v_clip);
  v_hi = std::min(v_hi, v_clip);
  if (!(u_hi > u_lo && v_hi > v_lo)) return;
  u0 = u_lo;
  v0 = v_lo;
  cells_per_u = static_cast<float>(kCells) / (u_hi - u_lo);
  cells_per_v = static_cast<float>(kCells) / (v_hi - v_lo);
  // the points in cell coordinates from here on
  for (Vec3& p : screen)
    if (p.z() > camera.near)
      p.head<2>() = Vec2((p.x() - u0) * cells_per_u, (p.y() - v0) * cells_per_v);
  const auto grid = [](const Vec3& p) { return Vec2(p.head<2>()); };
  // front triangles, and their patches: the parts joined across edges with front on both
  // sides (union–find), each patch bounded by its own silhouette edges
  const int nt = static_cast<int>(triangles.size());
  for (int t = 0; t < nt; ++t) {
    front[t] = 0;
    patch[t] = t;
    const Vec3 &sa = screen[triangles[t][0]], &sb = screen[triangles[t][1]],
               &sc = screen[triangles[t][2]];
    if (!(sa.z() > camera.near && sb.z() > camera.near && sc.z() > camera.near)) continue;
    const Vec2 a = grid(sa), b = grid(sb), c = grid(sc);
    if (!(cross2(b - a, c - a) > 0.0f)) continue;
    front[t] = 1;
    Eigen::Vector4i& r = triangle_cells[t];
    cellRange(std::min({a.x(), b.x(), c.x()}), std::max({a.x(), b.x(), c.x()}), kCells, r[0], r[1]);
    cellRange(std::min({a.y(), b.y(), c.y()}), std::max({a.y(), b.y(), c.y()}), kCells, r[2], r[3]);
  }
  const auto find = [&](int t) {
    while (patch[t] != t) t = patch[t] = patch[patch[t]];
    return t;
  };
  for (const Edge& e : edges)
    if (e.right >= 0 && front[e.left] && front[e.right]) {
      const int a = find(e.left), b = find(e.right);
      if (a != b) patch[std::max(a, b)] = std::min(a, b);
    }
  // the front triangles and the silhouette edges listed patch by patch (counting sorts;
  // patch ids are their smallest triangle)
  std::fill(patch_begin.begin(), patch_begin.end(), 0);
  std::fill(patch_edge_begin.begin(), patch_edge_begin.end(), 0);
  for (int t = 0; t < nt; ++t)
    if (front[t]) patch_begin[(patch[t] = find(t)) + 1] += 1;
  for (const Edge& e : edges) {
    const bool left = front[e.left] != 0, right = e.right >= 0 && front[e.right] != 0;
    if (left != right) patch_edge_begin[patch[left ? e.left : e.right] + 1] += 1;
  }
  for (int t = 0; t < nt; ++t) {
    patch_begin[t + 1] += patch_begin[t];
    patch_edge_begin[t + 1] += patch_edge_begin[t];
  }
  for (int t = 0; t < nt; ++t)
    if (front[t]) patch_triangles[patch_begin[patch[t]]++] = t;
  for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
    const Edge& E = edges[e];
    const bool left = front[E.left] != 0, right = E.right >= 0 && front[E.right] != 0;
    if (left != right) patch_edges[patch_edge_begin[patch[left ? E.left : E.right]]++] = e;
  }
  for (int t = nt; t > 0; --t) {  // back to the starts
    patch_begin[t] = patch_begin[t - 1];
    patch_edge_begin[t] = patch_edge_begin[t - 1];
  }
  patch_begin[0] = patch_edge_begin[0] = 0;

  float* occluding = row_max.data();  // level 0
  std::fill(occluding, occluding + kCells * kCells, kInf);
  for (int g = 0; g < nt; ++g) {
    if (patch_begin[g + 1] == patch_begin[g]) continue;  // no patch has this id
    // the cells the patch's triangles' bounds touch
    int gi0 = kCells, gi1 = -1, gj0 = kCells, gj1 = -1;
    for (int q = patch_begin[g]; q < patch_begin[g + 1]; ++q) {
      const Eigen::Vector4i& r = triangle_cells[patch_triangles[q]];
      const int i0 = r[0], i1 = r[1], j0 = r[2], j1 = r[3];
      if (i0 > i1 || j0 > j1) continue;
      gi0 = std::min(gi0, i0);
      gi1 = std::max(gi1, i1);
      gj0 = std::min(gj0, j0);
      gj1 = std::max(gj1, j1);
    }
    if (gi0 > gi1 || gj0 > gj1) continue;
    for (int j = gj0; j <= gj1; ++j) {
      std::fill(&depth[j * kCells + gi0], &depth[j * kCells + gi1] + 1, 0.0f);
      std::fill(&flags[j * kCells + gi0], &flags[j * kCells + gi1] + 1, std::uint8_t{0});
    }
    // each triangle's farthest vertex over the cells its bounds touch, and the cells whose
    // centre it covers
    for (int q = patch_begin[g]; q < patch_begin[g + 1]; ++q) {
      const int t = patch_triangles[q];
      const Eigen::Vector3i& T = triangles[t];
      const Vec3 &sa = screen[T[0]], &sb = screen[T[1]], &sc = screen[T[2]];
      const Vec2 a = grid(sa), b = grid(sb), c = grid(sc);
      const float z = std::max({sa.z(), sb.z(), sc.z()});
      const int i0 = triangle_cells[t][0], i1 = triangle_cells[t][1];
      const int j0 = triangle_cells[t][2], j1 = triangle_cells[t][3];
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const int cell = j * kCells + i;
          depth[cell] = std::max(depth[cell], z);
          if (flags[cell] & kCovered) continue;
          const Vec2 p(static_cast<float>(i) + 0.5f, static_cast<float>(j) + 0.5f);
          if (cross2(b - a, p - a) >= 0.0f && cross2(c - b, p - b) >= 0.0f &&
              cross2(a - c, p - c) >= 0.0f)
            flags[cell] |= kCovered;
        }
    }
    // the patch's silhouette edges: every cell each touches, in pieces at most a cell across
    for (int q = patch_edge_begin[g]; q < patch_edge_begin[g + 1]; ++q) {
      const Edge& E = edges[patch_edges[q]];
      Vec2 p = grid(screen[E.a]), r = grid(screen[E.b]);
      if (!clipSegment(p, r, -1.0f, static_cast<float>(kCells + 1))) continue;
      const Vec2 d = r - p;
      const int pieces = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff())));
      for (int k = 0; k < pieces; ++k) {
        const Vec2 s0 = p + d * (static_cast<float>(k) / static_cast<float>(pieces));
        const Vec2 s1 =
            k + 1 == pieces
                ? r
                : Vec2(p + d * (static_cast<float>(k + 1) / static_cast<float>(pieces)));
        int i0, i1, j0, j1;
        cellRange(std::min(s0.x(), s1.x()), std::max(s0.x(), s1.x()), kCells, i0, i1);
        cellRange(std::min(s0.y(), s1.y()), std::max(s0.y(), s1.y()), kCells, j0, j1);
        i0 = std::max(i0, gi0), i1 = std::min(i1, gi1);
        j0 = std::max(j0, gj0), j1 = std::min(j1, gj1);
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) flags[j * kCells + i] |= kSilhouette;
      }
    }
    // where the patch covers a cell wholly, its depth occludes (the nearest patch's wins)
    for (int j = gj0; j <= gj1; ++j)
      for (int i = gi0; i <= gi1; ++i) {
        const int cell = j * kCells + i;
        if (flags[cell] == kCovered) occluding[cell] = std::min(occluding[cell], depth[cell]);
      }
  }
  // row maxima of the occluding depth
  for (int k = 1; k < kLevels; ++k) {
    const int half = 1 << (k - 1);
    const float* below = &row_max[static_cast<std::size_t>(k - 1) * kCells * kCells];
    float* level = &row_max[static_cast<std::size_t>(k) * kCells * kCells];
    for (int j = 0; j < kCells; ++j)
      for (int i = 0; i + 2 * half <= kCells; ++i)
        level[j * kCells + i] = std::max(below[j * kCells + i], below[j * kCells + i + half]);
  }
  valid = true;
}

OcclusionBuffer::Footprint OcclusionBuffer::footprint(const Vec3* points, int count, float near) {
  Footprint f;
  f.u_lo = f.v_lo = f.nearest = kInf;
  f.u_hi = f.v_hi = -kInf;
  for (int k = 0; k < count; ++k) {
    const Vec3& c = points[k];
    if (!(c.z() > near)) return Footprint{};
    const float u = c.x() / c.z(), v = c.y() / c.z();
    f.u_lo = std::min(f.u_lo, u);
    f.u_hi = std::max(f.u_hi, u);
    f.v_lo = std::min(f.v_lo, v);
    f.v_hi = std::max(f.v_hi, v);
    f.nearest = std::min(f.nearest, c.z());
  }
  f.empty = count == 0;
  return f;
}

OcclusionBuffer::Footprint OcclusionBuffer::hull(const Footprint& a, const Footprint& b) {
  // the hull's projection is the hull of the two projections: inside their joint bounds
  if (a.empty || b.empty) return Footprint{};
  Footprint f;
  f.u_lo = std::min(a.u_lo, b.u_lo);
  f.u_hi = std::max(a.u_hi, b.u_hi);
  f.v_lo = std::min(a.v_lo, b.v_lo);
  f.v_hi = std::max(a.v_hi, b.v_hi);
  f.nearest = std::min(a.nearest, b.nearest);
  f.empty = false;
  return f;
}

bool OcclusionBuffer::hides(const Footprint& f) const {
  if (!valid || f.empty) return false;
  // what lies beyond the view's side planes by more than the margin is out of sight: at depth
  // z ≥ f.nearest that is |u| > tan_half_x + margin / (z cos), cos the planes' normals' z
  const float u_view = view_u + view_u_slope / f.nearest;
  const float v_view = view_v + view_v_slope / f.nearest;
  const float u_lo = std::max(f.u_lo, -u_view), u_hi = std::min(f.u_hi, u_view);
  const float v_lo = std::max(f.v_lo, -v_view), v_hi = std::min(f.v_hi, v_view);
  if (u_lo > u_hi || v_lo > v_hi) return true;
  // the cells the rest touches, all on the grid (off it nothing occludes)
  const float x0 = (u_lo - u0) * cells_per_u - kCellSlack;
  const float x1 = (u_hi - u0) * cells_per_u + kCellSlack;
  const float y0 = (v_lo - v0) * cells_per_v - kCellSlack;
  const float y1 = (v_hi - v0) * cells_per_v + kCellSlack;
  const float n = static_cast<float>(kCells);
  if (!(x0 >= 0.0f && y0 >= 0.0f && x1 < n && y1 < n)) return false;
  const int i0 = static_cast<int>(x0), i1 = static_cast<int>(x1);
  const int j0 = static_cast<int>(y0), j1 = static_cast<int>(y1);
  // each row's largest occluding depth over [i0, i1] from two overlapping power-of-two spans
  const int k = std::bit_width(static_cast<unsigned>(i1 - i0 + 1)) - 1;
  const float* level = &row_max[static_cast<std::size_t>(k) * kCells * kCells];
  const int i_last = i1 - (1 << k) + 1;
  for (int j = j0; j <= j1; ++j) {
    const float* row = level + j * kCells;
    if (!(std::max(row[i0], row[i_last]) < f.nearest)) return false;
  }
  return true;
}

Level thresholdLevel(float x, float t1, float t2, Level current, float h) {
  auto level = [&](float scale) { return x > t2 * scale ? 2 : x > t1 * scale ? 1 : 0; };
  const int c = levelIndex(current);
  int l = level(1.0f);
  if (l > c) l = std::max(level(1.0f + h), c);  // finer only past the band
  if (l < c) l = std::min(level(1.0f - h), c);  // coarser only below it
  return static_cast<Level>(l);
}

int representative(const Section& sec, Level level) {
  switch (level) {
    case Level::Strip:
      return sec.strip;
    case Level::Cluster:
      return (sec.cluster_begin + sec.cluster_end - 1) / 2;
    case Level::Strand:
      return (sec.strand_begin + sec.strand_end - 1) / 2;
  }
  return sec.strip;
}

void Selector::prepare(const Model& model) {
  model_id = model.id;
  const int ns = static_cast<int>(model.sections.size());
  const SkeletonPool& strands = model.pool(Level::Strand);
  node_base.assign(ns + 1, 0);
  for (int s = 0; s < ns; ++s) node_base[s + 1] = node_base[s] + model.sections[s].node_count;
  // how far, at each node, the section's strands reach from each level's representative
  // skeleton (at rest), plus the cluster thickness
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& pool = model.pools[l];
    reach[l].assign(static_cast<std::size_t>(node_base[ns]), 0.0f);
    for (int s = 0; s < ns; ++s) {
      const Section& S = model.sections[s];
      const int ro = pool.node_offset[representative(S, static_cast<Level>(l))];
      float* r = &reach[l][static_cast<std::size_t>(node_base[s])];
      for (int k = S.strand_begin; k < S.strand_end; ++k) {
        const int ko = strands.node_offset[k];
        for (int i = 0; i < std::min(S.node_count, strands.nodeCount(k)); ++i)
          r[i] =
              std::max(r[i], (strands.rest_position[ko + i] - pool.rest_position[ro + i]).norm());
      }
      for (int i = 0; i < S.node_count; ++i) r[i] += pool.radius[ro + i];
    }
  }
  // the boxes: every strand node (grown by the farthest a hybrid strand lies from it and its
  // thickness), every cluster node (grown by its tube), the strip's edges, in the
  // representative's rest node frames
  const SkeletonPool& clusters = model.pool(Level::Cluster);
  const SkeletonPool& strips = model.pool(Level::Strip);
  float hybrid_reach = 0.0f;
  for (const Vec2& h : model.hybrid_offset) hybrid_reach = std::max(hybrid_reach, h.norm());
  const float tube = tubeScale(model.scene.lod.ring_points);
  std::array<Frame, kMaxNodes> rep_frames, strip_frames;
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& pool = model.pools[l];
    const std::size_t total = static_cast<std::size_t>(node_base[ns]);
    box_lo[l].assign(total, Vec3::Constant(kInf));
    box_hi[l].assign(total, Vec3::Constant(-kInf));
    for (int s = 0; s < ns; ++s) {
      const Section& S = model.sections[s];
      const int rep = representative(S, static_cast<Level>(l));
      const int ro = pool.node_offset[rep];
      restFrames(pool, rep, rep_frames.data());
      Vec3* lo = &box_lo[l][static_cast<std::size_t>(node_base[s])];
      Vec3* hi = &box_hi[l][static_cast<std::size_t>(node_base[s])];
      auto add = [&](int i, const Vec3& q, float grow) {
        const Vec3 local = rep_frames[i].toLocal(q - pool.rest_position[ro + i]);
        lo[i] = lo[i].cwiseMin(local - Vec3::Constant(grow));
        hi[i] = hi[i].cwiseMax(local + Vec3::Constant(grow));
      };
      for (int k = S.strand_begin; k < S.strand_end; ++k) {
        const int ko = strands.node_offset[k], nk = std::min(S.node_count, strands.nodeCount(k));
        const Vec3* x = &strands.rest_position[ko];
        for (int i = 0; i < nk; ++i) add(i, x[i], strands.radius[ko + i] + hybrid_reach);
        // the drawn curve (the four-point scheme) bulges past each segment: the point its
        // first level puts there, grown by that bulge again for the levels after, at both ends
        for (int i = 0; i + 1 < nk; ++i) {
          const Vec3 a = i > 0 ? x[i - 1] : Vec3(2.0f * x[0] - x[1]);
          const Vec3 d = i + 2 < nk ? x[i + 2] : Vec3(2.0f * x[nk - 1] - x[nk - 2]);
          const Vec3 mid = 0.5f * (x[i] + x[i + 1]);
          const Vec3 q = (9.0f * (x[i] + x[i + 1]) - a - d) / 16.0f;
          const float grow = strands.radius[ko + i] + hybrid_reach + (q - mid).norm();
          add(i, q, grow);
          add(i + 1, q, grow);
        }
      }
      for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
        const int co = clusters.node_offset[c];
        for (int i = 0; i < std::min(S.node_count, clusters.nodeCount(c)); ++i)
          add(i, clusters.rest_position[co + i], clusters.radius[co + i] * tube);
      }
      const int so = strips.node_offset[S.strip];
      restFrames(strips, S.strip, strip_frames.data());
      for (int i = 0; i < std::min(S.node_count, strips.nodeCount(S.strip)); ++i) {
        const Vec3 h =
            strip_frames[i].toWorld(strips.half_width.empty() ? Vec3(0, strips.radius[so + i], 0)
                                                              : strips.half_width[so + i]);
        add(i, strips.rest_position[so + i] + h, strips.radius[so + i]);
        add(i, strips.rest_position[so + i] - h, strips.radius[so + i]);
      }
    }
  }
  const Vec3 radii = model.head.ellipsoid_radii;
  occluder_center = model.head.ellipsoid_center;
  occluder_radius = model.scene.lod.occluder_scale * radii.minCoeff();
  occlusion.prepare(model.head);
  measures.assign(ns, SectionMeasure{});
  velocity_before.assign(3 * static_cast<std::size_t>(node_base[ns]), 0.0f);
}

void measureSections(const Model& model, const State& state, const LodDesc& lod,
                     const CameraView& camera, const HeadFrame& head, Vec3 head_translation,
                     Selector& sel) {
  if (!sel.prepared(model)) sel.prepare(model);
  const Vec3 occ = head.rotation * sel.occluder_center + head_translation;
  sel.occlusion.build(camera, head.rotation, head_translation, lod.frustum_margin);
  const float cos_x = 1.0f / std::sqrt(1.0f + camera.tan_half_x * camera.tan_half_x);
  const float cos_y = 1.0f / std::sqrt(1.0f + camera.tan_half_y * camera.tan_half_y);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Section& S = model.sections[s];
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int k = representative(S, cur);
    const int o = pool.node_offset[k], n = pool.nodeCount(k);
    SectionMeasure& m = sel.measures[s];
    // culling: every node, grown by the section's reach there, outside the view; or, for
    // every segment, the hull of the boxes at its two nodes (which holds all that can be
    // drawn between them) hidden: behind the meshes' depth buffer, or wholly outside one
    // plane of the view (by the margin), or both boxes' spheres behind the inner sphere (the
    // region hidden behind a convex occluder is convex)
    const float* reach = &sel.reach[levelIndex(cur)][static_cast<std::size_t>(sel.node_base[s])];
    const Vec3* box_lo = &sel.box_lo[levelIndex(cur)][static_cast<std::size_t>(sel.node_base[s])];
    const Vec3* box_hi = &sel.box_hi[levelIndex(cur)][static_cast<std::size_t>(sel.node_base[s])];
    bool outside = true, behind = true;
    NodeView last;
    Frame F = rootFrame(pool, k, head.rotation);  // node i's (core/frames.h), while needed
    for (int i = 0; i < n && (outside || behind); ++i) {
      const Vec3 p = ns.position(o + i);
      const float r = reach[i];
      if (outside && !camera.sphereOutside(camera.toCamera(p), r + lod.frustum_margin))
        outside = false;
      if (!behind) continue;
      if (i > 0) {
        const Vec3 d = p - ns.position(o + i - 1);
        const float l = d.norm();
        if (l > 1e-12f) F = transportFrame(F, d / l);
      }
      // the box's corners in camera space
      const Vec3 mid = 0.5f * (box_lo[i] + box_hi[i]), half = 0.5f * (box_hi[i] - box_lo[i]);
      const Vec3 centre = camera.toCamera(p + F.toWorld(mid));
      const Vec3 ax = half.x() * toCameraAxes(camera, F.x),
                 ay = half.y() * toCameraAxes(camera, F.y),
                 az = half.z() * toCameraAxes(camera, F.z);
      std::array<Vec3, 8> corners;
      NodeView v;
      v.outside = ~0u;
      for (int c = 0; c < 8; ++c) {
        corners[c] = centre + ((c & 1) ? ax : Vec3(-ax)) + ((c & 2) ? ay : Vec3(-ay)) +
                     ((c & 4) ? az : Vec3(-az));
        v.outside &= planesOutside(camera, corners[c], lod.frustum_margin, cos_x, cos_y);
      }
      v.footprint = OcclusionBuffer::footprint(corners.data(), 8, camera.near);
      v.shaded =
          behindSphere(camera.position, occ, sel.occluder_radius, p + F.toWorld(mid), half.norm());
      const NodeView& a = i > 0 ? last : v;
      if (i > 0 || n == 1)
        behind = (a.shaded && v.shaded) || (a.outside & v.outside) != 0 ||
                 sel.occlusion.hides(OcclusionBuffer::hull(a.footprint, v.footprint));
      last = v;
    }
    m.occluded = outside || behind;
    // distance: the first-to-last-node line on screen (a node behind the camera: close)
    float px = camera.screenLength(ns.position(o), ns.position(o + n - 1));
    px *= 1.0f + lod.height_weight * (S.root_height - 0.5f);
    m.screen_px = px;
    m.distance_level =
        thresholdLevel(px, lod.strip_max_px, lod.cluster_max_px, cur, lod.hysteresis);
    m.force = state.section_lod.empty() ? 0.0f : state.section_lod[s].force;
    m.motion_level =
        thresholdLevel(m.force, lod.strip_max_force, lod.cluster_max_force, cur, lod.hysteresis);
    m.wanted = m.occluded ? Level::Strip : std::max(m.distance_level, m.motion_level);
  }
}

void resetLevels(const Model& model, State& state, Level level) {
  const std::size_t ns = model.sections.size();
  state.section_level.assign(ns, level);
  state.section_lod.assign(ns, SectionLod{});
  for (int l = 0; l < kLevelCount; ++l) {
    state.simulated[l].assign(ns, static_cast<std::uint8_t>(l == levelIndex(level) ? 1 : 0));
    const bool parent_level = l != levelIndex(Level::Strand);
    state.morph_offset[l].assign(parent_level ? model.pools[l].node_total : 0, Vec3::Zero());
  }
}

void initialLevels(const Model& model, State& state, const CameraView& camera,
                   const HeadFrame& head, Vec3 head_translation) {
  resetLevels(model, state, Level::Strip);
  Selector sel;
  measureSections(model, state, model.scene.lod, camera, head, head_translation, sel);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Level l = sel.measures[s].wanted;
    state.section_level[s] = l;
    state.section_lod[s].hidden = sel.measures[s].occluded;
    for (int k = 0; k < kLevelCount; ++k)
      state.simulated[k][s] = static_cast<std::uint8_t>(k == levelIndex(l) ? 1 : 0);
  }
}

LodStats updateLevels(const Model& model, State& state, LodMode mode, const CameraView& camera,
                      const HeadFrame& head, Vec3 head_translation, Selector& sel) {
  const LodDesc& lod = model.scene.lod;
  const int ns = static_cast<int>(model.sections.size());
  if (!sel.prepared(model)) sel.prepare(model);
  if (static_cast<int>(state.section_lod.size()) != ns) {
    const std::vector<Level> keep = state.section_level;
    state.section_lod.assign(ns, SectionLod{});
    for (auto& m : state.simulated) m.assign(ns, 0);
    state.section_level = keep;
  }
  const bool automatic = mode == LodMode::Auto;
  if (automatic) measureSections(model, state, lod, camera, head, head_translation, sel);
  const Level fixed = mode == LodMode::Strips     ? Level::Strip
                      : mode == LodMode::Clusters ? Level::Cluster
                                                  : Level::Strand;
  LodStats st;
  for (int s = 0; s < ns; ++s) {
    SectionLod& L = state.section_lod[s];
    const Level cur = state.section_level[s];
    L.frames_at_level += 1;
    if (L.morph > 0.0f) {
      // the geomorph eases on by at most kMorphPerFrame of drawn displacement a frame (and
      // at least kMinMorphStep of the way, so it ends), and the parent fades in as it goes
      const float fastest = 1.0f / static_cast<float>(std::max(model.scene.lod.fade_frames, 1));
      const float step_len = std::min(
          L.morph, std::max(kMinMorphStep,
                            std::min(fastest, kMorphPerFrame / std::max(L.morph_size, 1e-9f))));
      L.morph_rate = step_len;
      L.morph -= step_len;
      if (L.morph < 1e-6f) L.morph = 0.0f;
      if (!L.hidden) st.max_jump = std::max(st.max_jump, step_len * L.morph_size);
      L.blend = 1.0f - L.morph;
      if (L.morph == 0.0f) L.fading = false;
    } else if (L.fading) {
      L.blend = std::min(
          1.0f, static_cast<float>(L.frames_at_level + 1) / static_cast<float>(L.fade_length + 1));
      if (L.blend >= 1.0f) L.fading = false;
    }
    const bool settling = L.fading || L.morph > 0.0f;
    Level target = cur;
    bool faded = false;   // a visible switch: one level, old level cross-faded out
    bool unseen = false;  // a switch on the hidden side: not drawn before or after
    if (!automatic) {
      L.hidden = false;
      if (cur != fixed && !settling) {
        target = step(cur, fixed > cur ? 1 : -1);
        faded = true;
      }
    } else {
      const SectionMeasure& m = sel.measures[s];
      const bool dwelt = L.frames_at_level >= lod.min_frames;
      if (m.occluded) {
        if (!L.hidden && (dwelt || cur == Level::Strip)) {
          L.hidden = true;
          L.fading = false;
          L.blend = 1.0f;
          L.morph = 0.0f;
          target = Level::Strip;
          unseen = true;
        }
      } else if (L.hidden) {
        L.hidden = false;
        target = m.wanted;
        unseen = true;
      } else if (!settling && dwelt && m.wanted != cur) {
        target = step(cur, m.wanted > cur ? 1 : -1);
        faded = true;
      }
    }
    if (L.hidden) st.hidden_sections += 1;
    if (target != cur) {
      Level at = cur;
      float jump = 0.0f;
      while (at != target) {
        if (target > at) {
          jump = std::max(jump, refineSection(model, state, s, at, head));
          at = step(at, 1);
        } else {
          jump = std::max(jump, coarsenSection(model, state, s, at, head));
          at = step(at, -1);
        }
        st.transitions += 1;
      }
      L.morph = 0.0f;
      L.fade_length = faded ? lod.fade_frames : 0;
      state.section_level[s] = target;
      L.frames_at_level = 0;
      L.fading = L.fade_length > 0;
      L.fade_from = cur;
      L.blend = L.fading ? 1.0f / static_cast<float>(L.fade_length + 1) : 1.0f;
      if (faded && target < cur) {
        // a visible coarsening: the parent is drawn where its children are (and invisible)
        // in the switch frame, then eases onto its own nodes while it fades in and the
        // children, still simulated, fade out (a geomorph; updateMorphs keeps its offsets)
        L.morph = 1.0f;
        L.morph_rate = 0.0f;
        L.morph_size = jump;
        L.fading = true;
        L.blend = 0.0f;
      } else if (!unseen) {
        st.max_jump = std::max(st.max_jump, jump);
      }
    }
    for (int l = 0; l < kLevelCount; ++l) {
      const Level lv = static_cast<Level>(l);
      state.simulated[l][s] = static_cast<std::uint8_t>(state.section_level[s] == lv ||
                                                        (L.fading && L.fade_from == lv));
    }
  }
  return st;
}

void updateMorphs(const Model& model, State& state) {
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    SectionLod& L = state.section_lod[s];
    if (L.morph <= 0.0f || !L.fading || L.fade_from <= state.section_level[s]) continue;
    const Level parent = state.section_level[s];
    const Level child = step(parent, 1);
    const SkeletonPool& pp = model.pool(parent);
    const SkeletonPool& cp = model.pool(child);
    const NodeState& pn = state.level(parent);
    const NodeState& cn = state.level(child);
    std::vector<Vec3>& off = state.morph_offset[levelIndex(parent)];
    int first = 0, end = 0;
    sectionSkeletons(model.sections[s], parent, first, end);
    float size = 0.0f;
    for (int p = first; p < end; ++p) {
      const int c0 = pp.child_begin[p], c1 = pp.child_begin[p + 1];
      if (c1 <= c0) continue;
      float total = 0.0f;
      for (int c = c0; c < c1; ++c) total += static_cast<float>(cp.weight(c));
      for (int i = 0; i < pp.nodeCount(p); ++i) {
        Vec3 mean = Vec3::Zero();
        for (int c = c0; c < c1; ++c)
          mean += static_cast<float>(cp.weight(c)) * cn.position(cp.node_offset[c] + i);
        const int q = pp.node_offset[p] + i;
        off[q] = mean / total - pn.position(q);
        size = std::max(size, off[q].norm());
      }
    }
    L.morph_size = size;
  }
}

void captureVelocities(const Model& model, const State& state, Selector& sel) {
  if (!sel.prepared(model)) sel.prepare(model);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int o = pool.node_offset[representative(model.sections[s], cur)];
    float* v = &sel.velocity_before[3 * static_cast<std::size_t>(sel.node_base[s])];
    for (int i = 0; i < model.sections[s].node_count; ++i) {
      v[3 * i + 0] = ns.vx[o + i];
      v[3 * i + 1] = ns.vy[o + i];
      v[3 * i + 2] = ns.vz[o + i];
    }
  }
}

void measureForces(const Model& model, State& state, double dt, Selector& sel) {
  const float inv_dt = static_cast<float>(1.0 / dt);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    SectionLod& L = state.section_lod[s];
    // a peak that decays by a tenth per frame, so a brief gust does not flip the level
    // back and forth; right after a switch the new skeletons still settle (their forces
    // are the switch's, not the hair's motion), so those frames only decay it
    L.force *= kForceHold;
    sel.measures[s].force = L.force;
    if (L.fading || L.morph > 0.0f || L.frames_at_level < 2) continue;
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int o = pool.node_offset[representative(model.sections[s], cur)];
    const float* v = &sel.velocity_before[3 * static_cast<std::size_t>(sel.node_base[s])];
    float f = 0.0f;
    for (int i = 1; i < model.sections[s].node_count; ++i) {  // the root is driven, not pushed
      const float dx = ns.vx[o + i] - v[3 * i], dy = ns.vy[o + i] - v[3 * i + 1],
                  dz = ns.vz[o + i] - v[3 * i + 2];
      f = std::max(f, pool.node_mass[o + i] * std::sqrt(dx * dx + dy * dy + dz * dz));
    }
    L.force = std::max(L.force, inv_dt * f);
    sel.measures[s].force = L.force;
  }
}

}  // namespace hairlod::lod
