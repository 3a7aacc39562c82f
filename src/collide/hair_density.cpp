#include "collide/hair_density.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "collide/hair_segments.h"
#include "core/frames.h"
#include "core/lanes.h"

namespace hairlod::collide {

namespace {

constexpr int kMaxVertices = 1 << 22;  // the grid grows its cell beyond this many vertices
constexpr int kMaxWidth = 64;          // samples across a strip at most
constexpr float kMoved = 1e-6f;        // m, a sample moved less than this was not pushed
constexpr float kMaxSupport = 40.0f;   // m/s², the most hair–hair support a node keeps
// a packed cell is spread only where its density exceeds its target by this fraction of it
// beyond the target itself; between, the hair only stops converging (HairDensity)
constexpr float kSpreadBand = 2.0f;

// Trilinear weights of point x in the grid (origin o, cell h): the lower vertex and the
// fractions along each axis.
struct Cell {
  int i, j, k;
  float fx, fy, fz;
};

inline Cell cellOf(float x, float y, float z, float ox, float oy, float oz, float inv_h) {
  const float gx = (x - ox) * inv_h, gy = (y - oy) * inv_h, gz = (z - oz) * inv_h;
  Cell c;
  c.i = static_cast<int>(std::floor(gx));
  c.j = static_cast<int>(std::floor(gy));
  c.k = static_cast<int>(std::floor(gz));
  c.fx = gx - float(c.i), c.fy = gy - float(c.j), c.fz = gz - float(c.k);
  return c;
}

// How many samples a node of skeleton s of level lv splats across its width: a strip's
// clusters, else one.
int widthSamples(const Model& model, Level lv, int s) {
  if (lv != Level::Strip || model.pool(Level::Strip).half_width.empty()) return 1;
  const Section& sec = model.sections[model.pool(Level::Strip).section[s]];
  return std::clamp(sec.cluster_end - sec.cluster_begin, 1, kMaxWidth);
}

}  // namespace

int HairDensity::gatherSamples(const Model& model, const State* state, int rest_level) {
  // the skeletons and where their samples start
  runs_.clear();
  int total = 0;
  for (int li = 0; li < kLevelCount; ++li) {
    if (state == nullptr && li != rest_level) continue;
    const Level lv = static_cast<Level>(li);
    const SkeletonPool& pool = model.pools[li];
    for (int s = 0; s < pool.skeleton_count; ++s) {
      if (state != nullptr && !sectionSimulated(*state, lv, pool.section[s])) continue;
      const int width = widthSamples(model, lv, s);
      runs_.push_back({li, s, total, width, pool.nodeCount(s)});
      total += pool.nodeCount(s) * width;
    }
  }
  if (static_cast<int>(samples_.size()) < total) samples_.resize(static_cast<std::size_t>(total));
  const Mat3 R = state != nullptr ? state->head_rotation : Mat3::Identity();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, runs_.size(), 32), [&](const auto& range) {
    Frame frames[kMaxNodes];
    for (std::size_t r = range.begin(); r != range.end(); ++r) {
      const Run& run = runs_[r];
      const Level lv = static_cast<Level>(run.level);
      const SkeletonPool& pool = model.pools[run.level];
      const int s = run.skeleton, o = pool.node_offset[s], n = pool.nodeCount(s);
      const NodeState* ns = state != nullptr ? &state->nodes[run.level] : nullptr;
      auto position = [&](int i) {
        return ns != nullptr ? ns->position(o + i) : pool.rest_position[o + i];
      };
      const Section& sec = model.sections[pool.section[s]];
      // the strands at each sample: a strip's clusters', a cluster's, a strand's one
      float mass[kMaxWidth];
      if (run.width > 1) {
        const SkeletonPool& clusters = model.pool(Level::Cluster);
        const int ncl = sec.cluster_end - sec.cluster_begin;
        for (int k = 0; k < run.width; ++k)
          mass[k] = ncl == run.width ? float(clusters.weight(sec.cluster_begin + k))
                                     : float(sec.strand_end - sec.strand_begin) / float(run.width);
        nodeFrames(position, n, rootFrame(pool, s, R), frames);
      } else {
        mass[0] = strandsOf(model, lv, s);
      }
      // a section fading between two levels simulates both: each splats its share of the
      // hair (its blend), so the section is not packed twice over
      if (state != nullptr) {
        const SectionLod& L = state->section_lod[pool.section[s]];
        if (L.fading) {
          const float share =
              state->section_level[pool.section[s]] == lv ? L.blend : 1.0f - L.blend;
          for (int k = 0; k < run.width; ++k) mass[k] *= share;
        }
      }
      const float* rest = nullptr;
      if (state != nullptr) rest = rest_[run.level].data() + rest_first_[run.level][s];
      for (int i = 0; i < n; ++i) {
        const Vec3 p = position(i);
        const Vec3 v = ns != nullptr ? ns->velocity(o + i) : Vec3::Zero();
        const Vec3 w = run.width > 1 ? stripCoreWidth(pool, o + i, frames[i]) : Vec3(Vec3::Zero());
        for (int k = 0; k < run.width; ++k) {
          const float t = run.width > 1 ? -1.0f + 2.0f * float(k) / float(run.width - 1) : 0.0f;
          const Vec3 x = p + t * w;
          const int q = run.first + i * run.width + k;
          samples_[q] = {x.x(), x.y(), x.z(), mass[k],
                         v.x(), v.y(), v.z(), rest != nullptr ? rest[i * run.width + k] : 0.0f};
        }
      }
    }
  });
  return total;
}

