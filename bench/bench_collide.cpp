// Collision (src/collide) per 1/30 s frame, the step's own collide_ms (manual time):
//  - BM_CollideStrands/threads: the default head (8045 strands) at strands, the head
//    shaking 20° at 0.8 Hz in the default gusty wind: hair–hair (strands as groups, the
//    default) + head, after 20 frames of settling;
//  - BM_CollideStrandsHeadOnly, BM_CollideStrandsHairOnly: one of the two parts alone;
//  - BM_CollideStrandsField, BM_CollideStrandsFieldHeadOnly: the same colliding with the
//    head's distance field (collision_surface "field"; max_pen_mm: the deepest node left
//    inside the true mesh over the timed frames, as every benchmark reports);
//  - BM_CollideStrandsEach/threads: the same with every strand segment its own volume in
//    the hair grid (StrandVolumes::Each);
//  - BM_CollideClusters, BM_CollideStrips: every section at that level;
//  - BM_CollideScaling/strands: 1k … 32k strands on the same head (the default strips and
//    clusters), 2 threads; the log-log slope of cost against strands is printed at the end.
// Arg: worker threads (or strands for the scaling series).

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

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

// the default head colliding with its distance fields (collision_surface "field")
const Model& fieldModel() {
  static const Model m = [] {
    SceneDesc sc = shakingScene(8045);
    sc.physics.collision_surface = PhysicsDesc::CollisionSurface::Field;
    return style::buildModel(sc);
  }();
  return m;
}

struct Totals {
  double pairs = 0, contacts = 0, head = 0, queries = 0, frames = 0;
  double penetration = 0;  // m, the deepest over the frames
};

enum class Parts { Both, HeadOnly, HairOnly };

void runCollide(benchmark::State& bs, const Model& m, LodMode mode, int threads,
                collide::StrandVolumes as, Totals* totals = nullptr, Parts parts = Parts::Both) {
  tbb::global_control g(tbb::global_control::max_allowed_parallelism,
                        static_cast<std::size_t>(threads));
  Controls controls = Controls::fromScene(m.scene);
  controls.lod_mode = mode;
  State state = sim::makeState(m, controls, mode);
  sim::Stepper stepper;
  const double dt = 1.0 / m.scene.physics.fps;
  for (int f = 0; f < 20; ++f) sim::step(m, state, controls, dt, stepper);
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

// the same with the head's distance field (collision_surface "field")
void BM_CollideStrandsField(benchmark::State& bs) {
  runCollide(bs, fieldModel(), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrandsField)->Apply(oneAndTwoThreads);

void BM_CollideStrandsFieldHeadOnly(benchmark::State& bs) {
  runCollide(bs, fieldModel(), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups, nullptr, Parts::HeadOnly);
}
BENCHMARK(BM_CollideStrandsFieldHeadOnly)->Apply(oneAndTwoThreads);

void BM_CollideStrandsEach(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strands, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Each);
}
BENCHMARK(BM_CollideStrandsEach)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(10);

void BM_CollideClusters(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Clusters, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideClusters)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime()
    ->Iterations(60);

void BM_CollideStrips(benchmark::State& bs) {
  runCollide(bs, model(8045), LodMode::Strips, static_cast<int>(bs.range(0)),
             collide::StrandVolumes::Groups);
}
BENCHMARK(BM_CollideStrips)->Arg(2)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(60);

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
