// hairlod simulate: simulate a scene, write one .hair file per frame and stats.json.

#include <fmt/format.h>
#include <tbb/global_control.h>

#include <unistd.h>
#include <CLI/CLI.hpp>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <system_error>

#include "common.h"
#include "core/controls.h"
#include "core/error.h"
#include "frame_stats.h"
#include "io/atomic_file.h"
#include "io/hair_file.h"
#include "sim/export.h"
#include "sim/step.h"

namespace hairlod::app {
namespace {

struct SimulateOptions {
  std::string scene;
  std::string out = "out/simulate";
  int frames = 0;
  std::string lod;
  int threads = 0;
};

void runSimulate(const SimulateOptions& o) {
  std::optional<tbb::global_control> threads;
  if (o.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, o.threads);
  const Model model = loadModel(o.scene);
  const std::string lod_name = o.lod.empty() ? model.scene.simulation.lod : o.lod;
  LodMode mode = LodMode::Auto;
  parseLodMode(lod_name, mode);  // CLI11 and the scene reader checked the name
  const int frames = o.frames > 0 ? o.frames : model.scene.simulation.frames;

  namespace fs = std::filesystem;
  // frames go to a scratch folder that replaces OUT/cache only when every frame is written,
  // so a failed run leaves no partial cache and a shorter rerun no stale frames
  const fs::path out(o.out), cache = out / "cache";
  const fs::path scratch = out / fmt::format(".cache-{}", static_cast<long>(::getpid()));
  std::error_code ec;
  fs::create_directories(scratch, ec);
  if (ec) throw std::runtime_error(out.string() + ": cannot create output folder: " + ec.message());
  struct RemoveOnFailure {
    const fs::path& dir;
    bool keep = false;
    ~RemoveOnFailure() {
      std::error_code ignored;
      if (!keep) fs::remove_all(dir, ignored);
    }
  } cleanup{scratch};

  Controls controls = Controls::fromScene(model.scene);
  controls.lod_mode = mode;
  State state = sim::makeState(model, controls);
  sim::Stepper stepper;
  HairCurves curves;
  const double dt = 1.0 / model.scene.physics.fps;
  nlohmann::json frames_json = nlohmann::json::array();
  Progress progress("simulate", frames);
  double dyn_total = 0.0;
  for (int f = 1; f <= frames; ++f) {
    sim::step(model, state, controls, dt, stepper);
    sim::strandCurves(model, state, curves, /*attributes=*/false, &stepper);
    io::writeHairFile((scratch / fmt::format("frame_{:04d}.hair", f)).string(), curves);
    frames_json.push_back(frameStats(f, state.stats));
    dyn_total += state.stats.dyn_ms;
    progress.update(f);
  }
  fs::remove_all(cache, ec);
  if (ec)
    throw std::runtime_error(cache.string() + ": cannot replace the old cache: " + ec.message());
  fs::rename(scratch, cache, ec);
  if (ec)
    throw std::runtime_error(cache.string() +
                             ": cannot move the new cache into place: " + ec.message());
  cleanup.keep = true;
  progress.finish();
  nlohmann::json stats = runStats(model, lod_name);
  stats["frames"] = std::move(frames_json);
  io::writeFileAtomic((out / "stats.json").string(), stats.dump(1));
  fmt::print(
      "simulated {} frames of '{}' ({} strands, {} clusters, {} strips): "
      "dynamics {:.2f} ms/frame; wrote {}\n",
      frames, model.scene.name, model.strandCount(), model.clusterCount(), model.stripCount(),
      dyn_total / frames, out.string());
}

}  // namespace

void addSimulateCommand(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate",
                                     "Simulate a scene; write OUT/cache/frame_NNNN.hair (every "
                                     "strand's curve) and OUT/stats.json");
  cmd->add_option("scene", o->scene, "scene JSON file (default: the built-in benchmark head)");
  cmd->add_option("--frames,-n", o->frames,
                  "frames to simulate (default: the scene's simulation.frames)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--out,-o", o->out, "output folder")->capture_default_str();
  cmd->add_option("--lod", o->lod,
                  "level of detail: strands|clusters|strips|auto (default: the scene's)")
      ->check(CLI::IsMember({"strands", "clusters", "strips", "auto"}));
  cmd->add_option("--threads,-t", o->threads, "worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->callback([o] { runSimulate(*o); });
}

}  // namespace hairlod::app
