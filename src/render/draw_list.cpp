#include "render/draw_list.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

#include "geom/subdivision_curve.h"

namespace hairlod::render {
namespace {

Light makeLight(const Vec3& direction, const Vec3& color, float intensity) {
  Light l;
  l.direction = direction.normalized();
  l.color = color * intensity;
  return l;
}

// grows [lo, hi] by every `stride`-th point: the shadow frustum needs the hair's extent,
// not every point of it (the strands are smooth at that stride)
void growBounds(const std::vector<float>& x, const std::vector<float>& y,
                const std::vector<float>& z, int stride, Vec3& lo, Vec3& hi) {
  for (std::size_t k = 0; k < x.size(); k += static_cast<std::size_t>(stride)) {
    const Vec3 p(x[k], y[k], z[k]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (!x.empty()) {
    const Vec3 p(x.back(), y.back(), z.back());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
}

}  // namespace

Vec3 overlayColor(Level level) {
  switch (level) {
    case Level::Strip:
      return {0.9f, 0.15f, 0.1f};
    case Level::Cluster:
      return {0.15f, 0.8f, 0.15f};
    default:
      return {0.15f, 0.35f, 0.95f};
  }
}

void buildDrawList(const Model& model, const State& state, const lod::HairGeometry& g,
                   const lod::CameraView& camera, DrawList& out) {
  const RenderDesc& r = model.scene.render;
  const int h = std::max(model.hybrid, 1);
  const int nsec = static_cast<int>(state.section_level.size());
  out.geometry = &g;

  // strands: brightness per rendered strand, alpha and fade direction per section
  const int ncurve = g.curveCount();
  out.curve_brightness.resize(ncurve);
  out.curve_alpha.resize(ncurve);
  out.curve_flags.resize(ncurve);
  const auto jitter = [&](int rendered) {
    float j = 1.0f;
    if (!model.hybrid_color_jitter.empty() &&
        rendered < static_cast<int>(model.hybrid_color_jitter.size()))
      j = model.hybrid_color_jitter[rendered];
    else if (rendered / h < static_cast<int>(model.strand_color_jitter.size()))
      j = model.strand_color_jitter[rendered / h];
    return 1.0f + r.color_variation * (j - 1.0f);
  };
  for (int c = 0; c < ncurve; ++c) out.curve_brightness[c] = jitter(g.curve_strand[c]);
  std::fill(out.curve_alpha.begin(), out.curve_alpha.end(), 1.0f);
  std::fill(out.curve_flags.begin(), out.curve_flags.end(),
            static_cast<std::uint32_t>(Level::Strand));
  for (const lod::StrandPiece& p : g.strands) {
    const bool old_level =
        p.section >= 0 && p.section < nsec && state.section_level[p.section] != Level::Strand;
    const std::uint32_t flags =
        static_cast<std::uint32_t>(Level::Strand) | (old_level ? kFlagFadingOut : 0u);
    for (int c = p.first_curve; c < p.first_curve + p.curve_count; ++c) {
      out.curve_alpha[c] = p.alpha;
      out.curve_flags[c] = flags;
    }
  }

  // strip and cluster surfaces: alpha, fade direction, the strands each stands for
  const int npiece = static_cast<int>(g.surfaces.size());
  out.piece_alpha.resize(npiece);
  out.piece_flags.resize(npiece);
  out.piece_strands.resize(npiece);
  out.piece_width.resize(npiece);
  out.piece_sides.resize(npiece);
  for (int i = 0; i < npiece; ++i) {
    const lod::SurfacePiece& p = g.surfaces[i];
    const SkeletonPool& pool = model.pool(p.level);
    const Section& S = model.sections[p.section];
    const bool old_level = p.section < nsec && state.section_level[p.section] != p.level;
    out.piece_alpha[i] = p.alpha;
    out.piece_flags[i] = static_cast<std::uint32_t>(p.level) | (old_level ? kFlagFadingOut : 0u);
    // a strip stands for all its section's strands, a cluster for its own
    const int strands =
        p.level == Level::Strip ? S.strand_end - S.strand_begin : pool.weight(p.skeleton);
    out.piece_strands[i] = static_cast<float>(strands * h);
    const int o = pool.node_offset[p.skeleton], n = pool.nodeCount(p.skeleton);
    float width = 0.0f;
    for (int k = 0; k < n; ++k)
      width += p.level == Level::Strip && !pool.half_width.empty()
                   ? 2.0f * pool.half_width[o + k].norm()
                   : 2.0f * pool.radius[o + k];
    out.piece_width[i] = std::max(width / static_cast<float>(std::max(n, 1)), 1e-5f);
    out.piece_sides[i] = p.level == Level::Strip ? 1 : 2;
  }

  // head, camera, lights, colours
  out.head = model.head.mesh.triangleCount() > 0 ? &model.head.mesh : nullptr;
  out.head_rotation = state.head_rotation;
  out.head_translation = state.head_translation;
  out.camera = camera;
  out.key = makeLight(r.light_direction, r.light_color, r.light_intensity);
  out.fill = makeLight(r.fill_direction, r.light_color, r.fill_intensity);
  out.ambient = r.ambient;
  out.root_color =
      Vec3(model.scene.hair.color[0], model.scene.hair.color[1], model.scene.hair.color[2]);
  out.tip_color = tipColor(model.scene);
  out.head_color = r.head_color;
  out.background_top = r.background_top;
  out.background_bottom = r.background_bottom;
  out.overlay = r.overlay;

  // bounds of the shadow casters: hair, and the head's box turned with it
  Vec3 lo = Vec3::Constant(1e30f), hi = Vec3::Constant(-1e30f);
  growBounds(g.px, g.py, g.pz, 4, lo, hi);
  growBounds(g.sx, g.sy, g.sz, 4, lo, hi);
  if (!(lo.x() <= hi.x())) lo = hi = Vec3::Zero();
  out.hair_lo = lo;
  out.hair_hi = hi;
  Vec3 hlo, hhi;
  out.head_lo = out.head_hi = out.head_translation;
  if (out.head && out.head->bounds(hlo, hhi)) {
    out.head_lo = Vec3::Constant(1e30f);
    out.head_hi = Vec3::Constant(-1e30f);
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner((c & 1) ? hhi.x() : hlo.x(), (c & 2) ? hhi.y() : hlo.y(),
                        (c & 4) ? hhi.z() : hlo.z());
      const Vec3 w = out.head_rotation * corner + out.head_translation;
      out.head_lo = out.head_lo.cwiseMin(w);
      out.head_hi = out.head_hi.cwiseMax(w);
    }
  }
}

void curvesGeometry(const HairCurves& curves, const lod::CameraView& camera, const LodDesc& lod,
                    lod::HairGeometry& g) {
  const int nc = curves.curveCount();
  const int max_depth = std::clamp(lod.max_depth, 0, 4);
  // plan: every curve's depth from its first-to-last screen length
  int points = 0;
  g.curve_first.resize(static_cast<std::size_t>(nc) + 1);
  g.curve_strand.resize(nc);
  g.section_depth.clear();
  thread_local std::vector<std::uint8_t> depth;
  depth.resize(nc);
  for (int c = 0; c < nc; ++c) {
    const int o = static_cast<int>(curves.point_offset[c]), n = curves.curvePointCount(c);
    const int m = std::clamp(n, 0, kMaxNodes);
    const float px = m >= 2 ? camera.screenLength(curves.points[o], curves.points[o + m - 1]) : 0;
    depth[c] = static_cast<std::uint8_t>(
        m >= 2 ? std::min(lod::subdivisionDepth(px, m, lod), max_depth) : 0);
    g.curve_first[c] = points;
    g.curve_strand[c] = c;
    points += m >= 2 ? geom::subdividedPointCount(m, depth[c]) : m;
  }
  g.curve_first[nc] = points;
  for (auto* a : {&g.px, &g.py, &g.pz, &g.tx, &g.ty, &g.tz}) a->resize(points);
  g.surfaces.clear();
  g.strands.assign(1, lod::StrandPiece{0, nc, -1, 1.0f});
  // refine: the four-point scheme, central-difference tangents
  std::array<float, kMaxNodes> nx, ny, nz;
  for (int c = 0; c < nc; ++c) {
    const int o = static_cast<int>(curves.point_offset[c]);
    const int m = std::clamp(curves.curvePointCount(c), 0, kMaxNodes);
    const int first = g.curve_first[c], np = g.curve_first[c + 1] - first;
    for (int i = 0; i < m; ++i) {
      nx[i] = curves.points[o + i].x();
      ny[i] = curves.points[o + i].y();
      nz[i] = curves.points[o + i].z();
    }
    float* px = g.px.data() + first;
    float* py = g.py.data() + first;
    float* pz = g.pz.data() + first;
    if (m >= 2) {
      geom::subdivideCurve(nx.data(), ny.data(), nz.data(), m, depth[c], px, py, pz);
    } else {
      std::copy_n(nx.data(), m, px);
      std::copy_n(ny.data(), m, py);
      std::copy_n(nz.data(), m, pz);
    }
    for (int k = 0; k < np; ++k) {
      const int a = std::max(k - 1, 0), b = std::min(k + 1, np - 1);
      const float dx = px[b] - px[a], dy = py[b] - py[a], dz = pz[b] - pz[a];
      const float l = std::sqrt(dx * dx + dy * dy + dz * dz);
      const float w = l > 1e-20f ? 1.0f / l : 0.0f;
      g.tx[first + k] = dx * w;
      g.ty[first + k] = dy * w;
      g.tz[first + k] = dz * w;
    }
  }
}

void interpolateState(const State& a, const State& b, float t, State& out) {
  out = b;
  for (int l = 0; l < kLevelCount; ++l) {
    const NodeState& na = a.nodes[l];
    const NodeState& nb = b.nodes[l];
    NodeState& no = out.nodes[l];
    if (na.px.size() != nb.px.size()) continue;
    const float s = 1.0f - t;
    for (std::size_t i = 0; i < nb.px.size(); ++i) {
      no.px[i] = s * na.px[i] + t * nb.px[i];
      no.py[i] = s * na.py[i] + t * nb.py[i];
      no.pz[i] = s * na.pz[i] + t * nb.pz[i];
    }
  }
  const Eigen::Quaternionf qa(a.head_rotation), qb(b.head_rotation);
  out.head_rotation = qa.slerp(t, qb).toRotationMatrix();
  out.head_translation = (1.0f - t) * a.head_translation + t * b.head_translation;
  out.time = (1.0 - t) * a.time + t * b.time;
}

Eigen::Matrix4f viewProjection(const lod::CameraView& c) {
  Eigen::Matrix4f view = Eigen::Matrix4f::Identity();
  view.row(0).head<3>() = c.right.transpose();
  view.row(1).head<3>() = c.up.transpose();
  view.row(2).head<3>() = -c.forward.transpose();
  view(0, 3) = -c.right.dot(c.position);
  view(1, 3) = -c.up.dot(c.position);
  view(2, 3) = c.forward.dot(c.position);
  const float n = c.near, f = c.far;
  Eigen::Matrix4f proj = Eigen::Matrix4f::Zero();
  proj(0, 0) = 1.0f / c.tan_half_x;
  proj(1, 1) = 1.0f / c.tan_half_y;
  proj(2, 2) = -(f + n) / (f - n);
  proj(2, 3) = -2.0f * f * n / (f - n);
  proj(3, 2) = -1.0f;
  return proj * view;
}

}  // namespace hairlod::render
