#include "sim/step.h"

#include <chrono>

#include "sim/head_motion.h"

namespace hairlod::sim {

bool parseLodMode(const std::string& s, LodMode& mode) {
  if (s == "strands")
    mode = LodMode::Strands;
  else if (s == "clusters")
    mode = LodMode::Clusters;
  else if (s == "strips")
    mode = LodMode::Strips;
  else if (s == "auto")
    mode = LodMode::Auto;
  else
    return false;
  return true;
}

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
  Level start = Level::Strand;
  if (mode == LodMode::Clusters) start = Level::Cluster;
  if (mode == LodMode::Strips) start = Level::Strip;
  state.section_level.assign(model.sections.size(), start);
  state.stats.sections_at = {0, 0, 0};
  state.stats.sections_at[levelIndex(start)] = static_cast<int>(model.sections.size());
  return state;
}

void step(const Model& model, State& state, const Controls& controls, double dt, Stepper& scratch) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  StepStats st;
  // inputs shared by every skeleton: head kinematics and wind at the stage times
  scratch.inputs.prepare(model, controls, state.time, dt);
  st.substeps = scratch.inputs.substeps;
  // dynamics of every level some section is at
  for (int li = 0; li < kLevelCount; ++li) {
    const Level level = static_cast<Level>(li);
    int count = 0;
    for (const Level l : state.section_level) count += l == level ? 1 : 0;
    st.sections_at[li] = count;
    if (count == 0) continue;
    const DynamicsStats d = integrateLevel(model, state, level, scratch.inputs);
    st.active_skeletons += d.active_skeletons;
    st.max_length_error = std::max(st.max_length_error, d.max_length_error);
    st.max_penetration_mm = std::max(st.max_penetration_mm, d.max_penetration * 1000.0f);
    st.hair_contacts += d.contacts;
    st.resets += d.resets;
    st.refined_substeps += d.refined;
  }
  // the head collision runs inside the dynamics sub-steps, so its time is included there
  st.dyn_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  st.collide_ms = 0.0;
  state.stats = st;
  state.time += dt;
  state.frame += 1;
}

void step(const Model& model, State& state, const Controls& controls, double dt) {
  Stepper scratch;
  step(model, state, controls, dt, scratch);
}

}  // namespace hairlod::sim
