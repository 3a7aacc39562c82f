#pragma once
// State: everything step() changes: node positions and velocities of every level,
// the level each section is at, time, and the statistics of the last step.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/model.h"

namespace hairlod {

/// How far along the surface from a kept contact's point a node is still held by its plane
/// (NodeState): within it the tangent plane of a head of 9 cm radius lies within 0.09 mm of
/// the surface; beyond it the plane would hold the node off a curved surface.
constexpr float kContactReach = 0.004f;  // m

/// Whether a node off_sq (squared) from its kept contact's point and `along` off the contact's
/// plane is still within kContactReach of the point along the surface: the one test by which
/// the head pass keeps a contact and the dynamics' sub-steps hold one (scalars or lanes).
template <class S>
inline auto nearContactPoint(const S& off_sq, const S& along) {
  return off_sq - along * along <= kContactReach * kContactReach;
}

/// Positions and velocities of every node of one level, structure-of-arrays, and the head or
/// body contact each node had at the last head pass (collide::collide): the point it was put
/// at and the surface's outward normal there, in the frame of the mesh it touched (so they
/// move with the head). The next frame's dynamics keeps a node that stays near that point
/// (kContactReach) on
/// the outer side of the plane through it after each sub-step (sim/dynamics.h), so hair
/// resting on the head stays on it through the frame instead of sinking in and being put back
/// at its end. cw 0: no contact.
struct NodeState {
  std::vector<float> px, py, pz;     // (nnode) m, world frame
  std::vector<float> vx, vy, vz;     // (nnode) m/s
  std::vector<float> cnx, cny, cnz;  // (nnode) the contact's unit outward normal (mesh frame)
  std::vector<float> cpx, cpy, cpz;  // (nnode) m, the point the node was put at (mesh frame)
  std::vector<float> cw;             // (nnode) the mesh: 0 none, 1 the head, 2 the body
  // (nnode) m/s², the hair–hair support the last frame's volume response left (world frame;
  // collide/hair_density.h): applied through the next frame's sub-steps, so hair resting on
  // hair is held through the frame as the head's kept contacts hold it on the scalp
  std::vector<float> ax, ay, az;

