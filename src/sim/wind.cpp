#include "sim/wind.h"

#include <cmath>
#include <random>

namespace hairlod::sim {

WindField WindField::at(const WindDesc& desc, double t, bool enabled) {
  WindField f;
  if (!enabled) return f;
  Vec3 dir = desc.direction;
  if (dir.squaredNorm() > 0) dir.normalize();
  f.steady = dir * desc.speed;
  if (desc.gust_strength <= 0) return f;
  // two directions across the wind
  Vec3 side = dir.cross(std::abs(dir.y()) < 0.9f ? Vec3::UnitY() : Vec3::UnitX()).normalized();
  Vec3 up = dir.cross(side);
  std::mt19937 rng(desc.seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  f.waves = kWaves;
  const float k0 = 2.0f * static_cast<float>(kPi) / desc.gust_scale;
  const float w0 = 2.0f * static_cast<float>(kPi) * desc.gust_frequency;
  for (int k = 0; k < kWaves; ++k) {
    // direction of travel: mostly downwind, spread ±35°
    const float a = (u(rng) - 0.5f) * 1.2f, b = (u(rng) - 0.5f) * 1.2f;
    const Vec3 travel = (dir + side * std::tan(a) + up * std::tan(b)).normalized();
    const float kk = k0 * (0.7f + 0.6f * u(rng));
    f.wave_vector[k] = travel * kk;
    const float omega = w0 * (0.7f + 0.6f * u(rng));
    // amplitude mostly along the wind, some across
    const float along = 0.5f * (0.6f + 0.8f * u(rng));
    const float across = 0.25f * (u(rng) - 0.5f), vert = 0.2f * (u(rng) - 0.5f);
    f.amplitude[k] = (dir * along + side * across + up * vert) * desc.gust_strength;
    const float phi0 = 2.0f * static_cast<float>(kPi) * u(rng);
    // phase at time t, reduced in double so long runs keep precision
    f.phase[k] = static_cast<float>(std::remainder(phi0 - omega * t, 2.0 * kPi));
  }
  return f;
}

Vec3 WindField::sample(const Vec3& x) const {
  Vec3 w = steady;
  for (int k = 0; k < waves; ++k) w += amplitude[k] * std::sin(wave_vector[k].dot(x) + phase[k]);
  return w;
}

}  // namespace hairlod::sim