void HairDensity::splat(int count) {
  // the grid around the samples, an empty layer of vertices beyond them on every side
  using F8 = ::hairlod::lanes::F8;
  struct Bounds {
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  };
  tbb::combinable<Bounds> parts;
  tbb::parallel_for(tbb::blocked_range<int>(0, count, 8192), [&](const auto& r) {
    Bounds& b = parts.local();
    for (int q = r.begin(); q != r.end(); ++q) {
      const Sample& s = samples_[q];
      b.lo[0] = std::min(b.lo[0], s.x), b.hi[0] = std::max(b.hi[0], s.x);
      b.lo[1] = std::min(b.lo[1], s.y), b.hi[1] = std::max(b.hi[1], s.y);
      b.lo[2] = std::min(b.lo[2], s.z), b.hi[2] = std::max(b.hi[2], s.z);
    }
  });
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  parts.combine_each([&](const Bounds& b) {  // (min and max: the same in any order)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], b.lo[a]), hi[a] = std::max(hi[a], b.hi[a]);
  });
  if (count == 0) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.0f;
  float h = h_;
  auto dims = [&](int a) { return static_cast<int>(std::ceil((hi[a] - lo[a]) / h)) + 4; };
  while (double(dims(0)) * dims(1) * dims(2) > kMaxVertices) h *= 1.25f;
  h_frame_ = h;
  ox_ = lo[0] - h, oy_ = lo[1] - h, oz_ = lo[2] - h;
  nx_ = dims(0), ny_ = dims(1), nz_ = dims(2);
  const std::size_t nv = std::size_t(nx_) * ny_ * nz_;
  const float inv_h = 1.0f / h;
  // mass and momentum, each part into its own vertices (fixed parts: any thread count)
  tbb::parallel_for(0, kParts, [&](int part) {
    std::vector<F8>& m = mass_[part];
    if (m.size() < nv) m.resize(nv);
    std::fill(m.begin(), m.begin() + std::ptrdiff_t(nv), F8{});
    const int q0 = int(std::int64_t(count) * part / kParts);
    const int q1 = int(std::int64_t(count) * (part + 1) / kParts);
    for (int q = q0; q < q1; ++q) {
      const Sample& s = samples_[q];
      const Cell c = cellOf(s.x, s.y, s.z, ox_, oy_, oz_, inv_h);
      const float wx[2] = {1.0f - c.fx, c.fx}, wy[2] = {1.0f - c.fy, c.fy},
                  wz[2] = {1.0f - c.fz, c.fz};
      const F8 what{s.m, s.m * s.vx, s.m * s.vy, s.m * s.vz, s.m * s.rest, 0.0f, 0.0f, 0.0f};
      for (int dk = 0; dk < 2; ++dk)
        for (int dj = 0; dj < 2; ++dj) {
          const std::size_t row = (std::size_t(c.k + dk) * ny_ + (c.j + dj)) * nx_ + c.i;
          const float w = wy[dj] * wz[dk];
          m[row] += (w * wx[0]) * what;
          m[row + 1] += (w * wx[1]) * what;
        }
    }
  });
  // density (strands per m³) and velocity per vertex
  if (grid_.size() < nv) grid_.resize(nv), grid_rest_.resize(nv);
  const float inv_vol = inv_h * inv_h * inv_h;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 4096), [&](const auto& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      F8 sum = mass_[0][v];
      for (int part = 1; part < kParts; ++part) sum += mass_[part][v];
      const float inv_m = sum[0] > 0.0f ? 1.0f / sum[0] : 0.0f;
      grid_[v] = {sum[0] * inv_vol, sum[1] * inv_m, sum[2] * inv_m, sum[3] * inv_m};
      grid_rest_[v] = sum[4] * inv_m;
    }
  });
  // each cell's density: the mean of its corners', where every corner holds hair
  const std::size_t nc = std::size_t(nx_ - 1) * (ny_ - 1) * (nz_ - 1);
  if (cell_rho_.size() < nc) cell_rho_.resize(nc), cell_target_.resize(nc);
  tbb::parallel_for(0, nz_ - 1, [&](int k) {
    for (int j = 0; j < ny_ - 1; ++j)
      for (int i = 0; i < nx_ - 1; ++i) {
        float sum = 0.0f, least = 1e30f, rest = 0.0f;
        for (int c = 0; c < 8; ++c) {
          const std::size_t v = vertex(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
          sum += grid_[v][0], least = std::min(least, grid_[v][0]), rest += grid_rest_[v];
        }
        cell_rho_[cellIndex(i, j, k)] = least > 0.0f ? 0.125f * sum : 0.0f;
        cell_target_[cellIndex(i, j, k)] = 0.125f * rest;
      }
  });
}

