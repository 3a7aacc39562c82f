#pragma once
// Curves of the simulated state, for caches and export.

#include "core/hair_curves.h"
#include "core/model.h"
#include "core/state.h"
#include "sim/step.h"

namespace hairlod::sim {

/// Every rendered strand as one curve of its skeleton's node count (world frame), whatever
/// level its section is at (lod::renderedStrandNodes: hybrid strands included, strands of
/// coarser sections where their cluster or strip shows them). With `attributes`, per-point
/// thickness (twice the strand radius) and colour (the hair colour varied per strand);
/// without, only points, the header defaults carrying the nominal thickness and colour
/// (a cache frame is then 12 bytes a node). `out` is reused: after the first call with
/// the same model it allocates nothing.
///
/// With the stepper that made the state, the strands of coarser sections are taken out of the
/// head and body as a refinement would take them (sim::placedOutside, the head where the last
/// step left it): a cache then shows a coarser section's strands where a refinement puts
/// them, never inside the head. Without, they are the placement alone (inside the head where
/// a coarse level lies on it).
void strandCurves(const Model& model, const State& state, HairCurves& out, bool attributes = true,
                  Stepper* stepper = nullptr);

}  // namespace hairlod::sim
