// Rendering the default head (8045 strands = 519 clusters = 173 strips) at 1280×720 on
// whatever EGL gives (llvmpipe on machines without a GPU), opacity shadow maps and 4×
// MSAA on, render only (the geometry is built once, before the timing):
//  - BM_RenderStrands: every section at strands, the close-up camera of the default path
//    (t = 0, 0.5 m): every rendered strand at the depth its screen size asks for;
//  - BM_RenderClusters: every section at clusters, same camera;
//  - BM_RenderStripsFar: every section at strips, the far end of the path (t = 8 s, 10 m);
//  - BM_RenderStrandsNoShadows / BM_RenderStrandsNoMsaa: what the two features cost;
//  - BM_Render*ByPart: the same frames with synchronous timings (glFinish after each part),
//    so the counters split a frame into upload, shadow pass, main pass, resolve and
//    read-back (the sum is a little above the frame: the parts no longer overlap).
// Each iteration is one frame: upload, shadow pass, main pass, resolve and read-back. PNG
// encoding and writing are not in it (the app's render_output does them after the frame).
//  - BM_StrandRasterizer: the CPU strand rasteriser alone (render/strand_raster.h, no GL)
//    on BM_RenderStrands' strands, projected and coloured on the CPU, over an empty image
//    at 1280×720 with 4 samples: binning and bands, the part of the CPU strand path that is
//    ours (the shading and the read-backs are not in it).

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "io/scene_json.h"
#include "lod/geometry.h"
#include "render/draw_list.h"
#include "render/gl_context.h"
#include "render/gl_renderer.h"
#include "render/strand_raster.h"
#include "sim/step.h"
#include "style/model_builder.h"

using namespace hairlod;

