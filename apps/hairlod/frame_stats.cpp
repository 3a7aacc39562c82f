#include "frame_stats.h"

namespace hairlod::app {

nlohmann::json frameStats(int frame, const StepStats& s) {
  return {
      {"frame", frame},
      {"dyn_ms", s.dyn_ms},
      {"collide_ms", s.collide_ms},
      {"lod_ms", s.lod_ms},
      {"measure_ms", s.measure_ms},
      {"sections_at",
       {{"strip", s.sections_at[0]}, {"cluster", s.sections_at[1]}, {"strand", s.sections_at[2]}}},
      {"hidden_sections", s.hidden_sections},
      {"transitions", s.transitions},
      {"max_transition_jump_mm", s.max_transition_jump_mm},
      {"active_skeletons", s.active_skeletons},
      {"substeps", s.substeps},
      {"resets", s.resets},
      {"refined_substeps", s.refined_substeps},
      {"max_penetration_mm", s.max_penetration_mm},
      {"max_penetration_before_response_mm", s.max_penetration_before_response_mm},
      {"hair_volumes", s.hair_volumes},
      {"hair_contacts", s.hair_contacts},
      {"hair_pushes", s.hair_pushes},
      {"hair_max_push_mm", s.hair_max_push_mm},
      {"hair_pushes_capped", s.hair_pushes_capped},
      {"hair_pushes_large", s.hair_pushes_large},
      {"hair_overlap_mm", s.hair_overlap_mm},
      {"head_contacts", s.head_contacts},
      {"hair_pairs_tested", s.hair_pairs_tested},
      {"max_length_error", s.max_length_error},
      {"max_length_correction_mm", s.max_length_correction_mm}};
}

nlohmann::json runStats(const Model& model, const std::string& lod_name) {
  return {{"scene", model.scene.name},
          {"strands", model.strandCount()},
          {"clusters", model.clusterCount()},
          {"strips", model.stripCount()},
          {"rendered_strands", model.renderedStrandCount()},
          {"lod", lod_name},
          {"fps", model.scene.physics.fps},
          {"substeps", model.scene.physics.substeps}};
}

}  // namespace hairlod::app
