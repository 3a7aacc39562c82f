#include <algorithm>
#include <atomic>
#include <iterator>

#include "core/hair_curves.h"
#include "core/mesh.h"
#include "core/model.h"
#include "core/scene.h"
#include "core/state.h"
#include "core/types.h"

namespace hairlod {

const char* levelName(Level l) {
  switch (l) {
    case Level::Strip:
      return "strip";
    case Level::Cluster:
      return "cluster";
    case Level::Strand:
      return "strand";
  }
  return "?";
}

const char* styleKindName(StyleKind k) {
  switch (k) {
    case StyleKind::Straight:
      return "straight";
    case StyleKind::Wavy:
      return "wavy";
    case StyleKind::Curly:
      return "curly";
  }
  return "?";
}

const char* motionKindName(MotionKind k) {
  switch (k) {
    case MotionKind::Still:
      return "still";
    case MotionKind::Nod:
      return "nod";
    case MotionKind::Shake:
      return "shake";
    case MotionKind::Keyframes:
      return "keyframes";
  }
  return "?";
}

void TriangleMesh::computeNormals() {
  normals.assign(positions.size(), Vec3::Zero());
  for (const auto& t : triangles) {
    const Vec3 n = (positions[t[1]] - positions[t[0]]).cross(positions[t[2]] - positions[t[0]]);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;  // area weighted
  }
  for (auto& n : normals) {
    const float len = n.norm();
    n = len > 0 ? Vec3(n / len) : Vec3(0, 1, 0);
  }
}

bool TriangleMesh::bounds(Vec3& lo, Vec3& hi) const {
  if (positions.empty()) return false;
  lo = hi = positions[0];
  for (const auto& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return true;
}

void HairCurves::addCurve(const Vec3* p, int count) {
  if (point_offset.empty()) point_offset.push_back(0);
  points.insert(points.end(), p, p + count);
  point_offset.push_back(static_cast<std::uint32_t>(points.size()));
}

std::size_t NodeState::bytes() const {
  std::size_t b = 0;
  for (const auto* a :
       {&px, &py, &pz, &vx, &vy, &vz, &cnx, &cny, &cnz, &cpx, &cpy, &cpz, &cw, &ax, &ay, &az})
    b += a->size() * sizeof(float);
  return b;
}

void NodeState::resize(int n, bool contacts) {
  for (auto* a : {&px, &py, &pz, &vx, &vy, &vz}) a->assign(static_cast<std::size_t>(n), 0.0f);
  for (auto* a : {&cnx, &cny, &cnz, &cpx, &cpy, &cpz, &cw, &ax, &ay, &az})
    a->assign(contacts ? static_cast<std::size_t>(n) : 0, 0.0f);
}

std::uint64_t newModelId() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

std::size_t Model::memoryBytes() const {
  std::size_t b = head.mesh.positions.size() * sizeof(Vec3) * 2 +
                  head.mesh.triangles.size() * sizeof(Eigen::Vector3i);
  for (const auto& p : pools) {
    b += (p.node_offset.size() + p.section.size() + p.parent.size() + p.block_skeleton.size() +
          p.block_lanes.size()) *
         sizeof(int);
    b += (p.root_position.size() + p.root_normal.size() + p.root_tangent.size() +
          p.rest_direction.size() + p.rest_target.size() + p.rest_position.size() +
          p.parent_offset.size() + p.child_mean_offset.size() + p.half_width.size()) *
         sizeof(Vec3);
    b += p.child_begin.size() * sizeof(int);
    b += (p.segment_length.size() + p.radius.size() + p.node_mass.size()) * sizeof(float);
  }
  b += sections.size() * sizeof(Section) + strand_color_jitter.size() * sizeof(float);
  b += hybrid_offset.size() * sizeof(Vec2) + hybrid_color_jitter.size() * sizeof(float);
  return b;
}

}  // namespace hairlod

namespace hairlod {

std::vector<CameraKeyDesc> CameraDesc::defaultCameraPath() {
  // from the target [0, -0.1, 0], up and behind the head on its +x side (the face looks
  // along +z), along (0.45, 0.15, -0.8) normalised at 0.5, 1.2, 3 and 10 m; the positions
  // are written rounded to the millimetre so that the scene file states them exactly
  const Vec3 target(0.0f, -0.10f, 0.0f);
  const CameraKeyDesc keys[] = {
      {0.0f, Vec3(0.242f, -0.019f, -0.430f), target, 40.0f},
      {2.5f, Vec3(0.581f, 0.094f, -1.032f), target, 40.0f},
      {5.0f, Vec3(1.452f, 0.384f, -2.580f), target, 40.0f},
      {8.0f, Vec3(4.838f, 1.513f, -8.602f), target, 40.0f},
  };
  return {std::begin(keys), std::end(keys)};
}

}  // namespace hairlod
