#pragma once
// TriangleMesh: an indexed triangle mesh in metres (head, body).

#include <vector>

#include "core/types.h"

namespace hairlod {

struct TriangleMesh {
  std::vector<Vec3> positions;             // (nvert)
  std::vector<Vec3> normals;               // (nvert) unit vertex normals, may be empty
  std::vector<Eigen::Vector3i> triangles;  // (ntri) vertex indices, counter-clockwise outside

  int vertexCount() const { return static_cast<int>(positions.size()); }
  int triangleCount() const { return static_cast<int>(triangles.size()); }
  /// Area-weighted vertex normals from the triangles (overwrites normals).
  void computeNormals();
  /// Axis-aligned bounds; returns false for an empty mesh.
  bool bounds(Vec3& lo, Vec3& hi) const;
};

}  // namespace hairlod
