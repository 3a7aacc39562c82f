#pragma once
// Skeleton dynamics (paper §4.1): angular springs as node forces, gravity, wind drag,
// inextensible segments, classic RK4, then length restore. (Collisions: the collide layer,
// once per frame after the dynamics.)
//
// Each skeleton is an open chain of n nodes; node 0 (the root) follows the head. The
// segment lengths are held by tensions solved every force evaluation (a tridiagonal
// system per skeleton, O(n)), so RK4 integrates the constrained motion to fourth order;
// after each step the lengths are restored from the root outward and the velocities'
// stretching parts removed. On smooth motion that corrects RK4's O(dt⁵) local error; the
// restores measure what they correct (DynamicsStats), which is far more after a collision
// response and in stiff hair (docs/ARCHITECTURE.md).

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
  double t0 = 0.0;                     // s, frame start
  double dt = 0.0;                     // s, one sub-step
  std::vector<HeadKinematics> head;    // (2·substeps+1) at t0 + j·dt/2
  WindField wind;                      // at the frame's midpoint
  Vec3 gravity{0, 0, 0};               // m/s²
  const MotionDesc* motion = nullptr;  // for head kinematics of refined sub-steps
  bool head_contacts = false;          // the head and body collide: keep their contacts
  bool hair_support = false;           // hair–hair as a volume: apply its kept support

  /// Fills the inputs for a frame of length frame_dt starting at t0. Reuses storage.
  /// `controls` must outlive the frame (its motion is read for refined sub-steps).
  void prepare(const Model& model, const Controls& controls, double t0, double frame_dt);
};

struct DynamicsStats {
  float max_length_error = 0.0f;       // relative, before the restore (every kept sub-step)
  float max_length_correction = 0.0f;  // m, the largest node move of the length restores
  int active_skeletons = 0;
  int resets = 0;   // skeletons restarted from rest after a breakdown
  int refined = 0;  // sub-steps of a block redone as two half steps
};

/// Sub-steps for a frame of frame_dt: the scene's physics.substeps, or more where explicit
/// RK4 would be unstable. The stiffest mode of a chain of segments of length l with joint
/// stiffness k and node mass m has ω ≈ 4.7·sqrt(k/m)/l (measured on this kernel), and RK4
/// is stable for ω·h < 2.78; the step is kept below 0.45·l_min·sqrt(m/k_max), with the
/// root spring counted at a quarter (its mode is about half as fast). RK4 is explicit:
/// very soft hair (k near 0) whips like a falling chain and may need more sub-steps.
/// Taut hair is handled per block inside the kernel: a segment under tension T is a
/// spring of T/L, and a sub-step that met a tension too high for its length is redone as
/// two halves (DynamicsStats::refined).
int stableSubsteps(const Model& model, double frame_dt);

/// The angular springs' energy (J) of skeleton s of `level` at the positions of `nodes`
/// (core/rod_energy.h), the head turned by `rotation`; with `force` non-null (n entries)
/// the spring forces −∂E/∂x are added there. In double precision, for tests and reports.
double springEnergy(const Model& model, Level level, int s, const NodeState& nodes,
                    const Mat3& rotation, Vec3d* force = nullptr);

/// Integrates, over one frame, every skeleton of `level` whose section is at that level
/// (section_level[s] == level). Blocks of kLanes skeletons run in parallel with oneTBB;
/// the result does not depend on the number of threads.
DynamicsStats integrateLevel(const Model& model, State& state, Level level, const FrameInputs& in);

}  // namespace hairlod::sim
