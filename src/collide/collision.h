#pragma once
// Collision detection and response for every active level (paper §5), once per frame
// after the dynamics:
//
//  1. Hair–hair, as a volume (hair_hair Volume, the default: HairDensity, the hair's density
//     on a grid whose velocity is kept from packing the hair) or by pairs: the active
//     segments' swept-sphere volumes (HairSegments) go into the uniform grid (HairGrid);
//     every overlapping pair is moved apart by its overlap beyond a tolerance, shared by mass
//     (a cluster weighs its strands, a strip its section's), its approaching velocity is taken
//     off and Coulomb friction slows it along the contact. Hair that overlapped at rest
//     (neighbouring roots, a strip's side-by-side clusters) may overlap as much as it did at rest:
//     only the overlap beyond the rest overlap is pushed out, so the rest shape is not fought. The
//     response is computed where the grid finds the contacts (HairGrid::ContactSink), eight at a
//     time. Corrections are summed per node and averaged (Jacobi): the pushing contacts in two
//     fixed halves, each in order, then half by half per node, so the result does not depend on
//     threads.
//  2. Head and body, per skeleton from the root outward: each segment's volume is queried
//     against the meshes' hierarchies (MeshBvh) in their own frames; a segment that comes
//     nearer than its radius plus `offset` is turned about its (already final) parent node
//     until it is out, its length kept; a node found inside is put back on the surface.
//     Velocity into the surface (relative to the surface's own motion) is set to zero and
//     Coulomb friction takes tangential speed off by friction × the normal speed removed.
//     Segments that cannot have reached a surface since they were last found clear of it
//     (a per-segment clearance and the positions it was measured at: distance is
//     1-Lipschitz, so a segment whose ends moved less than its clearance minus its reach
//     is still clear) skip the query; a segment found clear last time whose parent is clear
//     now is first bounded by a coarse distance field's exact vertex values at a few points
//     along it (DistanceField::segmentClearance), then by the hierarchy's float distances
//     alone (MeshBvh::segmentClearance), and takes the exact query only if neither can show
//     it clear. These change the cost, never the result.
//     With `field` (the scene's collision_surface "field"), step 2 reads the meshes' signed
//     distance fields instead (DistanceField, built with the world): each node nearer than
//     its reach is moved out along the field's gradient by the shortfall, its segment turned
//     about its parent and its length kept, with the same velocity response. Approximate
//     (the field errs by up to about half its spacing at edges and in creases) and far
//     cheaper: a trilinear sample per node and mesh instead of a segment query, eight
//     skeletons at once in lanes (those near a surface one by one).
//  3. max_penetration: every node of every active skeleton against the true meshes, after
//     the response (nodes skipped in 2 are provably outside by their clearance; with fields,
//     and only with `measure`, each node is measured by a point query unless it moved less
//     than the clearance its last measurement found or the field's exact vertex values show
//     it outside: DistanceField::clearance).
#include <array>
#include <cstdint>
#include <vector>

#include "collide/distance_field.h"
#include "collide/hair_density.h"
#include "collide/hair_grid.h"
#include "collide/hair_segments.h"
#include "collide/mesh_bvh.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::collide {

struct CollisionParams {
  bool head = true;            // head and body
  bool hair = true;            // hair–hair
  float offset = 0.001f;       // m, hair keeps this far outside the head and body surfaces
  float friction = 0.3f;       // Coulomb friction against the head and body
  float hair_damping = 1.0f;   // fraction of two hair volumes' approaching speed removed
  float max_push = 0.002f;     // m, the most a hair–hair contact moves a node in a frame
  float tolerance = 0.0005f;   // m, overlap beyond the rest overlap that is not pushed out
  float hair_friction = 0.1f;  // pairs: Coulomb friction between hair volumes
  float dt = 1.0f / 30.0f;     // s, the frame (a push's speed, for friction)
  // with the fields, measure each node against the true meshes (CollisionStats::
  // max_penetration; step() leaves that to its drawn measure, sim::DrawnPenetration)
  bool measure = true;
  StrandVolumes strands_as = StrandVolumes::Groups;
  // hair–hair by pairs of volumes (the grid, the response below) or as a density
  // (HairDensity, with `density`)
  enum class HairHair : std::uint8_t { Pairs, Volume };
  HairHair hair_hair = HairHair::Volume;
  DensityParams density;
  // per level (strips, clusters, strands): head and body by their distance fields, else by the
  // meshes' hierarchies
  std::array<bool, kLevelCount> field{};
  float cell_size = 0.0f;  // m, hair grid cell; 0: the mean segment length
};

/// The rigid motion of a mesh this frame: world = R·p + T, velocity = dR·p + dT for a
/// point p of the mesh's own frame.
struct RigidMotion {
  Mat3 R = Mat3::Identity();
  Vec3 T = Vec3::Zero();
  Mat3 dR = Mat3::Zero();
  Vec3 dT = Vec3::Zero();
};

