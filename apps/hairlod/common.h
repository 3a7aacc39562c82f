#pragma once
// What every hairlod command shares: loading a scene into a Model, progress output.

#include <chrono>
#include <string>

#include "core/model.h"
#include "core/scene.h"

namespace hairlod::app {

/// Reads the scene file (or the built-in default scene when path is empty), the OBJ head
/// and .hair rest shape it names, and builds the model. Throws InputError on bad input.
Model loadModel(const std::string& scene_path);
SceneDesc loadScene(const std::string& scene_path);
/// The model of an already loaded (and possibly changed) scene: its OBJ head and .hair.
Model loadModel(const SceneDesc& scene);

/// What the sections of a model built from a .hair file keep of its curves (Section::
/// file_points, node_count, arc_kept over the sections): for `info` and the load's note.
struct RestCurvesKept {
  int fewest_nodes = kMaxNodes, most_nodes = 0;
  int fewest_points = 1 << 30, most_points = 0;
  float least_arc = 1.0f, mean_arc = 1.0f;
};
RestCurvesKept restCurvesKept(const Model& model);

/// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class Progress {
 public:
  Progress(std::string label, int total);
  void update(int done);
  void finish();

 private:
  std::string label_;
  int total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace hairlod::app