void HairDensity::read(const std::vector<std::array<float, 4>>& f, const Sample& s,
                       float out[4]) const {
  const Cell c = cellOf(s.x, s.y, s.z, ox_, oy_, oz_, 1.0f / h_frame_);
  const float wx[2] = {1.0f - c.fx, c.fx}, wy[2] = {1.0f - c.fy, c.fy}, wz[2] = {1.0f - c.fz, c.fz};
  out[0] = out[1] = out[2] = out[3] = 0.0f;
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj) {
      const std::size_t row = vertex(c.i, c.j + dj, c.k + dk);
      for (int di = 0; di < 2; ++di) {
        const float w = wx[di] * wy[dj] * wz[dk];
        const std::array<float, 4>& a = f[row + di];
        for (int e = 0; e < 4; ++e) out[e] += w * a[e];
      }
    }
}

void HairDensity::prepare(const Model& model, const DensityParams& P) {
  if (model_id_ == model.id && cell_param_ == P.cell) return;
  model_id_ = model.id;
  cell_param_ = P.cell;
  double len = 0.0;
  int segs = 0;
  for (const SkeletonPool& pool : model.pools)
    for (int s = 0; s < pool.skeleton_count; ++s)
      for (int i = 0; i + 1 < pool.nodeCount(s); ++i, ++segs)
        len += pool.segment_length[pool.node_offset[s] + i];
  h_ = std::max(P.cell > 0.0f ? P.cell : segs > 0 ? float(len / segs) : 0.01f, 1e-4f);
  // each level at rest alone: every sample's density there (what it carries as ρ_r)
  for (int li = 0; li < kLevelCount; ++li) {
    const int count = gatherSamples(model, nullptr, li);
    splat(count);
    rest_first_[li].assign(static_cast<std::size_t>(model.pools[li].skeleton_count) + 1, count);
    for (const Run& run : runs_) rest_first_[li][run.skeleton] = run.first;
    std::vector<float>& rest = rest_[li];
    rest.resize(static_cast<std::size_t>(count));
    tbb::parallel_for(tbb::blocked_range<int>(0, count, 1024), [&](const auto& r) {
      float f[4];
      for (int q = r.begin(); q != r.end(); ++q) {
        read(grid_, samples_[q], f);
        rest[q] = f[0];
      }
    });
  }
  // ρ̄: the median density of the cells the hair fills at rest, on its finest level
  int level = kLevelCount - 1;
  while (level > 0 && model.pools[level].skeleton_count == 0) --level;
  splat(gatherSamples(model, nullptr, level));
  std::vector<float> filled;
  const std::size_t nc = std::size_t(nx_ - 1) * (ny_ - 1) * (nz_ - 1);
  for (std::size_t c = 0; c < nc; ++c)
    if (cell_rho_[c] > 0.0f) filled.push_back(cell_rho_[c]);
  target_ = 0.0f;
  if (!filled.empty()) {
    const auto mid = filled.begin() + std::ptrdiff_t(filled.size() / 2);
    std::nth_element(filled.begin(), mid, filled.end());
    target_ = *mid;
  }
}

