#pragma once
// The whole simulation of one frame: step(model, state, controls, dt).
// It touches no file, window or GPU.

#include "core/controls.h"
#include "core/model.h"
#include "core/state.h"
#include "sim/dynamics.h"

namespace hairlod::sim {

/// Which levels sections start at (and stay at until level-of-detail selection exists).
enum class LodMode { Strands, Clusters, Strips, Auto };
/// Parses "strands|clusters|strips|auto"; returns false for anything else.
bool parseLodMode(const std::string& s, LodMode& mode);

/// A state at rest: every skeleton of every level in its rest shape, carried by the head
/// pose at time 0 with the head's velocity; sections at the level `mode` names.
State makeState(const Model& model, const Controls& controls, LodMode mode);

/// Scratch reused between steps so that step() allocates nothing after the first frame.
struct Stepper {
  FrameInputs inputs;
};

/// Advances the state by one frame of length dt (s): per active level, model.scene
/// .physics.substeps RK4 sub-steps with length restore and head collision; fills
/// state.stats.
void step(const Model& model, State& state, const Controls& controls, double dt, Stepper& scratch);
/// The same with a throwaway scratch (allocates; for tests and simple hosts).
void step(const Model& model, State& state, const Controls& controls, double dt);

}  // namespace hairlod::sim
