#include "common.h"

#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

#include "io/hair_file.h"
#include "io/obj_file.h"
#include "io/scene_json.h"
#include "style/head.h"
#include "style/model_builder.h"

namespace hairlod::app {

SceneDesc loadScene(const std::string& path) {
  if (path.empty()) return SceneDesc{};
  return io::readScene(path);
}

Model loadModel(const std::string& path) {
  return loadModel(loadScene(path));
}

Model loadModel(const SceneDesc& scene) {
  TriangleMesh head;
  const bool has_head = !scene.head.mesh.empty();
  if (has_head) {
    head = io::readObjMesh(scene.head.mesh);
    for (Vec3& p : head.positions) p = p * scene.head.scale + scene.head.offset;
    head.computeNormals();
  }
  // the body: an OBJ like the head's (the built-in "shoulders" is made by the builder)
  TriangleMesh body;
  const bool has_body = !scene.body.mesh.empty() && scene.body.mesh != style::kBuiltInShoulders;
  if (has_body) {
    body = io::readObjMesh(scene.body.mesh);
    for (Vec3& p : body.positions) p = p * scene.body.scale + scene.body.offset;
    body.computeNormals();
  }
  HairCurves rest;
  const bool has_rest = !scene.hair.file.empty();
  if (has_rest) rest = io::readHairFile(scene.hair.file);
  Model model = style::buildModel(scene, has_head ? &head : nullptr, has_rest ? &rest : nullptr,
                                  has_body ? &body : nullptr);
  if (has_rest) {
    // say what the resampling onto the skeletons kept, where it lost detail
    const RestCurvesKept k = restCurvesKept(model);
    if (k.least_arc < 0.99f)
      fmt::print(stderr,
                 "hairlod: note: {}: curves of up to {} points resampled onto {} or more nodes "
                 "a skeleton keep {:.1f} % of their arc length at least (hairlod info lists "
                 "each section)\n",
                 scene.hair.file, k.most_points, k.fewest_nodes, 100.0f * k.least_arc);
  }
  return model;
}

RestCurvesKept restCurvesKept(const Model& model) {
  RestCurvesKept k;
  double sum = 0;
  for (const Section& s : model.sections) {
    k.fewest_nodes = std::min(k.fewest_nodes, s.node_count);
    k.most_nodes = std::max(k.most_nodes, s.node_count);
    k.fewest_points = std::min(k.fewest_points, s.file_points);
    k.most_points = std::max(k.most_points, s.file_points);
    k.least_arc = std::min(k.least_arc, s.arc_kept);
    sum += s.arc_kept;
  }
  if (!model.sections.empty()) k.mean_arc = static_cast<float>(sum / model.sections.size());
  return k;
}

Progress::Progress(std::string label, int total)
    : label_(std::move(label)),
      total_(total),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::update(int done) {
  if (!tty_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const double secs = std::chrono::duration<double>(now - start_).count();
  const double fps = secs > 0 ? done / secs : 0.0;
  constexpr int kWidth = 30;
  const int filled = total_ > 0 ? kWidth * done / total_ : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %d/%d  %.1f frames/s ", label_.c_str(), bar.c_str(), done, total_,
               fps);
  std::fflush(stderr);
}

void Progress::finish() {
  if (!tty_) return;
  update(total_);
  std::fprintf(stderr, "\n");
}

}  // namespace hairlod::app
