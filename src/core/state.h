#pragma once
// State: everything step() changes: node positions and velocities of every level,
// the level each section is at, time, and the statistics of the last step.

#include <array>
#include <cstdint>
#include <vector>

#include "core/model.h"

namespace hairlod {

/// Positions and velocities of every node of one level, structure-of-arrays.
struct NodeState {
  std::vector<float> px, py, pz;  // (nnode) m, world frame
  std::vector<float> vx, vy, vz;  // (nnode) m/s

  void resize(int n);
  Vec3 position(int i) const { return {px[i], py[i], pz[i]}; }
  Vec3 velocity(int i) const { return {vx[i], vy[i], vz[i]}; }
  void setPosition(int i, const Vec3& p) {
    px[i] = p.x();
    py[i] = p.y();
    pz[i] = p.z();
  }
  void setVelocity(int i, const Vec3& v) {
    vx[i] = v.x();
    vy[i] = v.y();
    vz[i] = v.z();
  }
};

/// What the last step measured (written to stats.json per frame).
struct StepStats {
  double dyn_ms = 0.0;            // dynamics, wall clock
  double collide_ms = 0.0;        // collision detection and response, wall clock
  int active_skeletons = 0;       // skeletons simulated this step
  int resets = 0;                 // skeletons restarted from rest after a numerical breakdown
  int refined_substeps = 0;         // block sub-steps redone as two halves (taut hair)
  int substeps = 0;               // RK4 sub-steps taken (more than asked where needed)
  int hidden_sections = 0;
  int transitions = 0;
  float max_transition_jump_mm = 0.0f;
  float max_penetration_mm = 0.0f;  // deepest node inside the collision ellipsoid after response
  int hair_contacts = 0;            // nodes in contact with the head this step
  float max_length_error = 0.0f;    // largest |segment length / rest - 1| after the step
  std::array<int, kLevelCount> sections_at{0, 0, 0};
};

struct State {
  double time = 0.0;                         // s
  std::int64_t frame = 0;                    // frames stepped
  std::array<NodeState, kLevelCount> nodes;  // indexed by levelIndex(Level)
  std::vector<Level> section_level;          // (nsection)
  StepStats stats;

  NodeState& level(Level l) { return nodes[levelIndex(l)]; }
  const NodeState& level(Level l) const { return nodes[levelIndex(l)]; }
};

}  // namespace hairlod
