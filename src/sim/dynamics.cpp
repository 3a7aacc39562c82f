#include "sim/dynamics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/rod_energy.h"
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

double springEnergy(const Model& model, Level level, int s, const NodeState& nodes,
                    const Mat3& rotation, Vec3d* force) {
  using D3 = rod::V3<double>;
  const SkeletonPool& pool = model.pool(level);
  const PhysicsDesc& ph = model.scene.physics;
  const int o = pool.node_offset[s], n = pool.nodeCount(s);
  auto d3 = [](const Vec3& v) { return D3{v.x(), v.y(), v.z()}; };
  D3 x[kMaxNodes], f[kMaxNodes];
  for (int i = 0; i < n; ++i) {
    x[i] = d3(nodes.position(o + i));
    f[i] = D3{0, 0, 0};
  }
  const double e = rod::springGradient<double>(
      n, x, d3(rotation * pool.root_tangent[s]), d3(rotation * pool.root_normal[s]),
      [&](int i) { return rod::poolJoint(pool, ph, o + i, i == 0); }, double(ph.k_theta) - ph.k_phi,
      f);
  if (force)
    for (int i = 0; i < n; ++i) force[i] += Vec3d(f[i].x, f[i].y, f[i].z);
  return e;
}

int stableSubsteps(const Model& model, double frame_dt) {
  const PhysicsDesc& ph = model.scene.physics;
  // the root joint has no parent segment to share its reaction with: about half the
  // frequency factor of an inner joint for the same stiffness
  int n = std::max(1, ph.substeps);
  if (ph.integrator == PhysicsDesc::Integrator::Implicit) return std::min(n, 256);
  // a joint bent at rest by φ is stiffer by (2/(1 + cos φ))² (the bend map's scale)
  float bend = 1.0f, root = 1.0f, lmin = 0.0f;
  for (const SkeletonPool& p : model.pools) {
    bend = std::max(bend, p.max_bend_stiffening);
    root = std::max(root, p.max_root_stiffening);
    if (p.min_segment_length > 0 && (lmin == 0 || p.min_segment_length < lmin))
      lmin = p.min_segment_length;
  }
  const double k =
      std::max({double(ph.k_phi) * bend, double(ph.k_theta) * bend, 0.25 * ph.k_root * root});
  if (k > 0 && lmin > 0) {
    // a node between two segments of lmin weighs λ·lmin (a tip half that: its mode is
    // about as fast as the inner ones', having one spring fewer)
    const double m = double(ph.hair_linear_density) * lmin;
    const double h = 0.45 * lmin * std::sqrt(m / k);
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
  head_contacts = controls.head_collision;
  hair_support =
      controls.hair_collision && model.scene.physics.hair_hair == PhysicsDesc::HairHair::Volume;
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
