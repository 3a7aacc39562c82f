#pragma once
// The rendered strands (paper §3.7, hybrid): every strand of the head, whatever level its
// section is simulated at. At strands, each skeleton is a strand and drives model.hybrid − 1
// more around it (offsets in its node frames). At clusters or strips, the strands are put
// where the coarser geometry shows them: the parent's nodes plus the stored offsets in its
// current node frames — the placement a refinement would use. So a cache or an export
// always holds the full head of hair, and switching levels does not change its strand count.

#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/state.h"
#include "lod/transition.h"

namespace hairlod::lod {

/// First point of rendered strand r in renderedStrandNodes' output (strand skeleton
/// s = r / hybrid has its hybrid strands one after another).
inline int renderedPointOffset(const Model& model, int r) {
  const SkeletonPool& p = model.pool(Level::Strand);
  const int s = r / model.hybrid, j = r % model.hybrid;
  return p.node_offset[s] * model.hybrid + j * p.nodeCount(s);
}

/// Strand skeleton s with nodes x (n = its node count) and its hybrid strands around it:
/// model.hybrid strands of n points into out, the skeleton's own first. `rotation` turns
/// the head frame to the world (the root frames the offsets are carried from).
void hybridStrands(const Model& model, int s, const Vec3* x, const Mat3& rotation, Vec3* out);

/// Node positions of every rendered strand (world frame), model.renderedStrandCount()
/// strands, point_offset (size nrender+1) and points filled; reuses their storage and that
/// of `placed`. With `outside`, the strands of coarser sections (and a strip's clusters on
/// the way) are taken out of the head and body as a refinement takes its children
/// (PlaceOutside): what a cache shows of a coarser section is then where its strands land
/// when it refines. Without, they are where the placement alone puts them, which for hair
/// lying on the head can be inside it.
void renderedStrandNodes(const Model& model, const State& state,
                         std::vector<std::uint32_t>& point_offset, std::vector<Vec3>& points,
                         PlacedNodes& placed, const PlaceOutside* outside = nullptr);
/// The same with a scratch of its own (allocates; for tests).
void renderedStrandNodes(const Model& model, const State& state,
                         std::vector<std::uint32_t>& point_offset, std::vector<Vec3>& points);

}  // namespace hairlod::lod