  /// n nodes at the origin, at rest, without contacts; `contacts` false leaves the contact
  /// arrays empty (a scratch copy that is never integrated: hasContacts() is false).
  void resize(int n, bool contacts = true);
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
  /// Node i touched mesh `mesh` (1 head, 2 body) and was put at p, outward normal n there
  /// (the mesh's frame).
  void setContact(int i, int mesh, const Vec3& n, const Vec3& p) {
    cnx[i] = n.x(), cny[i] = n.y(), cnz[i] = n.z();
    cpx[i] = p.x(), cpy[i] = p.y(), cpz[i] = p.z();
    cw[i] = static_cast<float>(mesh);
  }
  void clearContact(int i) { cnx[i] = cny[i] = cnz[i] = cpx[i] = cpy[i] = cpz[i] = cw[i] = 0.0f; }
  /// The head contact and the hair–hair support both forgotten (a node placed anew).
  void clearKept(int i) {
    clearContact(i);
    ax[i] = ay[i] = az[i] = 0.0f;
  }
  bool hasContacts() const { return !cnx.empty(); }
  /// The bytes its arrays hold.
  std::size_t bytes() const;
};

/// What the last step measured (written to stats.json per frame).
struct StepStats {
  double dyn_ms = 0.0;       // dynamics, wall clock
  double collide_ms = 0.0;   // collision detection and response, wall clock
  double lod_ms = 0.0;       // level-of-detail selection and transitions, wall clock
  double measure_ms = 0.0;   // the drawn measures (penetration, transition jump), wall clock
  int active_skeletons = 0;  // skeletons simulated this step
  int resets = 0;            // skeletons restarted from rest after a numerical breakdown
  int refined_substeps = 0;  // block sub-steps redone as two halves (taut hair)
  int substeps = 0;          // RK4 sub-steps taken (more than asked where needed)
  int hidden_sections = 0;
  int transitions = 0;
  // mm, for the sections that switched this frame or are blending: the largest displacement
  // of their drawn points from the frame before, less where the old level (still simulated
  // while it fades) would have moved them (lod::TransitionMeasure)
  float max_transition_jump_mm = 0.0f;
  // mm, the deepest point of any drawn curve or surface (strand curve points, cluster tube
  // rings, strip edges and corners) inside the head or body mesh after the step, and the
  // same measure after the dynamics, before the collision response (sim::DrawnPenetration)
  float max_penetration_mm = 0.0f;
  float max_penetration_before_response_mm = 0.0f;
  int hair_volumes = 0;                // hair–hair volumes this step (volume: samples splatted)
  int hair_contacts = 0;               // hair–hair pairs nearer than at rest this step (volume:
                                       //   samples denser than their rest density)
  int hair_pushes = 0;                 // of those, the ones that moved hair
  int hair_pushes_capped = 0;          // of those, the pushes cut to physics.hair_max_push
  int hair_pushes_large = 0;           // of those, the pushes of more than 0.1 mm
  float hair_max_push_mm = 0.0f;       // the largest hair–hair push this step
  float hair_overlap_mm = 0.0f;        // deepest hair–hair overlap beyond rest after response
  int head_contacts = 0;               // hair segments touching the head or body this step
  std::int64_t hair_pairs_tested = 0;  // exact hair–hair volume tests this step
  // largest |segment length / rest - 1| the integrator left before its length restore (over
  // every sub-step), and the largest node move (mm) the length restores made
  float max_length_error = 0.0f;
  float max_length_correction_mm = 0.0f;
  std::array<int, kLevelCount> sections_at{0, 0, 0};
};

/// Per-section level-of-detail bookkeeping (paper §4.2, §7).
struct SectionLod {
  Level fade_from = Level::Strip;  // the level being cross-faded out while fading
  bool fading = false;             // the old level is still simulated and drawn
  bool hidden = false;             // outside the view or behind the head: not drawn
  float blend = 1.0f;              // weight of the current level (1 when not fading)
  int frames_at_level = 0;         // frames since the last switch
  int fade_length = 0;             // frames the current fade lasts
  float force = 0.0f;              // N, largest net force on a node lately (decaying peak)
  // geomorph after coarsening: the drawn nodes are the simulated ones plus morph times
  // State::morph_offset (the children's mean less the parent, refreshed every frame: the
  // children are still simulated while the coarsening fades), easing from the children's
  // mean (morph = 1) to the parent's own inextensible nodes (0); blend = 1 − morph then
  float morph = 0.0f;
  float morph_rate = 0.0f;  // how much morph went down in the last frame
  float morph_size = 0.0f;  // m, the largest morph offset of the section
};

struct State {
  double time = 0.0;                         // s
  std::int64_t frame = 0;                    // frames stepped
  Mat3 head_rotation = Mat3::Identity();     // head pose at `time` (head frame → world)
  Vec3 head_translation = Vec3::Zero();      // m
  Vec3 head_omega = Vec3::Zero();            // rad/s, the head's angular velocity
  std::array<NodeState, kLevelCount> nodes;  // indexed by levelIndex(Level)
  std::vector<Level> section_level;          // (nsection)
  std::vector<SectionLod> section_lod;       // (nsection)
  /// (nsection) per level: 1 where the section's skeletons of that level are integrated
  /// this frame (its current level, and the level it is fading from)
  std::array<std::vector<std::uint8_t>, kLevelCount> simulated;
  /// (nnode) per level, for strips and clusters: where a coarsening left the drawn nodes
  /// relative to the simulated ones (see SectionLod::morph); empty for strands
  std::array<std::vector<Vec3>, kLevelCount> morph_offset;
  StepStats stats;

  NodeState& level(Level l) { return nodes[levelIndex(l)]; }
  const NodeState& level(Level l) const { return nodes[levelIndex(l)]; }
  /// Where node i of `l` in section `sec` is drawn: simulated, plus a coarsening's geomorph.
  /// (The geomorph belongs to the section's current level, the parent a coarsening made.)
  Vec3 drawnPosition(Level l, int i, int sec) const {
    const Vec3 p = level(l).position(i);
    if (sec >= static_cast<int>(section_lod.size()) || section_level[sec] != l) return p;
    const float w = section_lod[sec].morph;
    return w > 0.0f && !morph_offset[levelIndex(l)].empty()
               ? Vec3(p + w * morph_offset[levelIndex(l)][i])
               : p;
  }
};

}  // namespace hairlod
