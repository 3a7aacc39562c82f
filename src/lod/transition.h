#pragma once
// Transitions between adjacent levels of one section (paper §4.2).
//
// Refine (strip → clusters, clusters → strands): each child is put where its parent's
// geometry shows it — at the parent's node plus the child's stored offset carried by the
// parent's current node frames (core/frames.h) — and given the parent's velocity plus the
// offset's turning with the parent's segment; then its lengths are restored from the root
// outward. Coarsen: the parent takes the average of its children (less their mean
// offset, carried the same way), then its lengths are restored. At rest both are exact:
// a child refined from a parent at rest is in its own rest shape.
//
// Each returns the jump, in metres: how far the new level's hair lies from where the old
// level showed it — for a refinement, the children's mean against the middle of the
// parent's geometry; for a coarsening, the parent's inextensible nodes against the
// children's mean (the parent's drawn nodes start at that mean and ease onto its own over
// a few frames: State::morph_offset, SectionLod::morph, so the drawn hair does not jump).

#include <array>
#include <functional>
#include <vector>

#include "core/frames.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::lod {

/// Takes placed hair out of the head and body: the given skeletons of `level`, whose nodes
/// are in `nodes` (indexed as the level's pool), moved as hair just placed is moved before it
/// is simulated or drawn. lod has no collision of its own; sim gives it the head pass
/// (collide::resolveSkeletons, sim::placedOutside), the one a refinement's children take, so
/// that what a coarser level shows of its children is where a refinement puts them.
using PlaceOutside =
    std::function<void(Level level, NodeState& nodes, const std::vector<int>& skeletons)>;

/// Scratch nodes of placed hair, one NodeState per level sized as its pool (positions and
/// velocities; no contacts: it is never integrated), and the skeletons placed in each (reused:
/// no allocation once sized).
struct PlacedNodes {
  std::array<NodeState, kLevelCount> nodes;
  std::array<std::vector<int>, kLevelCount> skeletons;
  void prepare(const Model& model);
};

/// The head's rotation (head frame → world) and angular velocity at the switch.
struct HeadFrame {
  Mat3 rotation = Mat3::Identity();
  Vec3 omega = Vec3::Zero();  // rad/s
};

/// Where child skeleton c (of `child`, one level finer) lies given its parent p's nodes
/// x, the parent's rest node frames `rest` (head frame) and current ones `cur`: its root
/// where the parent's root frame carries its offset, then each of its rest segments
/// turned as the parent's segment into that node turned from its rest (direction
/// transfer: the child keeps its lengths, and at rest lands on its rest shape). The
/// placement both refinement and the rendered strands of coarser sections use.
void placeChild(const SkeletonPool& child, int c, const Vec3* x, const Frame* rest,
                const Frame* cur, int n, Vec3* out);

/// Every child of parent skeleton p of `parent` (nodes x, the head turned by `rotation`)
/// placed by placeChild from the parent's current frames, into `out` at the child pool's
/// indices, node i moved by morph[i] where morph is given (a geomorph of the parent). What a
/// coarser level shows of its children: the rendered strands and the transition measure's
/// shadows.
void placeChildren(const SkeletonPool& parent, int p, const Vec3* x, const Mat3& rotation,
                   const SkeletonPool& child, NodeState& out, const Vec3* morph = nullptr);

/// Where parent skeleton p of `parent_level` lies given its children (one level finer, as
/// `state` has them): their mean (weighted by the strands each stands for) less their mean
/// offset carried by the parent's frames (the head turned by `rotation`); n nodes into
/// target. The coarsening's placement, before the parent's lengths are restored.
void parentFromChildren(const Model& model, const State& state, Level parent_level, int p,
                        const Mat3& rotation, Vec3* target);

/// Puts the children (one level finer than `parent_level`) of parent skeleton p from the
/// parent's state. Returns the jump (m).
float refineSkeleton(const Model& model, State& state, Level parent_level, int p,
                     const HeadFrame& head);
/// Sets parent skeleton p of `parent_level` to the average of its children. Returns the jump.
float coarsenSkeleton(const Model& model, State& state, Level parent_level, int p,
                      const HeadFrame& head);

/// Every skeleton of section `sec` at level `from` refined (to from + 1) or coarsened
/// (to from − 1). Returns the largest jump (m).
float refineSection(const Model& model, State& state, int sec, Level from, const HeadFrame& head);
float coarsenSection(const Model& model, State& state, int sec, Level from, const HeadFrame& head);

/// The skeletons of `level` that belong to section `sec`: [first, end) in its pool.
void sectionSkeletons(const Section& sec, Level level, int& first, int& end);

}  // namespace hairlod::lod
