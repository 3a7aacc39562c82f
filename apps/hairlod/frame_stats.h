#pragma once
// The per-frame statistics every command that simulates writes to stats.json.

#include <nlohmann/json.hpp>

#include "core/state.h"

namespace hairlod::app {

/// One frame's entry of stats.json "frames" (the step's own measures).
nlohmann::json frameStats(int frame, const StepStats& s);

}  // namespace hairlod::app
