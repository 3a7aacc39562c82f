#include "sim/dynamics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "sim/dynamics_kernel.h"

namespace hairlod::sim {
namespace {

using KernelFn = DynamicsStats (*)(const Model&, State&, Level, const FrameInputs&, int, int);

// AVX-512 where the CPU has it (x86-64-v4), else AVX2 (x86-64-v3, the build's baseline).
// HAIRLOD_SIMD=avx2 forces the AVX2 kernel.
KernelFn chooseKernel() {
  const char* force = std::getenv("HAIRLOD_SIMD");
  if (force && std::strcmp(force, "avx2") == 0) return &kernel_avx2::integrateBlocks;
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512cd"))
    return &kernel_avx512::integrateBlocks;
#endif
  return &kernel_avx2::integrateBlocks;
}

}  // namespace

const char* dynamicsKernelName() {
  static const char* name =
      chooseKernel() == &kernel_avx512::integrateBlocks ? "avx512 (16 lanes)" : "avx2 (8 lanes)";
  return name;
}

int stableSubsteps(const Model& model, double frame_dt) {
  const PhysicsDesc& ph = model.scene.physics;
  // the root joint has no parent segment to share its reaction with: about half the
  // frequency factor of an inner joint for the same stiffness
  const double k = std::max({double(ph.k_phi), double(ph.k_theta), 0.25 * ph.k_root});
  float lmin = 0.0f;
  for (const SkeletonPool& p : model.pools)
    if (p.min_segment_length > 0 && (lmin == 0 || p.min_segment_length < lmin))
      lmin = p.min_segment_length;
  int n = std::max(1, ph.substeps);
  if (k > 0 && lmin > 0) {
    const double h = 0.45 * lmin * std::sqrt(ph.node_mass / k);
    n = std::max(n, static_cast<int>(std::ceil(frame_dt / h - 1e-9)));
  }
  return std::min(n, 256);
}

void FrameInputs::prepare(const Model& model, const Controls& controls, double start,
                          double frame_dt) {
  substeps = stableSubsteps(model, frame_dt);
  t0 = start;
  dt = frame_dt / substeps;
  head.resize(static_cast<std::size_t>(2 * substeps + 1));
  for (int j = 0; j <= 2 * substeps; ++j)
    head[j] = headKinematics(controls.motion, t0 + j * dt / 2);
  wind = WindField::at(controls.wind, t0 + 0.5 * frame_dt, controls.wind_enabled);
  gravity = controls.gravity_enabled ? model.scene.physics.gravity : Vec3::Zero();
  motion = &controls.motion;
}

DynamicsStats integrateLevel(const Model& model, State& state, Level level, const FrameInputs& in) {
  static const KernelFn kernel = chooseKernel();
  auto join = [](DynamicsStats a, const DynamicsStats& b) {
    a.max_length_error = std::max(a.max_length_error, b.max_length_error);
    a.max_length_correction = std::max(a.max_length_correction, b.max_length_correction);
    a.active_skeletons += b.active_skeletons;
    a.resets += b.resets;
    a.refined += b.refined;
    return a;
  };
  // blocks are independent: any split over threads gives the same result
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, model.pool(level).blockCount(), 4), DynamicsStats{},
      [&](const tbb::blocked_range<int>& r, DynamicsStats acc) {
        return join(acc, kernel(model, state, level, in, r.begin(), r.end()));
      },
      join);
}

}  // namespace hairlod::sim
