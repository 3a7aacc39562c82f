#pragma once
// The wind field: a steady flow plus gusts that vary in space and time, the sum of a few
// travelling waves with seeded random directions, wavelengths, frequencies and phases:
//   w(x, t) = s·d + Σ_k a_k sin(κ_k·x − ω_k t + φ_k)
// The waves travel mostly along the wind, so gusts sweep across the head.

#include <array>

#include "core/scene.h"
#include "core/types.h"

namespace hairlod::sim {

struct WindField {
  static constexpr int kWaves = 4;
  Vec3 steady{0, 0, 0};                    // m/s
  std::array<Vec3, kWaves> wave_vector{};  // rad/m
  std::array<Vec3, kWaves> amplitude{};    // m/s
  std::array<float, kWaves> phase{};       // rad at the instant it was made for
  int waves = 0;                           // 0 when there are no gusts

  /// The field at time t (s). A disabled wind is zero everywhere.
  static WindField at(const WindDesc& desc, double t, bool enabled = true);
  /// Velocity of the air at x (reference, scalar; the kernels inline the same sum).
  Vec3 sample(const Vec3& x) const;
};

}  // namespace hairlod::sim
