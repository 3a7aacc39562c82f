#pragma once
// Level-of-detail selection per section per frame (paper §7) and the frame's switches.
//
// Occluded — outside the view frustum, or hidden behind the head and body (a coarse
// conservative depth buffer of their meshes, OcclusionBuffer, and a sphere fitted just
// inside the head) — → strip, simulated but not drawn. Otherwise the finer of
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

/// What occludes the hair: a coarse depth buffer of the head mesh (and the body's, if
/// any) as the camera sees them, rasterised on the CPU every frame, kCells × kCells cells
/// over the meshes' projected bounds (clipped to what is in sight) in the image plane
/// (u, v) = (x/z, y/z) of camera space.
///
/// It is conservative: a cell holds a depth D only where every ray from the eye through
/// the cell meets a triangle at a camera depth of at most D (+inf elsewhere), so whatever
/// lies deeper than D in such cells is hidden, whatever the meshes do between samples.
/// Why that holds: take the triangles projected counter-clockwise with all vertices past
/// the near plane ("front") and join them into patches across the edges that have a front
/// triangle on both sides. A patch covers a region of the image plane whose boundary lies
/// on its silhouette edges (front on one side only; open and non-manifold edges count
/// always). A cell that none of a patch's silhouette edges touches is wholly inside the
/// patch's region or wholly outside it, and its centre tells which; inside, every ray
/// through it crosses a triangle of the patch whose bounds touch the cell, no deeper than
/// that triangle's deepest vertex. So a patch gives a cell the deepest vertex of its
/// triangles touching the cell, and the cell keeps the shallowest of its patches' depths.
/// Edges and triangle bounds are marked with a slack, so float rounding only loses cover.
///
/// Why this rather than a sampled depth buffer, eroded: it is exact geometry (no sample can
/// miss a gap, no erosion width to tune), and for a closed mesh the patches together cover
/// its whole projection, so only cells on a silhouette are lost; patches (rather than one
/// cover per mesh) keep the fold where the cranium's rim passes in front of the neck, or
/// the head in front of the body, from cutting a line of holes. The price: a cell's depth
/// is that of the deepest layer of a patch touching it (a grazing triangle at the outline
/// reaches back to the head's middle), still in front of hair behind the head.
struct OcclusionBuffer {
  static constexpr int kCells = 96;                             // per side of the grid
  static constexpr int kLevels = 7;                             // row maxima over 1, 2 .. 64 cells
  static constexpr std::uint8_t kCovered = 1, kSilhouette = 2;  // flags
  struct Edge {
    int a = 0, b = 0;           // vertices (into points)
    int left = -1, right = -1;  // triangles on either side; right −1: open or non-manifold
  };
  /// An image-plane rectangle holding the projection of a convex camera-space set, and
  /// the set's nearest camera depth; empty if any part of it reaches the near plane.
  struct Footprint {
    float u_lo = 0, u_hi = 0, v_lo = 0, v_hi = 0;
    float nearest = 0;
    bool empty = true;
  };

  // the occluders (prepare)
  std::vector<Vec3> points;                // (nvert) head vertices (head frame), then body
                                           //   vertices (world frame at rest)
  int head_points = 0;                     // points [0, head_points) turn with the head
  std::vector<Eigen::Vector3i> triangles;  // (ntri) into points, counter-clockwise outside
  std::vector<Edge> edges;                 // (nedge) each undirected edge once (a manifold
                                           //   edge), or once per triangle using it (open,
                                           //   non-manifold); points at one place welded
  // this frame's buffer (build)
  std::vector<Vec3> screen;  // (nvert) cell coordinates x, y (u, v on the grid), camera depth z;
                             //   z ≤ near: not projected
  std::vector<std::uint8_t> front;  // (ntri) 1: front (see above)
  std::vector<int> patch;           // (ntri) front: the patch (smallest triangle id in it)
  std::vector<Eigen::Vector4i> triangle_cells;  // (ntri) front: cells its bounds touch, i0 i1
                                                //   j0 j1 (inclusive, clamped to the grid)
  std::vector<int> patch_triangles;             // (ntri) front triangles, patch by patch
  std::vector<int> patch_begin;                 // (ntri+1) by patch id: first in patch_triangles
  std::vector<int> patch_edges;                 // (nedge) silhouette edges, patch by patch
  std::vector<int> patch_edge_begin;            // (ntri+1) by patch id: first in patch_edges
  std::vector<float> depth;         // (kCells²) row-major by v then u: farthest vertex of
                                    //   the front triangles touching each cell
  std::vector<std::uint8_t> flags;  // (kCells²) kCovered: centre in a front triangle,
                                    //   kSilhouette: a silhouette edge touches the cell
  std::vector<float> row_max;       // (kLevels × kCells²) occluding depth (depth where
                                    //   covered and not on the silhouette, else +inf),
                                    //   level k: max over cells i .. i + 2^k − 1 of a row
  bool valid = false;               // false: nothing occludes this frame
  float u0 = 0, v0 = 0;             // image-plane corner of cell (0, 0)
  float cells_per_u = 0, cells_per_v = 0;
  float view_u = 0, view_v = 0;              // the view's tan of half its angles
  float view_u_slope = 0, view_v_slope = 0;  // m, margin / cos of the side planes' normals

  /// The meshes' points, triangles and edges; the buffers sized.
  void prepare(const Head& head);
  /// Rasterises the head (turned by `rotation`, moved by `translation`) and the body
  /// (moved only) as seen from `camera`; hair `margin` (m) or less outside the view counts
  /// as in sight. Allocates nothing.
  void build(const CameraView& camera, const Mat3& rotation, const Vec3& translation, float margin);
  /// The footprint of the convex hull of `count` camera-space points.
  static Footprint footprint(const Vec3* points, int count, float near);
  /// A footprint of the convex hull of what two footprints cover.
  static Footprint hull(const Footprint& a, const Footprint& b);
  /// Whether every point of `f` is hidden: behind the meshes, or beyond a side plane of the
  /// view by more than build's margin. False where unsure.
  bool hides(const Footprint& f) const;
};

/// Selection's constants, derived from the model once; scratch kept between frames.
struct Selector {
  /// (per level, per section node) m, how far the section's strands reach at that node
  /// from the level's representative skeleton, at rest, plus its thickness (for culling)
  std::array<std::vector<float>, kLevelCount> reach;
  /// (per level, per section node) a box in the level's representative skeleton's rest node
  /// frame, around its node, holding all that can be drawn of the section there at rest
  /// (its strands with their hybrid spread, its cluster tubes, its strip), for occlusion:
  /// corners lo and hi
  std::array<std::vector<Vec3>, kLevelCount> box_lo, box_hi;
  Vec3 occluder_center{0, 0, 0};         // head frame
  float occluder_radius = 0.0f;          // the sphere inside the head (0: none)
  OcclusionBuffer occlusion;             // the head and body meshes, as the camera sees them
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
