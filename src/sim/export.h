#pragma once
// Curves of the simulated state, for caches and export.

#include "core/hair_curves.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::sim {

/// Every strand skeleton's nodes as one curve (world frame), with the strand radius as
/// thickness and the hair colour (varied per strand) as colour. `out` is reused: after the
/// first call with the same model it allocates nothing.
void strandCurves(const Model& model, const State& state, HairCurves& out);

}  // namespace hairlod::sim
