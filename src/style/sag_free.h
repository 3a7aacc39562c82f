#pragma once
// Sag-free styling (Hsu et al., "Sag-Free Initialization for Strand-Based Hybrid Hair
// Simulation", SIGGRAPH 2023): the springs' rest targets solved so that the styled shape,
// hanging from its root under gravity, is a static equilibrium.
//
// With the springs' energy of core/rod_energy.h, the force on the nodes is linear in the
// joints' g_i = ∂E_i/∂a_i = K_i (a_i − ρ_i). At the styled shape x* the equilibrium of node
// i+1, −ē_i + ē_{i+1} + m_{i+1} g − T_i d_i + T_{i+1} d_{i+1} = 0 (ē_i the adjoint of segment
// i, T_i its tension), fixes T_i = d_i·R and ē_i = (I − d_i d_iᵀ) R with R = ē_{i+1} +
// T_{i+1} d_{i+1} + m_{i+1} g, from the tip inward; ē_i is linear in g_i given the joints
// beyond it, so each g_i follows in turn (its part along a_i does nothing: taken 0), and
// ρ_i = a_i − K_i⁻¹ g_i. O(n) per skeleton, exact (no iteration).
//
// Springs hold what a joint's torque can: a target far from the styled direction (|ρ − a|
// beyond `cap`) makes the joint as stiff as k·|ρ| and is capped; where it is, the styled
// shape is not an equilibrium and the hair settles (onto the head, where it lies on it).

#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

struct SagFreeStats {
  int skeletons = 0;
  int joints = 0;
  int capped = 0;                // joints whose target was capped
  float max_target_change = 0;   // largest |ρ − r| (r the styled local direction)
  float mean_target_change = 0;  // over the joints
};

/// Sets pool.rest_target for every skeleton (its node_mass set) so that its rest shape hangs
/// still under `gravity` (head frame) with the springs of `physics`.
SagFreeStats solveSagFree(SkeletonPool& pool, const PhysicsDesc& physics, const Vec3& gravity,
                          float cap);

}  // namespace hairlod::style