namespace {

render::GlContext* context() {
  static std::unique_ptr<render::GlContext> c = [] {
    std::unique_ptr<render::GlContext> made;
    try {
      render::keepFreedMemoryForSoftwareGl();
      made = render::GlContext::create();
      std::fprintf(stderr, "GL: %s, %s (%s)\n", made->renderer().c_str(), made->version().c_str(),
                   made->platform().c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "no GL context: %s\n", e.what());
    }
    return made;
  }();
  return c.get();
}

// A frame as the benchmarks draw it: the scene's model with every section at `mode`, three
// frames simulated, seen from its camera path at `time`. Built in place: the geometry's
// surface pieces point into the tables, which must outlive it.
struct BenchFrame {
  Model model;
  State state;
  lod::CameraView camera;
  lod::GeometryTables tables;
  lod::HairGeometry g;
};
std::unique_ptr<const BenchFrame> benchFrame(const SceneDesc& sc, LodMode mode, double time) {
  auto f = std::make_unique<BenchFrame>();
  f->model = style::buildModel(sc);
  Controls controls = Controls::fromScene(f->model.scene);
  controls.lod_mode = mode;
  f->state = sim::makeState(f->model, controls);
  for (int i = 0; i < 3; ++i) sim::step(f->model, f->state, controls, 1.0 / 30.0);
  f->tables.build(f->model);
  f->camera = lod::evaluateCamera(f->model.scene.camera, time);
  lod::buildGeometry(f->model, f->state, f->camera, f->tables, f->g);
  return f;
}

void runRender(benchmark::State& bs, LodMode mode, double time, bool shadows, int msaa,
               bool by_part = false) {
  if (!context()) {
    bs.SkipWithError("no EGL context");
    return;
  }
  // HAIRLOD_BENCH_SCENE: a scene file instead of the default (to try settings)
  const char* file = std::getenv("HAIRLOD_BENCH_SCENE");
  SceneDesc sc = file ? io::readScene(file) : SceneDesc{};
  sc.render.shadows = shadows;
  sc.render.msaa = msaa;
  const auto frame = benchFrame(sc, mode, time);
  const BenchFrame& f = *frame;
  const Model& model = f.model;
  render::DrawList list;
  render::buildDrawList(model, f.state, f.g, f.camera, list);
  render::GlRenderer renderer(*context(), model.scene.render, 1280, 720);
  render::Image image;
  renderer.setSynchronousTimings(by_part);
  renderer.render(list, image);  // shader compilation and first uploads
  double upload = 0, shadow = 0, draw = 0, resolve = 0, readback = 0, raster = 0;
  for (auto _ : bs) {
    renderer.render(list, image);
    const render::RenderTimings& t = renderer.timings();
    upload += t.upload_ms;
    shadow += t.shadow_ms;
    draw += t.draw_ms;
    resolve += t.resolve_ms;
    readback += t.readback_ms;
    raster += t.strand_raster_ms;
  }
  const double n = static_cast<double>(bs.iterations());
  bs.counters["segments"] = renderer.timings().strand_segments;
  bs.counters["triangles"] = renderer.timings().surface_triangles;
  bs.counters["upload_ms"] = upload / n;
  // without synchronous timings a pass's time is what issuing it cost (llvmpipe
  // rasterises when the frame is flushed), and finish_ms waits for the rest
  const char* suffix = by_part ? "_ms" : "_issue_ms";
  bs.counters[std::string("shadow") + suffix] = shadow / n;
  bs.counters[std::string("main") + suffix] = draw / n;
  bs.counters[std::string("resolve") + suffix] = resolve / n;
  bs.counters[by_part ? "readback_ms" : "finish_ms"] = readback / n;
  // the CPU strand path (strand_raster): capture, read-back of what GL drew, rasterising
  if (renderer.cpuStrands()) bs.counters["cpu_strands_ms"] = raster / n;
}

void BM_RenderStrands(benchmark::State& bs) {
  runRender(bs, LodMode::Strands, 0.0, true, 4);
}
void BM_RenderClusters(benchmark::State& bs) {
  runRender(bs, LodMode::Clusters, 0.0, true, 4);
}
void BM_RenderStripsFar(benchmark::State& bs) {
  runRender(bs, LodMode::Strips, 8.0, true, 4);
}
void BM_RenderStrandsNoShadows(benchmark::State& bs) {
  runRender(bs, LodMode::Strands, 0.0, false, 4);
}
void BM_RenderStrandsNoMsaa(benchmark::State& bs) {
  runRender(bs, LodMode::Strands, 0.0, true, 1);
}
void BM_RenderStrandsByPart(benchmark::State& bs) {
  runRender(bs, LodMode::Strands, 0.0, true, 4, true);
}
void BM_RenderClustersByPart(benchmark::State& bs) {
  runRender(bs, LodMode::Clusters, 0.0, true, 4, true);
}
void BM_RenderStripsFarByPart(benchmark::State& bs) {
  runRender(bs, LodMode::Strips, 8.0, true, 4, true);
}
void BM_StrandRasterizer(benchmark::State& bs) {
  const auto frame = benchFrame(SceneDesc{}, LodMode::Strands, 0.0);
  const BenchFrame& f = *frame;
  const lod::HairGeometry& g = f.g;
  constexpr int kW = 1280, kH = 720;
  std::vector<render::RasterPoint> pts;
  render::projectToWindow(render::viewProjection(f.camera), g.px.data(), g.py.data(), g.pz.data(),
                          static_cast<std::size_t>(g.strandPointCount()), kW, kH, pts);
  std::vector<std::uint32_t> colors(pts.size());
  std::vector<render::RasterCurve> curves(static_cast<std::size_t>(g.curveCount()));
  for (int c = 0; c < g.curveCount(); ++c) {
    const int first = g.curve_first[c], count = g.curve_first[c + 1] - first;
    curves[c] = {first, count, 1.0f, false, static_cast<std::uint32_t>(c) & 63u};
    for (int k = first; k < first + count; ++k) {
      const float u = static_cast<float>(k - first) / static_cast<float>(std::max(count - 1, 1));
      colors[k] = render::packColor(0.3f + 0.5f * u, 0.2f + 0.3f * u, 0.1f);
    }
  }
  const std::vector<std::uint8_t> clear_rgba(static_cast<std::size_t>(kW) * kH * 4, 0);
  const std::vector<float> depth(static_cast<std::size_t>(kW) * kH, 1.0f);
  std::vector<std::uint8_t> rgba;
  render::StrandRasterizer raster;
  for (auto _ : bs) {
    rgba = clear_rgba;
    raster.draw(pts.data(), colors.data(), curves, kW, kH, 4, 1.0f, rgba.data(), depth.data());
  }
  bs.counters["segments"] = raster.segments();
}

BENCHMARK(BM_StrandRasterizer)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStrands)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderClusters)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStripsFar)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStrandsNoShadows)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStrandsNoMsaa)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStrandsByPart)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderClustersByPart)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_RenderStripsFarByPart)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
