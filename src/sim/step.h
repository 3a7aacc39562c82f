#pragma once
// The whole simulation of one frame: step(model, state, controls, dt).
// It touches no file, window or GPU.

#include "collide/collision.h"
#include "core/controls.h"
#include "core/model.h"
#include "core/state.h"
#include "lod/selection.h"
#include "lod/transition_measure.h"
#include "sim/drawn_penetration.h"
#include "sim/dynamics.h"

namespace hairlod::sim {

using hairlod::LodMode;
using hairlod::parseLodMode;

/// A state at rest: every skeleton of every level in its rest shape, carried by the head
/// pose at time 0 with the head's velocity; sections at the level `mode` names (Auto: the
/// level controls.camera at time 0 asks for). step() then follows controls.lod_mode.
State makeState(const Model& model, const Controls& controls, LodMode mode);
/// The same with controls.lod_mode.
State makeState(const Model& model, const Controls& controls);

/// Scratch reused between steps so that step() allocates nothing after the first frame.
/// What it keeps for a model is keyed on Model::id: given another model, it rebuilds that
/// first and steps the new model as a new Stepper would.
struct Stepper {
  FrameInputs inputs;
  lod::Selector selector;
  collide::CollisionWorld collision_world;  // the head's and body's hierarchies (built once)
  collide::CollisionScratch collision;
  DrawnPenetration drawn;             // max_penetration_mm and the same before the response
  lod::TransitionMeasure transition;  // max_transition_jump_mm
  std::vector<Level> levels_before;   // each section's level before the frame's switches
  std::vector<int> placed;            // skeletons a refinement placed this frame
  // placed hair taken out of the head and body (placedOutside): a refinement's children, the
  // strands a coarser section shows (strandCurves), the transition measure's shadows
  collide::CollisionScratch placement;
  lod::PlacedNodes placed_nodes;    // the rendered strands' placements
  collide::CollisionParams params;  // the last step's collision parameters
  collide::RigidMotion head_end;    // the head's motion at the end of the last step
};

/// What hair placed from a coarser level's nodes takes before it is drawn or simulated: the
/// head pass alone (collide::resolveSkeletons) with `params`, the head moving by `head`, with
/// the stepper's world and its placement scratch. The same function for a refinement's
/// children, the rendered strands of coarser sections and the transition measure's shadows, so
/// that each lands where the others show it.
lod::PlaceOutside placedOutside(const Model& model, Stepper& stepper,
                                const collide::RigidMotion& head,
                                const collide::CollisionParams& params);

/// The collision parameters of a model's scene and the frame's controls.
collide::CollisionParams collisionParams(const Model& model, const Controls& controls);

/// Advances the state by one frame of length dt (s): level-of-detail selection and
/// transitions (lod::updateLevels, through controls.camera; a refinement's children are
/// then taken out of the head and body, collide::resolveSkeletons), then per simulated
/// level model.scene.physics.substeps (or more) RK4 sub-steps with length restore, then
/// hair–hair, head and body collisions (collide::collide); fills state.stats, the drawn
/// measures included (DrawnPenetration after the dynamics and after the collisions,
/// lod::TransitionMeasure).
void step(const Model& model, State& state, const Controls& controls, double dt, Stepper& scratch);
/// The same with a throwaway scratch (allocates; for tests and simple hosts).
void step(const Model& model, State& state, const Controls& controls, double dt);

}  // namespace hairlod::sim
