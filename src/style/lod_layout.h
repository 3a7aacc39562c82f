#pragma once
// The level-of-detail layout of a built model: how each child skeleton sits in its
// parent's frames, how wide each strip is, and where hybrid strands lie around their
// skeletons. Computed once from the rest shapes (paper §3.7, §4.2).

#include <cstdint>

#include "core/model.h"

namespace hairlod::style {

/// Fills child_begin, parent_offset, child_mean_offset, half_width of every pool and the
/// model's hybrid arrays (hybrid strands per skeleton from scene.lod.hybrid, offsets drawn
/// uniformly in a disc of scene.lod.hybrid_spread with `seed`).
void buildLodLayout(Model& model, std::uint32_t seed);

}  // namespace hairlod::style
