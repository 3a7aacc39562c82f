#include "sim/step.h"

#include <chrono>

#include "sim/head_motion.h"

namespace hairlod::sim {

State makeState(const Model& model, const Controls& controls, LodMode mode) {
  State state;
  const HeadKinematics k = headKinematics(controls.motion, 0.0);
  for (int li = 0; li < kLevelCount; ++li) {
    const SkeletonPool& pool = model.pools[li];
    NodeState& ns = state.nodes[li];
    ns.resize(pool.node_total);
    for (int i = 0; i < pool.node_total; ++i) {
      const Vec3d p = pool.rest_position[i].cast<double>();
      ns.setPosition(i, k.position(p).cast<float>());
      ns.setVelocity(i, k.velocity(p).cast<float>());
    }
  }
  Level start = Level::Strip;
  if (mode == LodMode::Strands) start = Level::Strand;
  if (mode == LodMode::Clusters) start = Level::Cluster;
  lod::resetLevels(model, state, start);
  if (mode == LodMode::Auto)  // at rest every level agrees: start where the camera asks
    lod::initialLevels(model, state, lod::evaluateCamera(controls.camera, 0.0),
                       lod::HeadFrame{k.R.cast<float>(), k.omega.cast<float>()}, k.T.cast<float>());
  state.head_rotation = k.R.cast<float>();
  state.head_translation = k.T.cast<float>();
  state.head_omega = k.omega.cast<float>();
  state.stats.sections_at = {0, 0, 0};
  for (const Level l : state.section_level) state.stats.sections_at[levelIndex(l)] += 1;
  return state;
}

State makeState(const Model& model, const Controls& controls) {
  return makeState(model, controls, controls.lod_mode);
}

collide::CollisionParams collisionParams(const Model& model, const Controls& controls) {
  const PhysicsDesc& ph = model.scene.physics;
  collide::CollisionParams p;
  p.head = controls.head_collision;
  p.hair = controls.hair_collision && ph.hair_hair != PhysicsDesc::HairHair::Off;
  p.hair_hair = ph.hair_hair == PhysicsDesc::HairHair::Volume
                    ? collide::CollisionParams::HairHair::Volume
                    : collide::CollisionParams::HairHair::Pairs;
  p.density.friction = ph.hair_friction;
  p.density.stiffness = ph.hair_stiffness;
  p.density.tolerance = ph.hair_density_tolerance;
  p.density.cell = ph.hair_volume_cell;
  p.offset = ph.collision_offset;
  p.friction = ph.friction;
  p.hair_damping = ph.hair_damping;
  p.max_push = ph.hair_max_push;
  p.tolerance = ph.hair_tolerance;
  p.hair_friction = ph.hair_friction;
  p.strands_as = ph.strand_groups ? collide::StrandVolumes::Groups : collide::StrandVolumes::Each;
  using CS = PhysicsDesc::CollisionSurface;
  for (int li = 0; li < kLevelCount; ++li) p.field[li] = ph.collision_surface == CS::Field;
  return p;
}

lod::PlaceOutside placedOutside(const Model& model, Stepper& stepper,
                                const collide::RigidMotion& head,
                                const collide::CollisionParams& params) {
  return [&model, &stepper, head, params](Level level, NodeState& nodes,
                                          const std::vector<int>& skeletons) {
    collide::resolveSkeletons(model, stepper.collision_world, nodes, head, params, level, skeletons,
                              stepper.placement);
  };
}

void step(const Model& model, State& state, const Controls& controls, double dt, Stepper& scratch) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  StepStats st;
  // inputs shared by every skeleton: head kinematics and wind at the stage times
  scratch.inputs.prepare(model, controls, state.time, dt);
  st.substeps = scratch.inputs.substeps;
  const auto t_inputs = Clock::now();
  // level of detail: selection through the camera, switches, fades
  const HeadKinematics& k0 = scratch.inputs.head[0];
  const lod::HeadFrame head{k0.R.cast<float>(), k0.omega.cast<float>()};
  const lod::CameraView camera = lod::evaluateCamera(controls.camera, state.time);
  // (the coarse fields that bound clearances from the second frame on: the first has no
  // clearances to bound, and a throwaway stepper never needs them)
  using Ms = std::chrono::duration<double, std::milli>;
  const auto t_world = Clock::now();
  if (!scratch.collision_world.builtFor(model))
    scratch.collision_world.build(model);
  else
    scratch.collision_world.buildClearanceFields();
  double collide_before_ms = Ms(Clock::now() - t_world).count();  // counted as collision
  collide::CollisionParams params = collisionParams(model, controls);
  params.dt = params.density.dt = static_cast<float>(dt);
  params.measure = false;  // (the drawn measure below measures every drawn point)
  scratch.levels_before.assign(state.section_level.begin(), state.section_level.end());
  const lod::LodStats ls = lod::updateLevels(model, state, controls.lod_mode, camera, head,
                                             k0.T.cast<float>(), scratch.selector);
  st.transitions = ls.transitions;
  st.hidden_sections = ls.hidden_sections;
  if (ls.transitions > 0) scratch.transition.switched(model, state, dt);
  // a refinement's children, placed from their parent, taken out of the head and body (at
  // the frame's start, where they were placed) before they are simulated or drawn
  if (ls.transitions > 0) {
    const auto t_placed = Clock::now();
    const collide::RigidMotion start{k0.R.cast<float>(), k0.T.cast<float>(), k0.dR.cast<float>(),
                                     k0.dT.cast<float>()};
    const lod::PlaceOutside outside = placedOutside(model, scratch, start, params);
    for (int li = 1; li < kLevelCount; ++li) {
      scratch.placed.clear();
      for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
        if (levelIndex(state.section_level[s]) != li || levelIndex(scratch.levels_before[s]) >= li)
          continue;
        int first = 0, end = 0;
        lod::sectionSkeletons(model.sections[s], state.section_level[s], first, end);
        for (int k = first; k < end; ++k) scratch.placed.push_back(k);
      }
      if (!scratch.placed.empty()) outside(static_cast<Level>(li), state.nodes[li], scratch.placed);
    }
    collide_before_ms += Ms(Clock::now() - t_placed).count();
  }
  lod::captureVelocities(model, state, scratch.selector);
  const auto t_lod = Clock::now();
  // dynamics of every level some section is simulated at
  for (int li = 0; li < kLevelCount; ++li) {
    const Level level = static_cast<Level>(li);
    int count = 0, simulated = 0;
    for (const Level l : state.section_level) count += l == level ? 1 : 0;
    for (const std::uint8_t m : state.simulated[li]) simulated += m;
    st.sections_at[li] = count;
    if (simulated == 0) continue;
    const DynamicsStats d = integrateLevel(model, state, level, scratch.inputs);
    st.active_skeletons += d.active_skeletons;
    st.max_length_error = std::max(st.max_length_error, d.max_length_error);
    st.max_length_correction_mm =
        std::max(st.max_length_correction_mm, 1000.0f * d.max_length_correction);
    st.resets += d.resets;
    st.refined_substeps += d.refined;
  }
  const auto t_dyn = Clock::now();
  // the head's pose at the end of the frame (strip frames and collisions are taken there)
  const HeadKinematics& k1 = scratch.inputs.head.back();
  state.head_rotation = k1.R.cast<float>();
  state.head_translation = k1.T.cast<float>();
  state.head_omega = k1.omega.cast<float>();
  const collide::RigidMotion head_motion{k1.R.cast<float>(), k1.T.cast<float>(),
                                         k1.dR.cast<float>(), k1.dT.cast<float>()};
  // the drawn hair after the dynamics, before any response
  st.max_penetration_before_response_mm =
      1000.0f * scratch.drawn.measure(model, scratch.collision_world, state, head_motion);
  const auto t_before = Clock::now();
  // collisions: hair–hair, then head and body
  const collide::CollisionStats cs = collide::collide(model, scratch.collision_world, state,
                                                      head_motion, params, scratch.collision);
  st.hair_volumes = cs.hair_volumes;
  st.hair_contacts = cs.hair_contacts;
  st.hair_pushes = cs.hair_pushes;
  st.hair_pushes_capped = cs.hair_pushes_capped;
  st.hair_pushes_large = cs.hair_pushes_large;
  st.hair_max_push_mm = 1000.0f * cs.hair_max_push;
  st.head_contacts = cs.head_contacts;
  st.hair_pairs_tested = cs.hair_pairs_tested;
  const auto t_col = Clock::now();
  lod::updateMorphs(model, state);
  collide::keepMorphsOutside(model, scratch.collision_world, state, head_motion, params);
  lod::measureForces(model, state, dt, scratch.selector);
  const auto t_lod_after = Clock::now();
  // what is drawn, after the step
  st.max_penetration_mm =
      1000.0f * scratch.drawn.measure(model, scratch.collision_world, state, head_motion);
  scratch.params = params;
  scratch.head_end = head_motion;
  const lod::PlaceOutside outside = placedOutside(model, scratch, head_motion, params);
  st.max_transition_jump_mm = 1000.0f * scratch.transition.measure(model, state, dt, &outside);
  st.hair_overlap_mm = 1000.0f * collide::hairOverlap(model, scratch.collision_world, state, params,
                                                      scratch.collision);
  st.lod_ms = Ms(t_lod - t_inputs).count() - collide_before_ms + Ms(t_lod_after - t_col).count();
  st.measure_ms = Ms(t_before - t_dyn).count() + Ms(Clock::now() - t_lod_after).count();
  // the inputs (head kinematics, wind) belong to the dynamics
  st.dyn_ms = Ms(t_inputs - t_start).count() + Ms(t_dyn - t_lod).count();
  st.collide_ms = collide_before_ms + Ms(t_col - t_before).count();
  state.stats = st;
  state.time += dt;
  state.frame += 1;
}

void step(const Model& model, State& state, const Controls& controls, double dt) {
  Stepper scratch;
  step(model, state, controls, dt, scratch);
}

}  // namespace hairlod::sim
