#pragma once
// HairCurves: a set of polylines, the in-memory form of a .hair file (Cem Yuksel's format).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.h"

namespace hairlod {

struct HairCurves {
  std::vector<std::uint32_t> point_offset;  // (ncurve+1) first point of each curve; back() = npoint
  std::vector<Vec3> points;                 // (npoint) positions, metres
  std::vector<float> thickness;             // (npoint) or empty: per-point thickness
  std::vector<float> transparency;          // (npoint) or empty
  std::vector<Vec3> colors;                 // (npoint) or empty, linear RGB in [0,1]
  float default_thickness = 1.0f;
  float default_transparency = 0.0f;
  Vec3 default_color{1.0f, 1.0f, 1.0f};
  std::string info;  // at most 88 bytes are stored in a file

  int curveCount() const {
    return point_offset.empty() ? 0 : static_cast<int>(point_offset.size()) - 1;
  }
  int pointCount() const { return static_cast<int>(points.size()); }
  int curvePointCount(int c) const {
    return static_cast<int>(point_offset[c + 1] - point_offset[c]);
  }
  /// Appends one curve of the given points.
  void addCurve(const Vec3* p, int count);
};

}  // namespace hairlod
