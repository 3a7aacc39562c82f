#include "sim/export.h"

#include "lod/strands.h"

namespace hairlod::sim {

void strandCurves(const Model& model, const State& state, HairCurves& out, bool attributes,
                  Stepper* stepper) {
  const SkeletonPool& pool = model.pool(Level::Strand);
  if (stepper != nullptr && stepper->collision_world.builtFor(model)) {
    const lod::PlaceOutside outside =
        placedOutside(model, *stepper, stepper->head_end, stepper->params);
    lod::renderedStrandNodes(model, state, out.point_offset, out.points, stepper->placed_nodes,
                             &outside);
  } else {
    lod::renderedStrandNodes(model, state, out.point_offset, out.points);
  }
  const std::size_t np = out.points.size();
  out.thickness.resize(attributes ? np : 0);
  out.colors.resize(attributes ? np : 0);
  out.transparency.clear();
  const Vec3 base(model.scene.hair.color[0], model.scene.hair.color[1], model.scene.hair.color[2]);
  if (attributes) {
    const int h = model.hybrid;
    for (int r = 0; r < model.renderedStrandCount(); ++r) {
      const float jitter = model.hybrid_color_jitter.empty() ? model.strand_color_jitter[r / h]
                                                             : model.hybrid_color_jitter[r];
      const Vec3 c = (base * jitter).cwiseMin(1.0f);
      const int o = pool.node_offset[r / h];
      for (std::uint32_t i = out.point_offset[r]; i < out.point_offset[r + 1]; ++i) {
        out.thickness[i] = 2.0f * pool.radius[o + static_cast<int>(i - out.point_offset[r])];
        out.colors[i] = c;
      }
    }
  }
  out.default_thickness = 2.0f * model.scene.hair.strand_radius;
  out.default_color = base;
  out.info = "hairlod " + model.scene.name;
}

}  // namespace hairlod::sim
