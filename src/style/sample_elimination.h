#pragma once
// Blue-noise sampling by weighted sample elimination (Cem Yuksel, "Sample Elimination
// for Generating Poisson Disk Sample Sets", Eurographics 2015).

#include <cstdint>
#include <vector>

#include "core/types.h"

namespace hairlod::style {

/// Chooses exactly `count` of `candidates` (points on a surface of total area
/// `surface_area`, m²) so that the chosen ones are spread like a Poisson-disk set.
/// Returns the chosen candidate indices in increasing order. Deterministic: the same
/// input gives the same output (ties in weight go to the lower index).
///
/// Yuksel's weights w_ij = (1 - max(d_ij, r_min) / 2 r_max)^8 for d_ij < 2 r_max, with
/// the 2D bound r_max = sqrt(A / (2 sqrt(3) N)) and r_min = 0.65 r_max (1 - (N/M)^1.5)
/// (N = count, M = candidates.size()); the heaviest candidate is removed until N remain.
///
/// Throws std::invalid_argument unless 0 < count <= candidates.size(); count ==
/// candidates.size() returns every index, otherwise surface_area must be positive and
/// finite. Works best with about 4-6 candidates per sample (far more makes every
/// candidate a neighbour of many); runs in O(M log M) time and O(M) memory.
std::vector<int> eliminateSamples(const std::vector<Vec3>& candidates, int count,
                                  double surface_area);

/// The smallest distance between any two of the given points (brute force O(N²) below
/// 4096 points, grid-accelerated above); 0 when two points coincide, +infinity for
/// fewer than two points. Used by tests and `hairlod info`.
double minimumSpacing(const std::vector<Vec3>& points);

}  // namespace hairlod::style
