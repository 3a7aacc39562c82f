// Strands-only dynamics of the default head (8045 strands): the cost of one 1/30 s
// frame at the default sub-steps (4 RK4 steps, length restore). Each frame is a whole
// sim::step, so the motion is the real simulation's (the collision pass after the dynamics
// keeps the hair on the head), but the time reported is the step's own dynamics timer
// (StepStats::dyn_ms: the inputs and the integration). The collision pass is
// bench_collide's; its mean and the whole step's are counters here.
//   bench_dynamics [--benchmark_filter=...]      (Arg = worker threads)

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>

#include "core/controls.h"
#include "sim/dynamics_kernel.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace {

using namespace hairlod;

const Model& defaultModel() {
  static const Model model = style::buildModel(SceneDesc{});
  return model;
}

void runFrames(benchmark::State& bs, Controls controls) {
  controls.lod_mode = LodMode::Strands;  // every section at strands: the dynamics alone
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(bs.range(0)));
  const Model& model = defaultModel();
  State state = sim::makeState(model, controls, sim::LodMode::Strands);
  sim::Stepper stepper;
  const double dt = 1.0 / model.scene.physics.fps;
  // settle a little so contacts and motion are typical
  for (int i = 0; i < 10; ++i) sim::step(model, state, controls, dt, stepper);
  double substeps = 0, refined = 0, collide_ms = 0, step_ms = 0;
  for (auto _ : bs) {
    const auto start = std::chrono::steady_clock::now();
    sim::step(model, state, controls, dt, stepper);
    step_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    bs.SetIterationTime(state.stats.dyn_ms * 1e-3);
    substeps += state.stats.substeps;
    refined += state.stats.refined_substeps;
    collide_ms += state.stats.collide_ms;
    benchmark::DoNotOptimize(state.level(Level::Strand).px.data());
  }
  bs.counters["strands"] = model.strandCount();
  bs.counters["nodes"] = model.pool(Level::Strand).node_total;
  // sub-steps actually taken (the scene asks for 4; more where stability needs them)
  bs.counters["substeps"] = substeps / static_cast<double>(bs.iterations());
  // block sub-steps redone as two halves, per frame
  bs.counters["refined"] = refined / static_cast<double>(bs.iterations());
  // the rest of the step, ms per frame: its collision pass, and the whole step
  bs.counters["collide_ms"] = collide_ms / static_cast<double>(bs.iterations());
  bs.counters["step_ms"] = step_ms / static_cast<double>(bs.iterations());
}

// the default scene: wind with gusts, still head
void BM_DynamicsDefaultHead(benchmark::State& bs) {
  runFrames(bs, Controls::fromScene(defaultModel().scene));
}
BENCHMARK(BM_DynamicsDefaultHead)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->MinTime(0.4);

// the same with the head shaking
void BM_DynamicsShakingHead(benchmark::State& bs) {
  Controls c = Controls::fromScene(defaultModel().scene);
  c.motion.kind = MotionKind::Shake;
  runFrames(bs, c);
}
BENCHMARK(BM_DynamicsShakingHead)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->MinTime(0.4);

}  // namespace

BENCHMARK_MAIN();
