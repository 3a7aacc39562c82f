// hairlod run: simulate a scene and render it: OUT/frames/frame_NNNN.png, OUT/<scene>.mp4
// and OUT/stats.json (the step's statistics plus render_ms per frame).

#include <fmt/format.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "common.h"
#include "core/controls.h"
#include "core/error.h"
#include "frame_stats.h"
#include "io/atomic_file.h"
#include "lod/geometry.h"
#include "render/draw_list.h"
#include "render/gl_context.h"
#include "render/gl_renderer.h"
#include "render_output.h"
#include "sim/step.h"

namespace hairlod::app {
namespace {

struct RunOptions {
  std::string scene;
  std::string out = "out/run";
  int frames = 0;
  std::string size;
  std::string lod;
  double fps = 0.0;
  int threads = 0;
  bool no_video = false;
};

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void runRun(const RunOptions& o) {
  std::optional<tbb::global_control> threads;
  if (o.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, o.threads);
  // the scene, with the command line's size and frame rate (the level of detail measures
  // pixels on the image that is rendered)
  SceneDesc scene = loadScene(o.scene);
  if (!o.size.empty()) parseSize(o.size, scene.camera.width, scene.camera.height);
  if (scene.camera.width % 2 || scene.camera.height % 2)
    throw InputError(scene.source.empty() ? "<scene>" : scene.source, "camera.width",
                     "expected an even image size for the video");
  if (o.fps > 0.0) scene.physics.fps = static_cast<float>(o.fps);
  const Model model = loadModel(scene);
  const std::string lod_name = o.lod.empty() ? model.scene.simulation.lod : o.lod;
  LodMode mode = LodMode::Auto;
  parseLodMode(lod_name, mode);
  const int frames = o.frames > 0 ? o.frames : model.scene.simulation.frames;
  const int width = model.scene.camera.width, height = model.scene.camera.height;
  const RenderDesc& rd = model.scene.render;

  // output first (an unwritable folder fails before any work), then the GL context
  FrameOutput output(o.out, model.scene.name, width, height, model.scene.physics.fps, !o.no_video);
  render::keepFreedMemoryForSoftwareGl();
  std::unique_ptr<render::GlContext> context = render::GlContext::create();
  render::GlRenderer renderer(*context, rd, width, height);

  Controls controls = Controls::fromScene(model.scene);
  controls.lod_mode = mode;
  State state = sim::makeState(model, controls);
  State previous, sub;
  sim::Stepper stepper;
  lod::GeometryTables tables;
  tables.build(model);
  lod::HairGeometry geometry;
  render::DrawList list;
  render::Image image;
  const double dt = 1.0 / model.scene.physics.fps;
  const int subframes = std::max(rd.motion_blur_subframes, 1);
  nlohmann::json frames_json = nlohmann::json::array();
  Progress progress("run", frames);
  double render_total = 0.0;
  for (int f = 1; f <= frames; ++f) {
    if (subframes > 1) previous = state;
    sim::step(model, state, controls, dt, stepper);
    double geometry_ms = 0.0, render_ms = 0.0;
    if (subframes == 1) {
      const auto t0 = std::chrono::steady_clock::now();
      const lod::CameraView camera = lod::evaluateCamera(model.scene.camera, state.time);
      lod::buildGeometry(model, state, camera, tables, geometry);
      render::buildDrawList(model, state, geometry, camera, list);
      geometry_ms = msSince(t0);
      const auto t1 = std::chrono::steady_clock::now();
      renderer.render(list, image);
      render_ms = msSince(t1);
    } else {
      // motion blur: sub-frames spread over the open shutter, which closes at the frame
      renderer.beginFrame();
      for (int k = 0; k < subframes; ++k) {
        const float t = 1.0f - rd.shutter +
                        rd.shutter * (static_cast<float>(k) + 0.5f) / static_cast<float>(subframes);
        auto t0 = std::chrono::steady_clock::now();
        render::interpolateState(previous, state, t, sub);
        const lod::CameraView camera = lod::evaluateCamera(model.scene.camera, sub.time);
        lod::buildGeometry(model, sub, camera, tables, geometry);
        render::buildDrawList(model, sub, geometry, camera, list);
        geometry_ms += msSince(t0);
        t0 = std::chrono::steady_clock::now();
        renderer.addSubframe(list, 1.0f / static_cast<float>(subframes));
        render_ms += msSince(t0);
      }
      const auto t0 = std::chrono::steady_clock::now();
      renderer.finishFrame(image);
      render_ms += msSince(t0);
    }
    output.write(f, image);
    nlohmann::json js = frameStats(f, state.stats);
    js["geometry_ms"] = geometry_ms;
    js["render_ms"] = render_ms;
    js["png_ms"] = output.pngMs();
    js["strand_segments"] = renderer.timings().strand_segments;
    js["surface_triangles"] = renderer.timings().surface_triangles;
    frames_json.push_back(std::move(js));
    render_total += render_ms;
    progress.update(f);
  }
  progress.finish();
  nlohmann::json stats = runStats(model, lod_name);
  stats["width"] = width;
  stats["height"] = height;
  stats["renderer"] = context->renderer();
  stats["gl_platform"] = context->platform();
  stats["msaa"] = rd.msaa;
  stats["shadows"] = rd.shadows;
  stats["shadow_layers"] = rd.shadow_layers;
  stats["motion_blur_subframes"] = subframes;
  stats["frames"] = std::move(frames_json);
  io::writeFileAtomic((std::filesystem::path(o.out) / "stats.json").string(), stats.dump(1));
  output.finish();  // a video that could not be made fails the run, after the frames
  fmt::print(
      "rendered {} frames of '{}' at {}x{} ({} strands, {} clusters, {} strips): "
      "render {:.1f} ms/frame on {}; wrote {}\n",
      frames, model.scene.name, width, height, model.strandCount(), model.clusterCount(),
      model.stripCount(), render_total / frames, context->renderer(), o.out);
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Simulate and render a scene: OUT/frames/frame_NNNN.png, OUT/<scene>.mp4 (ffmpeg) and "
      "OUT/stats.json");
  cmd->add_option("scene", o->scene, "scene JSON file (default: the built-in benchmark head)");
  cmd->add_option("--frames,-n", o->frames,
                  "frames to render (default: the scene's simulation.frames)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--size,-s", o->size,
                  "image size WxH, both even (default: the scene's camera.width x height)");
  cmd->add_option("--out,-o", o->out, "output folder")->capture_default_str();
  cmd->add_option("--lod", o->lod,
                  "level of detail: strands|clusters|strips|auto (default: the scene's)")
      ->check(CLI::IsMember({"strands", "clusters", "strips", "auto"}));
  cmd->add_option("--fps", o->fps,
                  "frames per second of the simulation and the video (default: physics.fps)")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--threads,-t", o->threads, "worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--no-video", o->no_video, "write the PNG frames only");
  cmd->callback([o] { runRun(*o); });
}

}  // namespace hairlod::app
