#pragma once
// HairDensity: hair–hair as a continuum (physics.hair_hair "volume"), after Petrovic, Henne
// and Anderson (2005) and McAdams, Selle, Ward, Sifakis and Teran (2009). Instead of pairs of
// swept spheres meeting, the hair's mass and momentum are splatted each frame onto a uniform
// grid (trilinear weights, cell h) and the grid's velocity u = Σ m v w / Σ m w is made to stop
// compressing the hair where it is packed:
//
//  - a cell is packed where its density ρ_c (the mean of its corners', strands per m³) exceeds
//    its target ρ_t = (1 + tolerance) · max(ρ̄, ρ_r): ρ̄ the median density of the cells the
//    hair fills at rest, ρ_r the rest density the hair in the cell carries (each sample's
//    density in the rest shape, splatted with its mass: roots crowd at the scalp, a strip's
//    clusters overlap, and that packing is the style's, not a collision);
//  - in packed cells the velocity may not converge, and well beyond the target it must spread:
//        ∇·u ≥ s_c, s_c = 0 while ρ_c / ρ_t − 1 ≤ b (kSpreadBand, 2), else
//        s_c = min(stiffness · (ρ_c / ρ_t − 1 − b) / dt, max_push / (h · dt))
//    (unilateral: expanding hair is left alone; hair packed beyond the band is spread by
//    `stiffness` of its excess a frame, no faster than max_push a frame across a cell). The
//    divergence of a cell is (1/4h) Σ over its corners of s·u (s the corner's ±1 signs), so moving
//    each of its n free corners by κ s, κ = (s_c − ∇·u) · 4h / (3n), meets the constraint; corners
//    inside a solid (the head, the body) are not free, so hair packed against the head spreads away
//    from it. `kIterations` Gauss–Seidel sweeps go over the packed cells in eight colours
//    (cells of one colour share no corner: independent of order and threads);
//  - each node takes the change of the grid's velocity where it is (FLIP), as a velocity only
//    (cut so that it moves the node at most max_push over the next frame); and friction draws
//    it toward the grid's velocity by friction × min(1, ρ/ρ_t) a frame (velocity smoothing:
//    hair in contact moves together, sliding hair is slowed);
//  - each node keeps the support a (NodeState ax, ay, az), a ← a + Δu/dt (at most
//    kMaxSupport; 0 once its samples lie in no packed cell), which the next frame's dynamics
//    applies at every sub-step: hair lying on hair is held through the frame, and the
//    projection has almost nothing left to do once it rests (warm starting).
//
// Every level splats the mass it stands for where it lies: a strand one strand at each node, a
// cluster its strands, a strip its clusters' strands at its clusters' centre lines across its
// width (the node ± its core half width), so a strip weighs its strands and the density does
// not depend on the level; a section fading between two levels splats each level's share of
// its hair (its blend). The cost is linear in the simulated nodes (a splat and a read of
// eight vertices each) and in the grid's cells, and so follows the level of detail.
// Deterministic for any thread count: samples are splatted in fixed parts summed in order.
#include <array>
#include <cstdint>
#include <vector>

#include "collide/distance_field.h"
#include "core/lanes.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::collide {

/// A solid the hair packs against (the head, the body): its signed distance field and where it
/// is (world = R·p + T). Grid vertices inside it take no correction, so packed hair spreads
/// away from it rather than into it.
struct DensitySolid {
  const DistanceField* field = nullptr;
  Mat3 R = Mat3::Identity();
  Vec3 T = Vec3::Zero();
};

struct DensityParams {
  float cell = 0.0f;        // m, grid cell; 0: the mean rest segment length
  float stiffness = 0.1f;   // fraction of the excess packing relaxed a frame
  float tolerance = 0.5f;   // packed beyond ρ̄ (1 + tolerance)
  float friction = 0.1f;    // velocity smoothing toward the grid's a frame
  float max_push = 0.002f;  // m, the most a node moves a frame
  float dt = 1.0f / 30.0f;  // s, the frame
  DensitySolid solids[2];   // (empty fields: none)
};

/// m: a hair–hair push (of either model) that moves hair more than this over a frame is a
/// large one (hair_pushes_large): hair that has settled moves less.
constexpr float kLargePush = 1e-4f;

struct DensityStats {
  int samples = 0;        // splatted points (hair_volumes)
  int packed = 0;         // samples in packed cells (hair_contacts)
  int pushes = 0;         // samples moved by the constraint (more than 1 µm; hair_pushes)
  int capped = 0;         // of those, moves cut to max_push
  int large = 0;          // of those, moves of more than kLargePush
  float max_push = 0.0f;  // m, the largest move
};

class HairDensity {
 public:
  /// One frame's hair–hair response for every simulated skeleton of `state`.
  DensityStats resolve(const Model& model, State& state, const DensityParams& params);

  static constexpr int kIterations = 8;

 private:
  struct Sample {
    float x, y, z, m;  // position, mass (strands)
    float vx, vy, vz;  // velocity
    float rest;        // its density in the rest shape (its level alone)
  };
  struct Run {
    int level, skeleton, first, width, nodes;  // first sample; samples per node (a strip's
                                               //   clusters); nodes
  };
  void prepare(const Model& model, const DensityParams& params);
  int gatherSamples(const Model& model, const State* state, int rest_level);
  // the grid around the samples: mass and velocity per vertex, and each cell's density
  void splat(int count);
  // trilinear read of vertex array f (ρ, u) at sample s
  void read(const std::vector<std::array<float, 4>>& f, const Sample& s, float out[4]) const;

  std::size_t vertex(int i, int j, int k) const { return (std::size_t(k) * ny_ + j) * nx_ + i; }
  std::size_t cellIndex(int i, int j, int k) const {
    return (std::size_t(k) * (ny_ - 1) + j) * (nx_ - 1) + i;
  }

  std::uint64_t model_id_ = 0;
  float cell_param_ = -1.0f;
  float h_ = 0.0f;        // m, the cell
  float h_frame_ = 0.0f;  // m, this frame's (larger where the hair's bounds need it)
  float target_ = 0.0f;   // ρ̄, strands per m³ (before the tolerance)
  std::vector<Run> runs_;
  std::vector<Sample> samples_;
  float ox_ = 0, oy_ = 0, oz_ = 0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  static constexpr int kParts = 4;
  std::array<std::vector<::hairlod::lanes::F8>, kParts> mass_;  // per part: m, m·v, m·ρ_r
  std::vector<std::array<float, 4>> grid_;   // per vertex: ρ, u (this frame's, then projected)
  std::vector<float> grid_rest_;             // per vertex: ρ_r
  std::vector<std::array<float, 4>> start_;  // per vertex: ρ, u before the projection
  std::vector<float> cell_rho_;              // per cell (0: not all corners hold hair)
  std::vector<float> cell_target_;           // per cell: its ρ_t
  std::vector<std::uint8_t> solid_;          // per vertex: 0 unknown, 1 free, 2 in a solid
  // per level, each skeleton's first sample at rest (its level's every skeleton in order) and
  // each sample's rest density
  std::array<std::vector<int>, kLevelCount> rest_first_;
  std::array<std::vector<float>, kLevelCount> rest_;
  std::array<std::vector<std::array<int, 3>>, 8> packed_;  // the packed cells, by colour
  std::vector<::hairlod::lanes::F8> final_;  // per vertex: ρ, u projected, its change, and
                                             //   its cell's ρ_t (negative: packed)
};

}  // namespace hairlod::collide
