#pragma once
// The per-instruction-set dynamics kernels behind integrateLevel (dynamics_kernel.cpp,
// compiled once for AVX2 and once for AVX-512). Internal to src/sim.

#include "sim/dynamics.h"

namespace hairlod::sim {
namespace kernel_avx2 {
DynamicsStats integrateBlocks(const Model& model, State& state, Level level, const FrameInputs& in,
                              int block_begin, int block_end);
}
namespace kernel_avx512 {
DynamicsStats integrateBlocks(const Model& model, State& state, Level level, const FrameInputs& in,
                              int block_begin, int block_end);
}
/// The kernel integrateLevel uses on this CPU, e.g. "avx512 (16 lanes)".
const char* dynamicsKernelName();
}  // namespace hairlod::sim
