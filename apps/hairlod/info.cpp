// hairlod info: what a scene builds: counts, nodes, memory.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <memory>

#include "collide/hair_grid.h"
#include "collide/hair_segments.h"
#include "common.h"
#include "core/controls.h"
#include "sim/dynamics.h"
#include "sim/step.h"
#include "style/sample_elimination.h"

namespace hairlod::app {
namespace {

void runInfo(const std::string& scene_path) {
  const Model model = loadModel(scene_path);
  const SceneDesc& sc = model.scene;
  fmt::print("scene        {}{}\n", sc.name,
             sc.source.empty() ? " (built-in)" : " (" + sc.source + ")");
  fmt::print(
      "head         {} ({} vertices, {} triangles); collision ellipsoid radii {:.1f} {:.1f} {:.1f} "
      "mm\n",
      sc.head.mesh.empty() ? "built-in procedural" : sc.head.mesh, model.head.mesh.vertexCount(),
      model.head.mesh.triangleCount(), model.head.ellipsoid_radii.x() * 1e3,
      model.head.ellipsoid_radii.y() * 1e3, model.head.ellipsoid_radii.z() * 1e3);
  fmt::print("hair         {} strands = {} clusters = {} strips (sections)\n", model.strandCount(),
             model.clusterCount(), model.stripCount());
  int nmin = kMaxNodes, nmax = 0, rings = 0;
  for (const Section& s : model.sections) {
    nmin = std::min(nmin, s.node_count);
    nmax = std::max(nmax, s.node_count);
    rings = std::max(rings, s.ring + 1);
  }
  fmt::print("sections     {} rows of strips; {}–{} nodes per skeleton\n", rings, nmin, nmax);
  if (!sc.hair.file.empty()) {
    // what each section keeps of its rest curves: nodes against the file's points, arc length
    const RestCurvesKept k = restCurvesKept(model);
    fmt::print(
        "rest curves  {}: sections keep {}–{} nodes of curves of {}–{} points (hair.file_nodes "
        "\"{}\"); arc length kept {:.1f} % mean, {:.1f} % at least\n",
        sc.hair.file, k.fewest_nodes, k.most_nodes, k.fewest_points, k.most_points,
        sc.hair.file_nodes == HairDesc::FileNodes::Detail ? "detail" : "style", 100.0f * k.mean_arc,
        100.0f * k.least_arc);
    for (const Section& s : model.sections)
      fmt::print("  section {:>4}: {:>2} nodes of {:>3} points, {:.1f} % of the arc\n", s.strip,
                 s.node_count, s.file_points, 100.0f * s.arc_kept);
  }
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& p = model.pools[l];
    fmt::print("  {:<8}   {:>6} skeletons {:>8} nodes {:>5} dynamics blocks\n",
               levelName(static_cast<Level>(l)), p.skeleton_count, p.node_total, p.blockCount());
  }
  // hair–hair at each level, every section there: the volume's samples, and the pairs' volumes
  // with the candidate pairs the grid tests and those touching at rest
  fmt::print(
      "hair–hair    {} (physics.hair_hair); at each level, every section there:\n",
      std::array<const char*, 3>{"pairs", "volume", "off"}[static_cast<int>(sc.physics.hair_hair)]);
  for (int l = 0; l < kLevelCount; ++l) {
    const Level lv = static_cast<Level>(l);
    const SkeletonPool& p = model.pools[l];
    long samples = 0;
    for (int s = 0; s < p.skeleton_count; ++s) {
      const Section& sec = model.sections[p.section[s]];
      const int width =
          lv == Level::Strip && !p.half_width.empty() ? sec.cluster_end - sec.cluster_begin : 1;
      samples += static_cast<long>(p.nodeCount(s)) * std::max(width, 1);
    }
    const sim::LodMode mode =
        std::array{sim::LodMode::Strips, sim::LodMode::Clusters, sim::LodMode::Strands}[l];
    const State at = sim::makeState(model, Controls::fromScene(sc), mode);
    collide::HairSegments segs;
    segs.gather(
        model, at,
        sc.physics.strand_groups ? collide::StrandVolumes::Groups : collide::StrandVolumes::Each);
    collide::HairGrid grid;
    collide::GridStats stats;
    std::vector<collide::HairContact> contacts;
    grid.findContacts(segs, 0.0f, contacts, stats);
    fmt::print(
        "  {:<8}   volume {:>7} samples; pairs {:>6} volumes, {:>8} candidate pairs, {:>7} "
        "touching at rest\n",
        levelName(lv), samples, segs.count, stats.tested, contacts.size());
  }
  std::vector<Vec3> roots = model.pool(Level::Strand).root_position;
  fmt::print("roots        blue noise, minimum spacing {:.2f} mm\n",
             style::minimumSpacing(roots) * 1e3);
  const State state = sim::makeState(model, Controls::fromScene(sc), sim::LodMode::Strands);
  std::size_t state_bytes = 0;
  for (const NodeState& n : state.nodes) state_bytes += n.bytes();
  fmt::print("memory       model {:.1f} MiB, state {:.1f} MiB\n", model.memoryBytes() / 1048576.0,
             state_bytes / 1048576.0);
  const int steps = sim::stableSubsteps(model, 1.0 / sc.physics.fps);
  fmt::print(
      "physics      {} {} sub-steps per frame at {} fps ({} asked); {} kg/m of hair; k_phi {} "
      "k_theta {} k_root {} N·m/rad²\n",
      steps, sc.physics.integrator == PhysicsDesc::Integrator::Implicit ? "implicit" : "RK4",
      sc.physics.fps, sc.physics.substeps, sc.physics.hair_linear_density, sc.physics.k_phi,
      sc.physics.k_theta, sc.physics.k_root);
  if (sc.physics.sag_free) {
    fmt::print("sag-free     rest targets solved to hang still (physics.sag_free; limit {}):\n",
               sc.physics.sag_free_limit);
    for (int li = kLevelCount - 1; li >= 0; --li) {
      const Model::SagFree& f = model.sag_free[li];
      fmt::print(
          "  {:<8}   target moved {:.3f} mean, {:.3f} at most; {} of {} joints at the limit; "
          "the head holds part of the load of {} nodes\n",
          levelName(static_cast<Level>(li)), f.mean_target_change, f.max_target_change, f.capped,
          f.joints, f.supported);
    }
  } else {
    fmt::print("sag-free     off: the styled shape is the springs' rest and sags under gravity\n");
  }
  const Controls controls = Controls::fromScene(sc);
  const State start = sim::makeState(model, controls);
  fmt::print(
      "lod          {} ({} at strands, {} at clusters, {} at strips when the camera starts); "
      "{} rendered strands ({} per skeleton)\n",
      sc.simulation.lod, start.stats.sections_at[levelIndex(Level::Strand)],
      start.stats.sections_at[levelIndex(Level::Cluster)],
      start.stats.sections_at[levelIndex(Level::Strip)], model.renderedStrandCount(), model.hybrid);
}

}  // namespace

void addInfoCommand(CLI::App& app) {
  auto scene = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("info", "Print what a scene builds: counts, nodes, memory");
  cmd->add_option("scene", *scene, "scene JSON file (default: the built-in benchmark head)");
  cmd->callback([scene] { runInfo(*scene); });
}

}  // namespace hairlod::app
