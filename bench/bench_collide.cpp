// Collision (src/collide) per 1/30 s frame, the step's own collide_ms (manual time), on the
// default head (8045 strands) shaking 20° at 0.8 Hz in the default gusty wind, after 20 frames
// of settling. The defaults: hair–hair as a volume, the head by its fields at every level
// (collision_surface "field").
//  - BM_CollideStrands/threads: at strands, hair–hair + head;
//  - BM_CollideStrandsHeadOnly, BM_CollideStrandsHairOnly: one of the two parts alone;
//  - BM_CollideStrandsPairs (hair–hair "pairs", strands as groups), BM_CollideStrandsMesh
//    (the exact mesh), BM_CollideStrandsMeshPairs (both: the defaults before the volume),
//    BM_CollideStrandsEach (pairs, every strand segment its own volume);
//  - BM_CollideClusters, BM_CollideStrips (and …Pairs): every section at that level;
//  - BM_Frame/level (0 strips, 1 clusters, 2 strands): the whole step() at one level, the time
//    being its dyn_ms + collide_ms + lod_ms (the drawn measures, measure_ms, left out: they
//    are the stats' cost, not the simulation's);
//  - BM_CollideScaling/strands: 1k … 32k strands on the same head (the default strips and
//    clusters), 2 threads; the log-log slope of cost against strands is printed at the end.
// Every benchmark reports max_pen_mm: the deepest node left inside the true mesh.
// Arg: worker threads (or strands for the scaling series, or the level).

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <utility>

#include "sim/step.h"
#include "style/model_builder.h"

using namespace hairlod;

namespace {

SceneDesc shakingScene(int strands) {
  SceneDesc sc;
  sc.hair.strands = strands;
  sc.motion.kind = MotionKind::Shake;
  sc.motion.amplitude_deg = 20.0f;
  sc.motion.frequency = 0.8f;
  return sc;
}

const Model& model(int strands) {
  static std::map<int, Model> models;
  auto it = models.find(strands);
  if (it == models.end())
    it = models.emplace(strands, style::buildModel(shakingScene(strands))).first;
  return it->second;
}

// the default head with another head surface or hair–hair model
const Model& variantModel(PhysicsDesc::CollisionSurface surface, PhysicsDesc::HairHair hair) {
  static std::map<std::pair<int, int>, Model> models;
  const std::pair<int, int> key{static_cast<int>(surface), static_cast<int>(hair)};
  auto it = models.find(key);
  if (it == models.end()) {
    SceneDesc sc = shakingScene(8045);
    sc.physics.collision_surface = surface;
    sc.physics.hair_hair = hair;
    it = models.emplace(key, style::buildModel(sc)).first;
  }
  return it->second;
}
using CS = PhysicsDesc::CollisionSurface;
using HH = PhysicsDesc::HairHair;

struct Totals {
  double pairs = 0, contacts = 0, head = 0, queries = 0, frames = 0;
  double penetration = 0;  // m, the deepest over the frames
};

enum class Parts { Both, HeadOnly, HairOnly };

// The scene's hair at `mode` after 20 frames of settling (what every benchmark times from).
struct Settled {
  Controls controls;
  State state;
  sim::Stepper stepper;
  double dt;
  Settled(const Model& m, LodMode mode)
      : controls(Controls::fromScene(m.scene)), dt(1.0 / m.scene.physics.fps) {
    controls.lod_mode = mode;
    state = sim::makeState(m, controls, mode);
    for (int f = 0; f < 20; ++f) sim::step(m, state, controls, dt, stepper);
  }
};

void runCollide(benchmark::State& bs, const Model& m, LodMode mode, int threads,
                collide::StrandVolumes as, Totals* totals = nullptr, Parts parts = Parts::Both) {
  tbb::global_control g(tbb::global_control::max_allowed_parallelism,
                        static_cast<std::size_t>(threads));
  Settled run(m, mode);
  Controls& controls = run.controls;
  State& state = run.state;
  sim::Stepper& stepper = run.stepper;
  const double dt = run.dt;
  Totals t;
  collide::CollisionParams params = sim::collisionParams(m, controls);
  params.strands_as = as;
  params.hair = params.hair && parts != Parts::HeadOnly;
  params.head = params.head && parts != Parts::HairOnly;
  for (auto _ : bs) {
    // the frame's dynamics (untimed), then its collisions as step() runs them
    controls.hair_collision = false;
    controls.head_collision = false;
    sim::step(m, state, controls, dt, stepper);
    const sim::HeadKinematics k = sim::headKinematics(controls.motion, state.time);
    const collide::RigidMotion motion{k.R.cast<float>(), k.T.cast<float>(), k.dR.cast<float>(),
                                      k.dT.cast<float>()};
    const auto t0 = std::chrono::steady_clock::now();
    const collide::CollisionStats cs =
        collide::collide(m, stepper.collision_world, state, motion, params, stepper.collision);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    bs.SetIterationTime(ms * 1e-3);
    t.pairs += static_cast<double>(cs.hair_pairs_tested);
    t.contacts += cs.hair_contacts;
    t.head += cs.head_contacts;
    t.queries += cs.head_queries;
    t.penetration = std::max(t.penetration, static_cast<double>(cs.max_penetration));
    t.frames += 1;
  }
  bs.counters["pairs_tested"] = t.pairs / t.frames;
  bs.counters["hair_contacts"] = t.contacts / t.frames;
  bs.counters["head_contacts"] = t.head / t.frames;
  bs.counters["head_queries"] = t.queries / t.frames;
  bs.counters["max_pen_mm"] = t.penetration * 1000.0;
  if (totals) *totals = t;
}

// the strand benchmarks' registration: one and two worker threads, 60 timed frames each
void oneAndTwoThreads(benchmark::internal::Benchmark* b) {
  b->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(60);
}

void BM_CollideStrands(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrands)->Apply(oneAndTwoThreads);

// the two parts of BM_CollideStrands on their own (the other part off in the timed call,
// both on in the untimed settling)
void BM_CollideStrandsHeadOnly(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups, nullptr, Parts::HeadOnly);
}
BENCHMARK(BM_CollideStrandsHeadOnly)->Apply(oneAndTwoThreads);

