#include "lod/geometry.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/frames.h"
#include "lod/selection.h"
#include "lod/strands.h"
#include "lod/transition.h"

namespace hairlod::lod {
namespace {

constexpr int kMaxRing = 16;

// Loop (and the cubic B-spline boundary rule) pulls a regular m-gon ring in to about
// (4 + 2 cos(2π/m)) / 6 of its radius; control rings are drawn out by the inverse
float ringScale(int m) {
  return 6.0f / (4.0f + 2.0f * std::cos(static_cast<float>(2.0 * kPi) / static_cast<float>(m)));
}

void normalizeTangents(float* x, float* y, float* z, int count) {
  for (int k = 0; k < count; ++k) {
    const float l = std::sqrt(x[k] * x[k] + y[k] * y[k] + z[k] * z[k]);
    const float w = l > 1e-20f ? 1.0f / l : 0.0f;
    x[k] *= w;
    y[k] *= w;
    z[k] *= w;
  }
}

// a curve's points from its nodes (the four-point scheme level by level: the stencil
// table's points with a quarter of its arithmetic), with central-difference tangents
void refineCurve(const Vec3* nodes, int n, int depth, HairGeometry& g, int first) {
  const int np = geom::subdividedPointCount(n, depth);
  std::array<float, kMaxNodes> nx, ny, nz;
  for (int i = 0; i < n; ++i) {
    nx[i] = nodes[i].x();
    ny[i] = nodes[i].y();
    nz[i] = nodes[i].z();
  }
  float* px = g.px.data() + first;
  float* py = g.py.data() + first;
  float* pz = g.pz.data() + first;
  geom::subdivideCurve(nx.data(), ny.data(), nz.data(), n, depth, px, py, pz);
  float* tx = g.tx.data() + first;
  float* ty = g.ty.data() + first;
  float* tz = g.tz.data() + first;
  for (int k = 0; k < np; ++k) {
    const int a = std::max(k - 1, 0), b = std::min(k + 1, np - 1);
    const float dx = px[b] - px[a], dy = py[b] - py[a], dz = pz[b] - pz[a];
    const float l = std::sqrt(dx * dx + dy * dy + dz * dz);
    const float w = l > 1e-20f ? 1.0f / l : 0.0f;
    tx[k] = dx * w;
    ty[k] = dy * w;
    tz[k] = dz * w;
  }
}

// control points (and their tangents) of a strip or cluster skeleton from its drawn nodes
int controlPoints(const Model& model, const State& state, Level level, int k, int sec, int ring,
                  float* cx, float* cy, float* cz, float* ctx, float* cty, float* ctz) {
  const SkeletonPool& pool = model.pool(level);
  const int o = pool.node_offset[k], n = pool.nodeCount(k);
  std::array<Vec3, kMaxNodes> x;
  std::array<Frame, kMaxNodes> f;
  for (int i = 0; i < n; ++i) x[i] = state.drawnPosition(level, o + i, sec);
  nodeFrames([&](int i) { return x[i]; }, n, rootFrame(pool, k, state.head_rotation), f.data());
  const int cols = level == Level::Strip ? 2 : ring;
  const float scale = ringScale(ring);
  std::array<float, kMaxRing> cs, sn;
  for (int c = 0; c < ring; ++c) {
    const float a =
        static_cast<float>(2.0 * kPi) * static_cast<float>(c) / static_cast<float>(ring);
    cs[c] = std::cos(a);
    sn[c] = std::sin(a);
  }
  for (int i = 0; i < n; ++i) {
    const Vec3 t = (x[std::min(i + 1, n - 1)] - x[std::max(i - 1, 0)]).normalized();
    for (int c = 0; c < cols; ++c) {
      Vec3 p;
      if (level == Level::Strip) {
        const Vec3 h = f[i].toWorld(pool.half_width.empty() ? Vec3(0, pool.radius[o + i], 0)
                                                            : pool.half_width[o + i]);
        p = c == 0 ? Vec3(x[i] - h) : Vec3(x[i] + h);
      } else {
        // the ring lies across the segment into the node (at the root: the first segment)
        const Frame& fr = f[std::max(i, 1)];
        const float r = pool.radius[o + i] * scale;
        p = x[i] + r * (cs[c] * fr.x + sn[c] * fr.y);
      }
      const int v = i * cols + c;
      cx[v] = p.x();
      cy[v] = p.y();
      cz[v] = p.z();
      ctx[v] = t.x();
      cty[v] = t.y();
      ctz[v] = t.z();
    }
  }
  return n * cols;
}

}  // namespace

void GeometryTables::build(const Model& model) {
  const LodDesc& lod = model.scene.lod;
  ring_points_ = std::clamp(lod.ring_points, 3, kMaxRing);
  max_depth_ = std::clamp(lod.max_depth, 0, geom::kMaxSurfaceDepth);
  curves_.assign(static_cast<std::size_t>(kMaxNodes + 1) * (max_depth_ + 1), geom::CurveStencils{});
  for (const Section& s : model.sections) {
    const int n = s.node_count;
    if (n < 2 || n > kMaxNodes || curves_[n * (max_depth_ + 1)].control_points != 0) continue;
    for (int d = 0; d <= max_depth_; ++d)
      curves_[n * (max_depth_ + 1) + d] = geom::buildCurveStencils(n, d);
    surfaces_.add(geom::SurfaceKind::Strip, n, 2, max_depth_);
    surfaces_.add(geom::SurfaceKind::Cluster, n, ring_points_, max_depth_);
  }
}

const geom::CurveStencils* GeometryTables::curve(int nodes, int depth) const {
  if (nodes < 2 || nodes > kMaxNodes || depth < 0 || depth > max_depth_) return nullptr;
  const geom::CurveStencils& t = curves_[nodes * (max_depth_ + 1) + depth];
  return t.control_points == 0 ? nullptr : &t;
}

const geom::SurfaceTable* GeometryTables::surface(Level level, int nodes, int depth) const {
  if (level == Level::Strip) return surfaces_.find(geom::SurfaceKind::Strip, nodes, 2, depth);
  return surfaces_.find(geom::SurfaceKind::Cluster, nodes, ring_points_, depth);
}

int surfaceDepth(int curve_depth) {
  return std::max(curve_depth - 1, 0);
}

int subdivisionDepth(float pixels, int nodes, const LodDesc& lod) {
  const float edge = pixels / (static_cast<float>(std::max(nodes - 1, 1)) * lod.pixels_per_edge);
  int d = 0;
  while (d < lod.max_depth && static_cast<float>(1 << d) < edge) ++d;
  return d;
}

void buildGeometry(const Model& model, const State& state, const CameraView& camera,
                   const GeometryTables& tables, HairGeometry& g) {
  const int nsec = static_cast<int>(model.sections.size());
  const int h = model.hybrid;
  // plans: what each section draws, and where in the output it goes (serial: cheap)
  std::vector<SectionPlan>& plans = g.plans;
  plans.resize(nsec);
  int curves = 0, points = 0, pieces = 0, vertices = 0, strand_pieces = 0;
  g.section_depth.resize(nsec);
  for (int s = 0; s < nsec; ++s) {
    const Section& S = model.sections[s];
    const SectionLod L =
        s < static_cast<int>(state.section_lod.size()) ? state.section_lod[s] : SectionLod{};
    SectionPlan& p = plans[s];
    p = SectionPlan{};
    p.curve = curves;
    p.point = points;
    p.piece = pieces;
    p.vertex = vertices;
    p.strand_piece = strand_pieces;
    g.section_depth[s] = 0;
    if (L.hidden) continue;
    const Level cur = state.section_level[s];
    p.level[0] = cur;
    p.alpha[0] = L.fading ? L.blend : 1.0f;
    p.count = 1;
    if (L.fading && L.fade_from != cur) {
      p.level[1] = L.fade_from;
      p.alpha[1] = 1.0f - L.blend;
      p.count = 2;
    }
    const SkeletonPool& pool = model.pool(cur);
    const int k = representative(S, cur), o = pool.node_offset[k];
    const float px = camera.screenLength(state.drawnPosition(cur, o, s),
                                         state.drawnPosition(cur, o + pool.nodeCount(k) - 1, s));
    p.depth = std::min(subdivisionDepth(px, S.node_count, model.scene.lod), tables.maxDepth());
    g.section_depth[s] = static_cast<std::uint8_t>(p.depth);
    for (int j = 0; j < p.count; ++j) {
      int first = 0, end = 0;
      sectionSkeletons(S, p.level[j], first, end);
      if (p.level[j] == Level::Strand) {
        const geom::CurveStencils* t = tables.curve(S.node_count, p.depth);
        const int nc = (end - first) * h;
        curves += nc;
        points += nc * (t ? t->pointCount() : 0);
        strand_pieces += 1;
      } else {
        const geom::SurfaceTable* t =
            tables.surface(p.level[j], S.node_count, surfaceDepth(p.depth));
        pieces += end - first;
        vertices += (end - first) * (t ? t->vertexCount() : 0);
      }
    }
  }
  for (auto* a : {&g.px, &g.py, &g.pz, &g.tx, &g.ty, &g.tz}) a->resize(points);
  for (auto* a : {&g.sx, &g.sy, &g.sz, &g.stx, &g.sty, &g.stz}) a->resize(vertices);
  g.curve_first.resize(static_cast<std::size_t>(curves) + 1);
  g.curve_first[curves] = points;
  g.curve_strand.resize(curves);
  g.surfaces.resize(pieces);
  g.strands.resize(strand_pieces);

  tbb::parallel_for(0, nsec, [&](int s) {
    const SectionPlan& p = plans[s];
    const Section& S = model.sections[s];
    const int n = S.node_count;
    int curve = p.curve, point = p.point, piece = p.piece, vertex = p.vertex;
    int strand_piece = p.strand_piece;
    for (int j = 0; j < p.count; ++j) {
      const Level level = p.level[j];
      int first = 0, end = 0;
      sectionSkeletons(S, level, first, end);
      if (level == Level::Strand) {
        const geom::CurveStencils* t = tables.curve(n, p.depth);
        if (!t) continue;
        g.strands[strand_piece++] = StrandPiece{curve, (end - first) * h, s, p.alpha[j]};
        const NodeState& ns = state.level(Level::Strand);
        const SkeletonPool& pool = model.pool(Level::Strand);
        std::array<Vec3, kMaxNodes> x;
        thread_local std::vector<Vec3> rendered;
        rendered.resize(static_cast<std::size_t>(kMaxNodes) * h);
        for (int k = first; k < end; ++k) {
          const int o = pool.node_offset[k];
          for (int i = 0; i < n; ++i) x[i] = ns.position(o + i);
          hybridStrands(model, k, x.data(), state.head_rotation, rendered.data());
          for (int r = 0; r < h; ++r) {
            g.curve_first[curve] = point;
            g.curve_strand[curve] = k * h + r;
            refineCurve(rendered.data() + r * n, n, p.depth, g, point);
            point += t->pointCount();
            curve += 1;
          }
        }
      } else {
        const geom::SurfaceTable* t = tables.surface(level, n, surfaceDepth(p.depth));
        if (!t) continue;
        std::array<float, kMaxNodes * kMaxRing> cx, cy, cz, ctx, cty, ctz;
        for (int k = first; k < end; ++k) {
          controlPoints(model, state, level, k, s, tables.ringPoints(), cx.data(), cy.data(),
                        cz.data(), ctx.data(), cty.data(), ctz.data());
          geom::applySurface(*t, cx.data(), cy.data(), cz.data(), g.sx.data() + vertex,
                             g.sy.data() + vertex, g.sz.data() + vertex);
          geom::applySurface(*t, ctx.data(), cty.data(), ctz.data(), g.stx.data() + vertex,
                             g.sty.data() + vertex, g.stz.data() + vertex);
          normalizeTangents(g.stx.data() + vertex, g.sty.data() + vertex, g.stz.data() + vertex,
                            t->vertexCount());
          g.surfaces[piece++] = SurfacePiece{t, vertex, s, k, level, p.alpha[j]};
          vertex += t->vertexCount();
        }
      }
    }
  });
}

}  // namespace hairlod::lod
