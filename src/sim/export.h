#pragma once
// Curves of the simulated state, for caches and export.

#include "core/hair_curves.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::sim {

/// Every rendered strand as one curve of its skeleton's node count (world frame), whatever
/// level its section is at (lod::renderedStrandNodes: hybrid strands included, strands of
/// coarser sections where their cluster or strip shows them). With `attributes`, per-point
/// thickness (twice the strand radius) and colour (the hair colour varied per strand);
/// without, only points, the header defaults carrying the nominal thickness and colour
/// (a cache frame is then 12 bytes a node). `out` is reused: after the first call with
/// the same model it allocates nothing.
void strandCurves(const Model& model, const State& state, HairCurves& out, bool attributes = true);

}  // namespace hairlod::sim
