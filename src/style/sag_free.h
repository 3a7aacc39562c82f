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
// The head holds what lies on it: a node within `shell` of the head's collision ellipsoid
// rests on the scalp or on the hair beneath, so the part of its load R that points into the
// head (R·n < 0, n the ellipsoid's outward normal) is taken by a contact force λn, λ = −R·n,
// and of the load along the surface as much as friction holds (at most μλ); the springs carry
// what is left. Hair that hangs free gets no support.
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
  int supported = 0;             // nodes whose load the head took a part of
  float max_target_change = 0;   // largest |ρ − r| (r the styled local direction)
  float mean_target_change = 0;  // over the joints
};

/// The head as the solve sees it: its collision ellipsoid (head frame), the thickness of the
/// shell over it whose hair rests on it, and the friction there. shell 0: no support.
struct SagFreeSupport {
  Vec3 center{0, 0, 0};
  Vec3 radii{1, 1, 1};
  float shell = 0;
  float friction = 0;
};

/// The built head's support: hair within collision_offset + 2 cm of the collision ellipsoid
/// lies on the head (the drape's layers lie within offset + 1 cm of it, plus a wave's or a
/// curl's amplitude: style/rest_shape.cpp), with the head's friction.
SagFreeSupport headSupport(const Head& head, const PhysicsDesc& physics);

/// Sets pool.rest_target for every skeleton (its node_mass set) so that its rest shape hangs
/// still under `gravity` (head frame) with the springs of `physics`, resting on `support`.
SagFreeStats solveSagFree(SkeletonPool& pool, const PhysicsDesc& physics, const Vec3& gravity,
                          float cap, const SagFreeSupport& support = {});

}  // namespace hairlod::style