/// The meshes hair collides with, built once from the model: the head (head frame) and
/// the optional body (world frame at rest, moved by the head's translation only).
class CollisionWorld {
 public:
  /// The hierarchies, and where the scene's collision_surface is "field" the distance fields
  /// it collides with (spacing field_spacing, exact within kFieldBand or four spacings of
  /// the surface).
  void build(const Model& model);
  /// With collision_surface "mesh", the same fields at kClearanceFieldSpacing, which the
  /// exact collision uses to bound segments' clearances (so skipping queries; without them
  /// it runs the same, only slower). Built once, on the first call after build(); ~14 ms
  /// for the default head.
  void buildClearanceFields();
  /// Built for this model (at this address: the fields built later read it).
  bool builtFor(const Model& model) const { return model_ == &model && model_id_ == model.id; }
  /// The id of the model built for (Model::id), 0 before build().
  std::uint64_t modelId() const { return model_id_; }
  const MeshBvh& head() const { return head_; }
  const MeshBvh& body() const { return body_; }
  const DistanceField& headField() const { return head_field_; }
  const DistanceField& bodyField() const { return body_field_; }
  static constexpr float kFieldBand = 0.02f;               // m
  static constexpr float kClearanceFieldSpacing = 0.006f;  // m
  /// (nnode of the strip pool) each strip node's rest core half width (stripCoreHalfWidth) ⊥
  /// its segment, head frame.
  const std::vector<Vec3>& restStripWidth() const { return rest_strip_width_; }

 private:
  void buildFields(float spacing);
  const Model* model_ = nullptr;
  std::uint64_t model_id_ = 0;
  MeshBvh head_, body_;
  DistanceField head_field_, body_field_;
  std::vector<Vec3> rest_strip_width_;
};

struct CollisionStats {
  std::int64_t hair_pairs_tested = 0;  // exact hair–hair volume tests
  int hair_volumes = 0;                // hair volumes in the grid (volume: samples splatted)
  int hair_contacts = 0;               // overlapping hair pairs (beyond their rest overlap;
                                       //   volume: samples denser than they may be)
  int hair_pushes = 0;                 // of those, the ones that moved hair
  int hair_pushes_capped = 0;          // of those, the pushes cut to max_push
  int hair_pushes_large = 0;           // of those, the pushes of more than kLargePush
  float hair_max_push = 0.0f;          // m, the largest push
  int head_contacts = 0;               // segments that touched the head or body
  int head_queries = 0;                // segment queries against the meshes (the rest skipped;
                                       //   with fields: the nodes' penetration measurements)
  int segments = 0;                    // active hair volumes in the grid
  float max_penetration = 0.0f;        // m, deepest node inside the head or body after response
};

/// Scratch kept between frames (no allocation once grown).
struct CollisionScratch {
  HairSegments segments;
  HairGrid grid;
  GridStats grid_stats;
  // a pushing contact's response, computed where the grid finds it (in parallel), then
  // summed (see kSumParts): volume[0] moves by −(its share)·(push, damp)·normal and volume[1]
  // by +(its share)·(push·normal, dv), a share being the other volume's part of the pair's
  // mass, spread over each volume's two nodes by where along it the contact is
  struct PairResponse {
    int volume[2];
    float at[2];      // where along each core (0: its start, 1: its end)
    float normal[3];  // from volume[0]'s core to volume[1]'s
    float push;       // m, the overlap pushed out (beyond the rest overlap and the
                      //   tolerance, at most max_push; 0: a contact that only slows)
    float dv[3];      // m/s, the change of volume[1]'s velocity relative to volume[0]'s: the
                      //   approaching speed taken off and the friction along the contact
    float allowed;    // m, the overlap the pair had at rest (not pushed out)
  };
  std::vector<std::vector<PairResponse>> responses;  // by grid chunk, in the grid's order
  int response_chunks = 0;
  // what the sum reads of a volume: where its correction goes and its mass
  struct SumTarget {
    int node;           // the core's start in the slot's sums (its end is node + 1)
    float strands;      // mass in strands
    std::uint8_t slot;  // the sums its correction goes to
    bool root;          // the root segment: its start follows the head (no correction)
  };
  std::vector<SumTarget> targets;  // (segments)
  // per level, per node i ≥ 1 (the segment ending at it), per mesh (0 head, 1 body): the
  // clearance found and the segment's ends in the mesh's frame when it was found (with
  // fields: the node's own clearance, and the node in b)
  struct Clearance {
    std::vector<float> distance;  // < 0: unknown
    std::vector<Vec3> a, b;
    std::vector<Vec3> w, w0;  // strips: the core half widths at the tip and the base then
    std::vector<int> hint;    // the triangle found last
  };
  std::array<std::array<Clearance, 2>, kLevelCount> clearance;
  std::uint64_t world_model = 0;  // the world's modelId() the clearances were found in
  // hair–hair corrections, summed per node before they are applied: one slot per level,
  // and a last one for strand groups (by cluster node; the strands take their group's)
  static constexpr int kSlots = kLevelCount + 1;
  // per node: the sums of position corrections (lanes 0–2), of velocity corrections (3–5),
  // of the contacts (6: the velocity changes' weight) and of the pushing contacts (7: the
  // pushes' weight, so a contact within the tolerance does not dilute the pushes)
  typedef float NodeSum __attribute__((vector_size(32)));
  // the contacts are summed in kSumParts fixed parts (the first and second half), each in
  // order into its own sums, then part by part per node: in parallel, and the same for any
  // thread count
  static constexpr int kSumParts = 2;
  struct NodeSums {
    std::array<std::vector<NodeSum>, kSlots> sums;
    std::array<std::vector<int>, kSlots> touched;  // the nodes with a correction, by slot
  };
  std::array<NodeSums, kSumParts> parts;
  std::vector<int> chunk_first;  // each grid chunk's first response (in all the chunks')
  // what the response of a contact reads of each of its two volumes, in one 64-byte record
  // (contacts pair volumes at random; the response reads eight records at once as lanes):
  // its ends' velocities, its core at rest (head frame), its radius and a strip's rest half
  // width (0: a line)
  struct alignas(64) ResponseVolume {
    static constexpr int kVa = 0, kVb = 3, kRestA = 6, kRestB = 9, kR = 12, kHalf = 13;
    float f[16];
    Vec3 rest_a() const { return {f[kRestA], f[kRestA + 1], f[kRestA + 2]}; }
    Vec3 rest_b() const { return {f[kRestB], f[kRestB + 1], f[kRestB + 2]}; }
    float rest_half() const { return f[kHalf]; }
  };
  std::vector<ResponseVolume> volumes;  // (segments)
  HairSegments after;                   // the volumes after the response (hairOverlap)
  HairDensity density;                  // hair–hair as a density (CollisionParams::hair_hair)
};

