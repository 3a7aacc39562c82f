#pragma once
// Skeleton dynamics (paper §4.1): angular springs as node forces, gravity, wind drag,
// inextensible segments, classic RK4, then length restore and a simple head collision.
//
// Each skeleton is an open chain of n nodes; node 0 (the root) follows the head. The
// segment lengths are held by tensions solved every force evaluation (a tridiagonal
// system per skeleton, O(n)), so RK4 integrates the constrained motion to fourth order;
// after each step the lengths are restored from the root outward and the velocities'
// stretching parts removed, which only corrects the integrator's O(dt⁵) drift.

#include <vector>

#include "core/controls.h"
#include "core/model.h"
#include "core/state.h"
#include "sim/head_motion.h"
#include "sim/wind.h"

namespace hairlod::sim {

/// Inputs shared by every skeleton during one frame.
struct FrameInputs {
  int substeps = 1;
  double t0 = 0.0;                   // s, frame start
  double dt = 0.0;                   // s, one sub-step
  std::vector<HeadKinematics> head;  // (2·substeps+1) at t0 + j·dt/2
  WindField wind;                     // at the frame's midpoint
  Vec3 gravity{0, 0, 0};             // m/s²
  bool head_collision = true;        // push nodes out of the head's collision ellipsoid

  /// Fills the inputs for a frame of length frame_dt starting at t0. Reuses storage.
  void prepare(const Model& model, const Controls& controls, double t0, double frame_dt);
};

struct DynamicsStats {
  float max_length_error = 0.0f;  // relative, after the frame
  float max_penetration = 0.0f;   // m, into the collision ellipsoid after the frame
  int contacts = 0;               // nodes pushed out of the head in the last sub-step
  int active_skeletons = 0;
};

/// Integrates, over one frame, every skeleton of `level` whose section is at that level
/// (section_level[s] == level). Blocks of kLanes skeletons run in parallel with oneTBB;
/// the result does not depend on the number of threads.
DynamicsStats integrateLevel(const Model& model, State& state, Level level, const FrameInputs& in);

}  // namespace hairlod::sim
