// Strands-only dynamics of the default head (8045 strands): the cost of one 1/30 s
// frame at the stable sub-steps (RK4, length restore) and by the implicit step; of
// scenes/fig1-long-curly-red.json as shipped; and of fig1's curl on the default drape by
// RK4 and by the implicit step, at the default k_φ and at k_φ = 8e-4. Each frame is a whole
// sim::step, so the motion is the real simulation's (the collision pass after the dynamics
// keeps the hair on the head), but the time reported is the step's own dynamics timer
// (StepStats::dyn_ms: the inputs and the integration). The collision pass is
// bench_collide's; its mean and the whole step's are counters here.
//   bench_dynamics [--benchmark_filter=...]      (Arg = worker threads)

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>

#include "core/controls.h"
#include "io/scene_json.h"
#include "sim/dynamics_kernel.h"
#include "sim/step.h"
#include "style/model_builder.h"

namespace {

using namespace hairlod;

const Model& defaultModel() {
  static const Model model = style::buildModel(SceneDesc{});
  return model;
}

// fig1's curl (35° a node, 4.5 cm period, 45 cm) on the default drape, fig1's wind and still
// head, the default springs; config: bit 0 the implicit integrator, bit 1 k_φ = k_θ = 8e-4
const Model& curlsModel(int config) {
  static Model models[4];
  Model& m = models[config];
  if (m.strandCount() == 0) {
    SceneDesc sc;
    sc.hair.style.kind = StyleKind::Curly;
    sc.hair.style.length = 0.45f;
    sc.hair.style.angle_deg = 35;
    sc.hair.style.period = 0.045f;
    sc.wind.direction = Vec3(0.4f, 0.1f, -1).normalized();
    sc.wind.speed = 3.0f;
    sc.wind.gust_strength = 1.5f;
    if (config & 1) sc.physics.integrator = PhysicsDesc::Integrator::Implicit;
    if (config & 2) sc.physics.k_phi = sc.physics.k_theta = 8e-4f;
    m = style::buildModel(sc);
  }
  return m;
}

void runFrames(benchmark::State& bs, Controls controls, const Model& model) {
  controls.lod_mode = LodMode::Strands;  // every section at strands: the dynamics alone
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(bs.range(0)));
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

// every case: milliseconds of the step's own dynamics timer, at least 0.4 s of frames
void timedFrames(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)->UseManualTime()->MinTime(0.4);
}

// the default scene: wind with gusts, still head
void BM_DynamicsDefaultHead(benchmark::State& bs) {
  runFrames(bs, Controls::fromScene(defaultModel().scene), defaultModel());
}
BENCHMARK(BM_DynamicsDefaultHead)->Arg(1)->Arg(2)->Apply(timedFrames);

// the same with the head shaking
void BM_DynamicsShakingHead(benchmark::State& bs) {
  Controls c = Controls::fromScene(defaultModel().scene);
  c.motion.kind = MotionKind::Shake;
  runFrames(bs, c, defaultModel());
}
BENCHMARK(BM_DynamicsShakingHead)->Arg(2)->Apply(timedFrames);

// the default head stepped by the implicit integrator
void BM_DynamicsDefaultHeadImplicit(benchmark::State& bs) {
  static const Model model = [] {
    SceneDesc sc;
    sc.physics.integrator = PhysicsDesc::Integrator::Implicit;
    return style::buildModel(sc);
  }();
  runFrames(bs, Controls::fromScene(model.scene), model);
}
BENCHMARK(BM_DynamicsDefaultHeadImplicit)->Arg(2)->Apply(timedFrames);

// scenes/fig1-long-curly-red.json as shipped (sag-free stiff curls by the implicit step)
void BM_DynamicsFig1Scene(benchmark::State& bs) {
  static const Model model =
      style::buildModel(io::readScene(HAIRLOD_SOURCE_DIR "/scenes/fig1-long-curly-red.json"));
  runFrames(bs, Controls::fromScene(model.scene), model);
}
BENCHMARK(BM_DynamicsFig1Scene)->Arg(2)->Apply(timedFrames);

// curls: RK4 and implicit at the default stiffness, then at k_φ = 8e-4 (2 threads)
template <int kConfig>
void BM_DynamicsCurls(benchmark::State& bs) {
  runFrames(bs, Controls::fromScene(curlsModel(kConfig).scene), curlsModel(kConfig));
}
BENCHMARK(BM_DynamicsCurls<0>)->Name("BM_DynamicsCurls/rk4")->Arg(2)->Apply(timedFrames);
BENCHMARK(BM_DynamicsCurls<1>)->Name("BM_DynamicsCurls/implicit")->Arg(2)->Apply(timedFrames);
BENCHMARK(BM_DynamicsCurls<2>)->Name("BM_DynamicsCurls/rk4_stiff")->Arg(2)->Apply(timedFrames);
BENCHMARK(BM_DynamicsCurls<3>)->Name("BM_DynamicsCurls/implicit_stiff")->Arg(2)->Apply(timedFrames);

}  // namespace

BENCHMARK_MAIN();