/// Detects and resolves the frame's collisions for every active skeleton of `state`, the
/// head moving by `head` (the end of the frame) and the body by the head's translation.
CollisionStats collide(const Model& model, const CollisionWorld& world, State& state,
                       const RigidMotion& head, const CollisionParams& params,
                       CollisionScratch& scratch);

/// The head and body pass alone (step 2 above) for the given skeletons of `level`, whose
/// nodes are in `nodes` (indexed as the level's pool: a state's, or a scratch copy): for hair
/// just placed (a refinement's children, the strands a coarser section shows), taken out of
/// the head and body before it is simulated or drawn, its velocity given the same response.
/// The positions it gives depend on the positions alone (not on the velocities or the
/// scratch), so hair placed twice the same way lands the same way.
CollisionStats resolveSkeletons(const Model& model, const CollisionWorld& world, NodeState& nodes,
                                const RigidMotion& head, const CollisionParams& params, Level level,
                                const std::vector<int>& skeletons, CollisionScratch& scratch);

/// The drawn nodes of coarsened sections whose geomorph is still easing (State::drawnPosition:
/// simulated + morph × morph_offset) kept their reach outside the head and body: a coarsening
/// draws the parent from its children's mean, which lies nearer the surface than the
/// parent's thickness allows, so where a drawn node (a strip's: its node and the ends of its
/// core width) comes nearer than its reach, its offset is lengthened along the surface's
/// normal until it does not. By the hierarchy's exact point queries. Returns the nodes moved.
int keepMorphsOutside(const Model& model, const CollisionWorld& world, State& state,
                      const RigidMotion& head, const CollisionParams& params);

/// After collide(): the deepest overlap beyond their rest overlap (m, 0 if none) of the hair
/// volumes as the whole response left them (hair–hair, then head and body). With hair–hair
/// "pairs", of the pairs that touched this frame (measured again; pairs that did not touch are
/// not); with "volume", which has no pairs, of every pair (measureHairOverlaps).
float hairOverlap(const Model& model, const CollisionWorld& world, const State& state,
                  const CollisionParams& params, CollisionScratch& scratch);

/// An oracle for hair passing through hair, whatever physics.hair_hair: of the pairs of active
/// hair volumes (as the pairs response sees them: strands by `params.strands_as`), how many
/// overlap beyond their rest overlap by more than `slack` (m), and the deepest such overlap (m,
/// among the pairs within a cell of the grid), by the grid and the exact pair test. Moves
/// nothing; uses `scratch`'s volumes, grid and records (call it on a scratch of its own, or
/// after the frame's response).
struct HairOverlaps {
  int count = 0;
  float deepest = 0.0f;
};
HairOverlaps measureHairOverlaps(const Model& model, const CollisionWorld& world,
                                 const State& state, const CollisionParams& params, float slack,
                                 CollisionScratch& scratch);

/// The deepest any node of any active skeleton lies inside the head or body (m, 0 if
/// none), by the hierarchy: a check independent of the response's bookkeeping.
float maxPenetration(const Model& model, const CollisionWorld& world, const State& state,
                     const RigidMotion& head);

}  // namespace hairlod::collide
