// Level of detail on the default head (8045 strands = 519 clusters = 173 strips):
//  - BM_SelectionAndTransitions: selection, switches, fades and the motion measure of all
//    173 sections per frame (the step's own lod_ms, manual time), over the default camera
//    path (close-up → far, with every section switching twice);
//  - BM_GeometryStrands: control points and subdivision of the whole head at strands
//    from the close-up camera (every rendered strand refined, with tangents);
//  - BM_GeometryClusters / BM_GeometryStrips: the same with every section at that level;
//  - BM_GeometryHybrid4: strands with four rendered strands per simulated one (32,180).
// Arg: worker threads.

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "lod/geometry.h"
#include "sim/step.h"
#include "style/model_builder.h"

using namespace hairlod;

namespace {

const Model& defaultModel() {
  static const Model model = style::buildModel(SceneDesc{});
  return model;
}

// the default head drawing four strands per simulated strand (hybrid, paper §3.7)
const Model& hybridModel() {
  static const Model model = [] {
    SceneDesc sc;
    sc.lod.hybrid = 4;
    return style::buildModel(sc);
  }();
  return model;
}

void BM_SelectionAndTransitions(benchmark::State& bs) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(bs.range(0)));
  const Model& model = defaultModel();
  Controls controls = Controls::fromScene(model.scene);
  controls.lod_mode = LodMode::Auto;
  const double dt = 1.0 / model.scene.physics.fps;
  const int path_frames = 240;
  State state = sim::makeState(model, controls);
  sim::Stepper stepper;
  long transitions = 0, frames = 0;
  for (auto _ : bs) {
    if (state.frame == path_frames) state = sim::makeState(model, controls);  // the path again
    sim::step(model, state, controls, dt, stepper);
    bs.SetIterationTime(state.stats.lod_ms * 1e-3);
    transitions += state.stats.transitions;
    frames += 1;
  }
  bs.counters["sections"] = static_cast<double>(model.sections.size());
  bs.counters["transitions_per_frame"] =
      static_cast<double>(transitions) / static_cast<double>(frames);
}
BENCHMARK(BM_SelectionAndTransitions)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(480);

void runGeometry(benchmark::State& bs, LodMode mode, const Model& model = defaultModel()) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(bs.range(0)));
  Controls controls = Controls::fromScene(model.scene);
  controls.lod_mode = mode;
  State state = sim::makeState(model, controls);
  for (int i = 0; i < 5; ++i) sim::step(model, state, controls, 1.0 / 30.0);
  lod::GeometryTables tables;
  tables.build(model);
  const lod::CameraView camera = lod::evaluateCamera(model.scene.camera, 0.0);
  lod::HairGeometry g;
  for (auto _ : bs) {
    lod::buildGeometry(model, state, camera, tables, g);
    benchmark::DoNotOptimize(g.px.data());
    benchmark::DoNotOptimize(g.sx.data());
  }
  bs.counters["curves"] = g.curveCount();
  bs.counters["strand_points"] = g.strandPointCount();
  bs.counters["surface_vertices"] = g.surfaceVertexCount();
  int depth = 0;
  for (auto d : g.section_depth) depth = std::max<int>(depth, d);
  bs.counters["max_depth"] = depth;
}

void BM_GeometryStrands(benchmark::State& bs) {
  runGeometry(bs, LodMode::Strands);
}
void BM_GeometryClusters(benchmark::State& bs) {
  runGeometry(bs, LodMode::Clusters);
}
void BM_GeometryStrips(benchmark::State& bs) {
  runGeometry(bs, LodMode::Strips);
}
void BM_GeometryHybrid4(benchmark::State& bs) {
  runGeometry(bs, LodMode::Strands, hybridModel());
}
BENCHMARK(BM_GeometryStrands)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GeometryClusters)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GeometryStrips)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GeometryHybrid4)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
