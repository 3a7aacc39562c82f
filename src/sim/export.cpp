#include "sim/export.h"

namespace hairlod::sim {

void strandCurves(const Model& model, const State& state, HairCurves& out, bool attributes) {
  const SkeletonPool& pool = model.pool(Level::Strand);
  const NodeState& ns = state.level(Level::Strand);
  const std::size_t np = static_cast<std::size_t>(pool.node_total);
  out.point_offset.assign(pool.node_offset.begin(), pool.node_offset.end());
  out.points.resize(np);
  out.thickness.resize(attributes ? np : 0);
  out.colors.resize(attributes ? np : 0);
  out.transparency.clear();
  const Vec3 base(model.scene.hair.color[0], model.scene.hair.color[1], model.scene.hair.color[2]);
  for (int s = 0; s < pool.skeleton_count; ++s) {
    const Vec3 c = (base * model.strand_color_jitter[s]).cwiseMin(1.0f);
    for (int i = pool.node_offset[s]; i < pool.node_offset[s + 1]; ++i) {
      out.points[i] = ns.position(i);
      if (!attributes) continue;
      out.thickness[i] = 2.0f * pool.radius[i];
      out.colors[i] = c;
    }
  }
  out.default_thickness = 2.0f * model.scene.hair.strand_radius;
  out.default_color = base;
  out.info = "hairlod " + model.scene.name;
}

}  // namespace hairlod::sim
