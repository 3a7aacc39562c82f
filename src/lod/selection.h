#pragma once
// Level-of-detail selection per section per frame (paper §7) and the frame's switches.
//
// Occluded — outside the view frustum, or hidden behind a sphere fitted just inside the
// head — → strip, simulated but not drawn. Otherwise the finer of
//  - distance: the screen length in pixels of the line from the section's first to its
//    last node, weighted by root height (sections rooted high on the head stay fine
//    longer than those at the nape), against lod.strip_max_px and lod.cluster_max_px;
//  - motion: the largest net force on any node of the section in the last frame
//    (node mass × change of velocity / frame time), against lod.strip_max_force and
//    lod.cluster_max_force.
// Hysteresis: a measure must pass a threshold by lod.hysteresis (relative) to switch,
// and a section stays at least lod.min_frames frames at a level. A visible section moves
// one level per switch and cross-fades the old level out (the old level is still simulated
// meanwhile); a section that goes out of sight, or comes back into it, moves straight to
// its level (it was not drawn on one side of the switch).

#include <array>
#include <cstdint>
#include <vector>

#include "core/controls.h"
#include "core/model.h"
#include "core/state.h"
#include "lod/camera.h"
#include "lod/transition.h"

namespace hairlod::lod {

/// What selection measured for one section.
struct SectionMeasure {
  float screen_px = 0.0f;  // weighted screen length of the first-to-last-node line
  float force = 0.0f;      // N, largest net force on a node in the last frame
  bool occluded = false;
  Level distance_level = Level::Strip;
  Level motion_level = Level::Strip;
  Level wanted = Level::Strip;
};

/// The level a measure x asks for against thresholds t1 (strip | clusters) and t2
/// (clusters | strands), with hysteresis h around the current level.
Level thresholdLevel(float x, float t1, float t2, Level current, float h);

/// The skeleton (index in its pool) whose nodes stand for section `sec` at `level` in the
/// tests: the strip, the middle cluster, the middle strand.
int representative(const Section& sec, Level level);

/// Selection's constants, derived from the model once; scratch kept between frames.
struct Selector {
  /// (per level, per section node) m, how far the section's strands reach at that node
  /// from the level's representative skeleton, at rest, plus its thickness (for culling)
  std::array<std::vector<float>, kLevelCount> reach;
  Vec3 occluder_center{0, 0, 0};  // head frame
  float occluder_radius = 0.0f;
  std::vector<SectionMeasure> measures;  // (nsection), the last frame's
  std::vector<int> node_base;            // (nsection+1) first representative node of each
  std::vector<float> velocity_before;    // (3·nodes) representative velocities before dynamics

  std::uint64_t model_id = 0;  // the model prepared for (Model::id), 0: none

  void prepare(const Model& model);
  bool prepared(const Model& model) const { return model_id == model.id; }
};

/// Screen length, occlusion and the wanted level of every section (into sel.measures).
void measureSections(const Model& model, const State& state, const LodDesc& lod,
                     const CameraView& camera, const HeadFrame& head, Vec3 head_translation,
                     Selector& sel);

/// How much of the last frame's force measure a section keeps (a decaying peak).
constexpr float kForceHold = 0.9f;
/// The most a coarsening's geomorph moves the drawn hair per frame (m), and the least of
/// the way it goes each frame (so that it ends within 60 frames however far it has to go);
/// it also takes at least lod.fade_frames frames.
constexpr float kMorphPerFrame = 0.001f;
constexpr float kMinMorphStep = 1.0f / 60.0f;

struct LodStats {
  int transitions = 0;    // level switches this frame (a multi-level switch counts each)
  float max_jump = 0.0f;  // m, the largest displacement of drawn hair caused by a switch
                          //   this frame (a refinement's jump, a geomorph's step)
  int hidden_sections = 0;
};

/// One frame of level of detail before the dynamics: selection (Auto) or the fixed level
/// of `mode`, the switches, the fades, and state.simulated. Allocates nothing once `sel`
/// is prepared.
LodStats updateLevels(const Model& model, State& state, LodMode mode, const CameraView& camera,
                      const HeadFrame& head, Vec3 head_translation, Selector& sel);

/// After the dynamics: a coarsened section's geomorph offsets, from its children (still
/// simulated while it fades) to its parent, so the drawn parent follows their mean.
void updateMorphs(const Model& model, State& state);

/// Around the dynamics: remember the representative nodes' velocities, then turn their
/// change over the frame into each section's largest net force (SectionLod::force, a
/// decaying peak kept in the state, read by the next frame's selection).
void captureVelocities(const Model& model, const State& state, Selector& sel);
void measureForces(const Model& model, State& state, double dt, Selector& sel);

/// For a state at rest (every level in its rest shape, so the levels agree): each section
/// straight at the level the camera asks for (hidden ones at strips), no transitions.
void initialLevels(const Model& model, State& state, const CameraView& camera,
                   const HeadFrame& head, Vec3 head_translation);

/// Fills state.simulated and section_lod for a state whose sections were all set to one level.
void resetLevels(const Model& model, State& state, Level level);

}  // namespace hairlod::lod
