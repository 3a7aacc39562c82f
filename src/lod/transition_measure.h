#pragma once
// TransitionMeasure: how far a switch of level moves the drawn hair beyond its own motion
// (max_transition_jump_mm in stats.json).
//
// For each section that is fading (it switched this frame, or is still blending: its old
// level is simulated on beside the new one), every drawn point of its new level
// (lod/drawn_points.h) is held against two estimates of where the hair would have gone
// without a pop:
//  - the old level's motion (its shadow): where the old level shows that point — for a
//    refinement, the child placed from its parent's current nodes (placeChild, the placement a
//    refinement makes, then taken out of the head and body as the refinement takes it); for a
//    coarsening, the parent where its children's mean shows it
//    (parentFromChildren). With D(t) the drawn point less that shadow, the residual is
//    |D(t) − D(t − 1)|, D taken as 0 before the switch (the old level drew the hair where it
//    shows it);
//  - the point's own inertia: the drawn points of the nodes carried one frame by their
//    velocities (x + v·dt), from the frame before (on the switch frame, from the new level
//    as the switch placed it, before anything moved it).
// A point's jump is the smaller residual: a pop — a push out of the head after a placement,
// a geomorph's step, a placement that lands away from what the old level showed — is
// explained by neither; ordinary motion, where the levels drift apart (strands of one
// cluster swing apart in a shake) or the hair accelerates, by one of them. Sections that
// switch while out of sight (not drawn on one side) are not measured.

#include <array>
#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/state.h"
#include "lod/transition.h"

namespace hairlod::lod {

class TransitionMeasure {
 public:
  /// Right after the frame's switches, before anything moves the hair: the sections that
  /// switched this frame keep where their new level's inertia takes its drawn points over
  /// the frame of length dt.
  void switched(const Model& model, const State& state, double dt);
  /// After the frame's step (dynamics, collisions, geomorphs): the largest jump (m). With
  /// `outside`, a refinement's shadow (its children placed from the old level) is taken out
  /// of the head and body as the refinement took them (PlaceOutside), so that it is where
  /// the old level shows the hair: what a refinement places, and what a cache of a coarser
  /// section holds.
  float measure(const Model& model, const State& state, double dt,
                const PlaceOutside* outside = nullptr);

 private:
  void prepare(const Model& model);
  std::uint64_t model_id_ = 0;
  // per level: each skeleton's first drawn point, and per drawn point D last frame and where
  // its inertia takes it this frame
  std::array<std::vector<int>, kLevelCount> first_;
  std::array<std::vector<Vec3>, kLevelCount> offset_, predicted_;
  // per section: the level whose D (and whose prediction) is kept (-1: none)
  std::vector<int> kept_level_, predicted_level_;
  PlacedNodes shadows_;  // refinements' shadows, by level
};

}  // namespace hairlod::lod
