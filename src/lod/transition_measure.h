#pragma once
// TransitionMeasure: how far a switch of level moves the drawn hair beyond its own motion
// (max_transition_jump_mm in stats.json).
//
// For each section that is fading (it switched this frame, or is still blending: its old
// level is simulated on beside the new one), every drawn point of its new level
// (lod/drawn_points.h) is compared with where the old level shows that point: for a
// refinement, the child placed from its parent's current nodes (placeChild, the placement a
// refinement makes); for a coarsening, the parent put where its children's mean shows it
// (parentFromChildren). With D(t) the drawn point less that shadow, the jump of a frame is
// |D(t) − D(t − 1)|, D taken as 0 on the frame before the switch (the old level drew the hair
// where it shows it): a pop — a refinement's push out of the head, a geomorph's step, a level
// that drifts from the other — shows; the motion both levels share does not. Sections that
// switch while out of sight (not drawn on one side) are not measured.

#include <array>
#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/state.h"

namespace hairlod::lod {

class TransitionMeasure {
 public:
  /// After the frame's step (dynamics, collisions, geomorphs): the largest jump (m).
  float measure(const Model& model, const State& state);

 private:
  void prepare(const Model& model);
  std::uint64_t model_id_ = 0;
  // per level: each skeleton's first drawn point, and D of every drawn point last frame
  std::array<std::vector<int>, kLevelCount> first_;
  std::array<std::vector<Vec3>, kLevelCount> offset_;
  // per section: the level whose D was kept last frame (-1: none)
  std::vector<int> kept_level_;
};

}  // namespace hairlod::lod
