#pragma once
// 1D subdivision curves for strands (paper §3.6), as precomputed stencil tables.
//
// Scheme: the interpolating four-point scheme of Dyn, Levin and Gregory (1987). Each level
// keeps every point and inserts one between p_i and p_{i+1}:
//   (−p_{i−1} + 9 p_i + 9 p_{i+1} − p_{i+2}) / 16,
// with the missing neighbour at an end reflected (p_{−1} = 2 p_0 − p_1), so the ends
// are interpolated too. Interpolating rather than approximating (cubic B-spline) because
// the curve then passes through the simulated nodes, which are also the collision
// geometry: what is drawn is where the hair collides. The scheme reproduces cubic
// polynomials, is C¹ in the limit, and stays close to its control polygon.
//
// A table is a linear map from the n skeleton nodes to the (n−1)·2^levels + 1 points of
// the subdivided curve, built once per (n, levels) and applied to every strand with
// that node count each frame (OpenSubdiv's Far stencil tables, in 1D).

#include <vector>

#include "core/types.h"

namespace hairlod::geom {

struct CurveStencils {
  int control_points = 0;  // n
  int levels = 0;
  std::vector<int> offset;    // (npoints+1) first entry of each output point
  std::vector<int> source;    // (nentries) control point index
  std::vector<float> weight;  // (nentries)

  int pointCount() const { return static_cast<int>(offset.size()) - 1; }
};

/// Number of points after `levels` levels of subdivision of n control points.
inline int subdividedPointCount(int n, int levels) {
  return (n - 1) * (1 << levels) + 1;
}

/// The stencil table of the four-point scheme for n ≥ 2 control points and 0 ≤ levels ≤ 8.
/// Throws std::invalid_argument otherwise.
CurveStencils buildCurveStencils(int n, int levels);

/// out[k] = Σ weight · in[source] over point k's stencil. `out` holds pointCount() points.
void applyStencils(const CurveStencils& table, const Vec3* in, Vec3* out);

/// The same points as the stencil table, computed level by level (four taps per new point,
/// a quarter of the table's arithmetic at three levels): the per-frame form for strands.
/// in_* hold n ≥ 2 points, out_* subdividedPointCount(n, levels) points (0 ≤ levels ≤ 4,
/// n ≤ 64); they must not overlap. Allocates nothing.
void subdivideCurve(const float* in_x, const float* in_y, const float* in_z, int n, int levels,
                    float* out_x, float* out_y, float* out_z);

/// One level of the four-point scheme applied directly (the slow reference the tables
/// are tested against). Returns 2n − 1 points.
std::vector<Vec3> subdivideOnce(const std::vector<Vec3>& points);

}  // namespace hairlod::geom
