#pragma once
// The per-frame statistics every command that simulates writes to stats.json.

#include <nlohmann/json.hpp>

#include "core/model.h"
#include "core/state.h"

namespace hairlod::app {

/// One frame's entry of stats.json "frames" (the step's own measures).
nlohmann::json frameStats(int frame, const StepStats& s);

/// The top of stats.json: the scene, its counts, the level-of-detail mode and the time step
/// (a command adds its own fields, then "frames").
nlohmann::json runStats(const Model& model, const std::string& lod_name);

}  // namespace hairlod::app