void BM_CollideStrandsHairOnly(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups, nullptr, Parts::HairOnly);
}
BENCHMARK(BM_CollideStrandsHairOnly)->Apply(oneAndTwoThreads);

void BM_CollideStrandsPairs(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Field, HH::Pairs), LodMode::Strands,
             static_cast<int>(bs.range(0)), collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrandsPairs)->Apply(oneAndTwoThreads);

void BM_CollideStrandsMesh(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Mesh, HH::Volume), LodMode::Strands,
             static_cast<int>(bs.range(0)), collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrandsMesh)->Apply(oneAndTwoThreads);

void BM_CollideStrandsMeshPairs(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Mesh, HH::Pairs), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrandsMeshPairs)->Apply(oneAndTwoThreads);

void BM_CollideStrandsEach(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Field, HH::Pairs), LodMode::Strands,
             static_cast<int>(bs.range(0)), collide::StrandVolumes::Each);
}
BENCHMARK(BM_CollideStrandsEach)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(10);

void levelBenchmarks(benchmark::internal::Benchmark* b) {
  b->Arg(2)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(60);
}

void BM_CollideClusters(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Clusters, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideClusters)->Apply(levelBenchmarks);

void BM_CollideClustersPairs(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Field, HH::Pairs), LodMode::Clusters,
             static_cast<int>(bs.range(0)), collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideClustersPairs)->Apply(levelBenchmarks);

void BM_CollideStrips(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strips, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrips)->Apply(levelBenchmarks);

void BM_CollideStripsPairs(benchmark::State& bs) {
  runCollide(bs, variantModel(CS::Field, HH::Pairs), LodMode::Strips, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStripsPairs)->Apply(levelBenchmarks);

// The whole frame at one level (2 threads): what step() spends on the simulation
void BM_Frame(benchmark::State& bs) {
  tbb::global_control g(tbb::global_control::max_allowed_parallelism, 2);
  const Model& m = model(8045);
  const LodMode mode =
      std::array{LodMode::Strips, LodMode::Clusters, LodMode::Strands}[bs.range(0)];
  Settled run(m, mode);
  Controls& controls = run.controls;
  State& state = run.state;
  sim::Stepper& stepper = run.stepper;
  const double dt = run.dt;
  double dyn = 0, col = 0, frames = 0;
  for (auto _ : bs) {
    sim::step(m, state, controls, dt, stepper);
    const StepStats& st = state.stats;
    bs.SetIterationTime((st.dyn_ms + st.collide_ms + st.lod_ms) * 1e-3);
    dyn += st.dyn_ms, col += st.collide_ms, frames += 1;
  }
  bs.counters["dyn_ms"] = dyn / frames;
  bs.counters["collide_ms"] = col / frames;
}
BENCHMARK(BM_Frame)
    ->Arg(2)
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(60);

void BM_CollideScaling(benchmark::State& bs) {
  const int strands = static_cast<int>(bs.range(0));
  runCollide(bs, model(strands), LodMode::Strands, 2, collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideScaling)
    ->Arg(1000)
    ->Arg(4000)
    ->Arg(8000)
    ->Arg(16000)
    ->Arg(32000)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(30);

// Keeps the scaling series' times to fit the slope after the run.
class SlopeReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.run_name.function_name == "BM_CollideScaling" && r.iterations > 0)
        times_[std::stoi(r.run_name.args)] = r.GetAdjustedRealTime();
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    if (times_.size() < 2) return;
    // least-squares slope of log(time) against log(strands)
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(times_.size());
    for (const auto& [strands, ms] : times_) {
      const double x = std::log(strands), y = std::log(ms);
      sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    std::printf("collision cost vs strands (2 threads):");
    for (const auto& [strands, ms] : times_) std::printf(" %d: %.2f ms;", strands, ms);
    std::printf("\nlog-log slope %.3f (target <= 1.1)\n", slope);
  }

 private:
  std::map<int, double> times_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  SlopeReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