DensityStats HairDensity::resolve(const Model& model, State& state, const DensityParams& P) {
  prepare(model, P);
  DensityStats out;
  const int count = gatherSamples(model, &state, -1);
  out.samples = count;
  if (count == 0 || target_ <= 0.0f) return out;
  splat(count);
  const std::size_t nv = std::size_t(nx_) * ny_ * nz_;
  if (start_.size() < nv) start_.resize(nv);
  std::copy(grid_.begin(), grid_.begin() + std::ptrdiff_t(nv), start_.begin());
  const float h = h_frame_, grow = 1.0f + P.tolerance;
  const float relax = P.stiffness / std::max(P.dt, 1e-6f);
  // the spreading is a position correction by another name: at most max_push a frame across
  // a cell (stopping the packing is not limited)
  const float spread = P.max_push / (h * std::max(P.dt, 1e-6f));
  // each cell's target, and the packed cells in eight colours (the parity of i, j, k: cells of
  // one colour share no corner)
  for (auto& list : packed_) list.clear();
  for (int k = 0; k < nz_ - 1; ++k)
    for (int j = 0; j < ny_ - 1; ++j)
      for (int i = 0; i < nx_ - 1; ++i) {
        const std::size_t c = cellIndex(i, j, k);
        float& t = cell_target_[c];
        t = grow * std::max(target_, t);
        if (cell_rho_[c] > t)
          packed_[(i & 1) | ((j & 1) << 1) | ((k & 1) << 2)].push_back({i, j, k});
      }
  int packed_cells = 0;
  for (const auto& list : packed_) packed_cells += static_cast<int>(list.size());
  // the corners of packed cells inside a solid (a colour at a time: no corner written twice at
  // once)
  if (solid_.size() < nv) solid_.resize(nv);
  std::fill(solid_.begin(), solid_.begin() + std::ptrdiff_t(nv), std::uint8_t{0});
  for (const std::vector<std::array<int, 3>>& list : packed_)
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 256), [&](const auto& r) {
      for (std::size_t q = r.begin(); q != r.end(); ++q)
        for (int c = 0; c < 8; ++c) {
          const int a = list[q][0] + (c & 1), b = list[q][1] + ((c >> 1) & 1),
                    e = list[q][2] + (c >> 2);
          std::uint8_t& flag = solid_[vertex(a, b, e)];
          if (flag != 0) continue;
          const Vec3 x(ox_ + h * float(a), oy_ + h * float(b), oz_ + h * float(e));
          bool inside = false;
          for (const DensitySolid& sd : P.solids) {
            if (sd.field == nullptr || sd.field->empty()) continue;
            Vec3 g;
            inside = inside || sd.field->sample(sd.R.transpose() * (x - sd.T), g) < 0.0f;
          }
          flag = inside ? 2 : 1;
        }
    });
  // the projection: packed cells may converge no faster than their packing relaxes. Gauss–
  // Seidel over the packed cells colour by colour (each colour's cells corrected in parallel,
  // in any order, exactly): each meets its constraint through its free corners,
  // κ = (wanted − ∇·u) · 4h / (3 n_free)
  for (int it = 0; it < kIterations && packed_cells > 0; ++it)
    for (const std::vector<std::array<int, 3>>& list : packed_)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 256), [&](const auto& r) {
        for (std::size_t q = r.begin(); q != r.end(); ++q) {
          const int i = list[q][0], j = list[q][1], k = list[q][2];
          const std::size_t cell = cellIndex(i, j, k);
          const float rho = cell_rho_[cell], packed = cell_target_[cell];
          float div = 0.0f;
          int free = 0;
          std::size_t corner[8];
          for (int c = 0; c < 8; ++c) {
            corner[c] = vertex(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2));
            const std::array<float, 4>& u = grid_[corner[c]];
            div += float(2 * (c & 1) - 1) * u[1] + float(2 * ((c >> 1) & 1) - 1) * u[2] +
                   float(2 * (c >> 2) - 1) * u[3];
            free += solid_[corner[c]] == 2 ? 0 : 1;
          }
          div *= 0.25f / h;
          // (stop converging; spread only beyond the band)
          const float over = rho / packed - 1.0f - kSpreadBand;
          const float wanted = over > 0.0f ? std::min(relax * over, spread) : 0.0f;
          if (div >= wanted || free == 0) continue;
          const float kappa = (wanted - div) * 4.0f * h / (3.0f * float(free));
          for (int c = 0; c < 8; ++c) {
            if (solid_[corner[c]] == 2) continue;
            std::array<float, 4>& u = grid_[corner[c]];
            u[1] += kappa * float(2 * (c & 1) - 1);
            u[2] += kappa * float(2 * ((c >> 1) & 1) - 1);
            u[3] += kappa * float(2 * (c >> 2) - 1);
          }
        }
      });
  // per vertex, what a sample reads: ρ, the projected velocity and its change
  if (final_.size() < nv) final_.resize(nv);
  // (and in the last lane, the target of the cell whose lower corner it is, negative where
  // that cell is packed: a sample reads it from its cell's first corner)
  tbb::parallel_for(0, nz_, [&](int k) {
    for (int j = 0; j < ny_; ++j)
      for (int i = 0; i < nx_; ++i) {
        const std::size_t v = vertex(i, j, k);
        const std::array<float, 4>& g = grid_[v];
        const std::array<float, 4>& b = start_[v];
        float target = 0.0f;
        if (i < nx_ - 1 && j < ny_ - 1 && k < nz_ - 1) {
          const std::size_t c = cellIndex(i, j, k);
          target = cell_rho_[c] > cell_target_[c] ? -cell_target_[c] : cell_target_[c];
        }
        final_[v] = ::hairlod::lanes::F8{g[0],        g[1],        g[2],        g[3],
                                         g[1] - b[1], g[2] - b[2], g[3] - b[3], target};
      }
  });
  // each node (but the root, which follows the head) takes the mean over its samples of the
  // grid's change of velocity where they are, and friction
  struct Acc {
    int packed = 0, pushes = 0, capped = 0, large = 0;
    float max_push = 0.0f;
  };
  tbb::combinable<Acc> acc;
  const float inv_h = 1.0f / h;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, runs_.size(), 64), [&](const auto& range) {
    Acc& a = acc.local();
    for (std::size_t r = range.begin(); r != range.end(); ++r) {
      const Run& run = runs_[r];
      const SkeletonPool& pool = model.pools[run.level];
      NodeState& ns = state.nodes[run.level];
      const int o = pool.node_offset[run.skeleton];
      const float inv = 1.0f / float(run.width);
      for (int i = 0; i < run.nodes; ++i) {
        Vec3 sum_dv = Vec3::Zero(), sum_du = Vec3::Zero();
        bool in_packed = false;
        for (int k = 0; k < run.width; ++k) {
          const Sample& s = samples_[run.first + i * run.width + k];
          const Cell c = cellOf(s.x, s.y, s.z, ox_, oy_, oz_, inv_h);
          const float wx[2] = {1.0f - c.fx, c.fx}, wy[2] = {1.0f - c.fy, c.fy},
                      wz[2] = {1.0f - c.fz, c.fz};
          ::hairlod::lanes::F8 f{};
          for (int dk = 0; dk < 2; ++dk)
            for (int dj = 0; dj < 2; ++dj) {
              const std::size_t row = vertex(c.i, c.j + dj, c.k + dk);
              const float w = wy[dj] * wz[dk];
              f += (w * wx[0]) * final_[row] + (w * wx[1]) * final_[row + 1];
            }
          const float target = final_[vertex(c.i, c.j, c.k)][7];
          const float packed = std::abs(target);
          if (target < 0.0f) a.packed += 1, in_packed = true;
          if (i == 0) continue;  // (a root splats, and follows the head)
          // the change of velocity, which moves the node at most max_push over the next frame
          Vec3 du(f[4], f[5], f[6]);
          const float l = du.norm() * P.dt;
          if (l > P.max_push) {
            du *= P.max_push / l;
            a.capped += 1;
          }
          if (l > kLargePush) a.large += 1;
          if (l > kMoved) {
            a.pushes += 1;
            a.max_push = std::max(a.max_push, std::min(l, P.max_push));
          }
          const Vec3 v = Vec3(s.vx, s.vy, s.vz) + du;
          const Vec3 around(f[1], f[2], f[3]);
          sum_du += du;
          sum_dv += du + (P.friction * std::min(f[0] / packed, 1.0f)) * (around - v);
        }
        if (i == 0) continue;
        const int node = o + i;
        ns.vx[node] += inv * sum_dv.x(), ns.vy[node] += inv * sum_dv.y(),
            ns.vz[node] += inv * sum_dv.z();
        if (!ns.hasContacts()) continue;
        // the support kept for the next frame: what held the node this frame (applied through
        // it) plus what the projection still had to add, as an acceleration; none once the
        // node is in no packed cell
        Vec3 support = Vec3::Zero();
        if (in_packed) {
          support =
              Vec3(ns.ax[node], ns.ay[node], ns.az[node]) + (inv / std::max(P.dt, 1e-6f)) * sum_du;
          const float sl = support.norm();
          if (sl > kMaxSupport) support *= kMaxSupport / sl;
        }
        ns.ax[node] = support.x(), ns.ay[node] = support.y(), ns.az[node] = support.z();
      }
    }
  });
  acc.combine_each([&](const Acc& a) {
    out.packed += a.packed, out.pushes += a.pushes, out.capped += a.capped, out.large += a.large;
    out.max_push = std::max(out.max_push, a.max_push);
  });
  return out;
}

}  // namespace hairlod::collide
