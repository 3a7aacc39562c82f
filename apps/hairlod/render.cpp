// hairlod render: render the .hair frames of a cache (hairlod simulate's OUT/cache) to
// PNG frames and an MP4; the head and the render settings come from the scene (default:
// the built-in one), the head pose and camera from its motion and camera at each frame's
// time.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <system_error>

#include "common.h"
#include "core/error.h"
#include "io/atomic_file.h"
#include "io/hair_file.h"
#include "render/draw_list.h"
#include "render/gl_context.h"
#include "render/gl_renderer.h"
#include "render_output.h"
#include "sim/head_motion.h"

namespace hairlod::app {
namespace {

struct RenderOptions {
  std::string cache;
  std::string scene;
  std::string out;
  std::string size;
  double fps = 0.0;
  bool no_video = false;
};

void runRender(const RenderOptions& o) {
  namespace fs = std::filesystem;
  // the cache's frames, in order
  std::error_code ec;
  if (!fs::is_directory(o.cache, ec))
    throw InputError(o.cache, "cache", "expected a folder of frame_NNNN.hair files");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(o.cache, ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("frame_", 0) == 0 && e.path().extension() == ".hair") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(o.cache, "cache", "no frame_NNNN.hair files in the folder");

  SceneDesc scene = loadScene(o.scene);
  if (!o.size.empty()) parseSize(o.size, scene.camera.width, scene.camera.height);
  if (o.fps > 0.0) scene.physics.fps = static_cast<float>(o.fps);
  const Model model = loadModel(scene);
  const int width = model.scene.camera.width, height = model.scene.camera.height;
  // beside the cache by default: OUT/cache → OUT
  fs::path out = o.out;
  if (out.empty()) {
    const fs::path c = fs::path(o.cache).lexically_normal();
    const fs::path base = c.filename().empty() ? c.parent_path() : c;
    out = base.filename() == "cache" ? base.parent_path() : base;
    if (out.empty()) out = ".";
  }
  FrameOutput output(out.string(), model.scene.name, width, height, model.scene.physics.fps,
                     !o.no_video);
  render::keepFreedMemoryForSoftwareGl();
  std::unique_ptr<render::GlContext> context = render::GlContext::create();
  render::GlRenderer renderer(*context, model.scene.render, width, height);

  HairCurves curves;
  lod::HairGeometry geometry;
  render::DrawList list;
  render::Image image;
  State state;  // only the head pose: the cache holds strands, not levels
  std::vector<double> render_ms;
  Progress progress("render", static_cast<int>(files.size()));
  for (std::size_t i = 0; i < files.size(); ++i) {
    curves = io::readHairFile(files[i].string());
    // frame N of a cache is the state after N steps
    state.time = static_cast<double>(i + 1) / model.scene.physics.fps;
    const sim::HeadPose pose = sim::headPose(model.scene.motion, state.time);
    state.head_rotation = pose.rotation.cast<float>();
    state.head_translation = pose.translation.cast<float>();
    const auto t0 = std::chrono::steady_clock::now();
    const lod::CameraView camera = lod::evaluateCamera(model.scene.camera, state.time);
    render::curvesGeometry(curves, camera, model.scene.lod, geometry);
    render::buildDrawList(model, state, geometry, camera, list);
    const auto t1 = std::chrono::steady_clock::now();
    renderer.render(list, image);
    render_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
    (void)t0;
    output.write(static_cast<int>(i + 1), image);
    progress.update(static_cast<int>(i + 1));
  }
  progress.finish();

  // render_ms goes into the frames of the cache's stats.json when it has them, else into
  // a stats.json of its own
  const std::string stats_path = (out / "stats.json").string();
  nlohmann::json stats;
  bool merged = false;
  if (fs::exists(stats_path, ec)) {
    try {
      stats = nlohmann::json::parse(io::readFile(stats_path));
      if (stats.contains("frames") && stats["frames"].is_array() &&
          stats["frames"].size() == render_ms.size()) {
        for (std::size_t i = 0; i < render_ms.size(); ++i)
          stats["frames"][i]["render_ms"] = render_ms[i];
        merged = true;
      }
    } catch (const std::exception&) {
      merged = false;
    }
  }
  if (!merged) {
    stats = {{"scene", model.scene.name}, {"cache", o.cache}, {"frames", nlohmann::json::array()}};
    for (std::size_t i = 0; i < render_ms.size(); ++i)
      stats["frames"].push_back({{"frame", i + 1}, {"render_ms", render_ms[i]}});
  }
  stats["width"] = width;
  stats["height"] = height;
  stats["renderer"] = context->renderer();
  io::writeFileAtomic(stats_path, stats.dump(1));
  output.finish();
  double total = 0.0;
  for (double v : render_ms) total += v;
  fmt::print("rendered {} cached frames at {}x{}: render {:.1f} ms/frame on {}; wrote {}\n",
             render_ms.size(), width, height, total / static_cast<double>(render_ms.size()),
             context->renderer(), out.string());
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Render a cache of .hair frames (hairlod simulate's OUT/cache) to OUT/frames/*.png and "
      "OUT/<scene>.mp4");
  cmd->add_option("cache", o->cache, "folder of frame_NNNN.hair files")->required();
  cmd->add_option("--scene", o->scene,
                  "scene JSON the cache was simulated from: head, camera, render settings "
                  "(default: the built-in benchmark head)");
  cmd->add_option("--out,-o", o->out, "output folder (default: the folder holding the cache)");
  cmd->add_option("--size,-s", o->size, "image size WxH, both even (default: the scene's)");
  cmd->add_option("--fps", o->fps, "frames per second of the cache and the video")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_flag("--no-video", o->no_video, "write the PNG frames only");
  cmd->callback([o] { runRender(*o); });
}

}  // namespace hairlod::app
