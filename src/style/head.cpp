#include "style/head.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hairlod::style {

TriangleMesh proceduralHead(int rings) {
  TriangleMesh m;
  const int seg = 2 * rings;
  // cranium: latitude-longitude ellipsoid
  for (int i = 0; i <= rings; ++i) {
    const double lat = kPi * (0.5 - static_cast<double>(i) / rings);  // +π/2 top .. -π/2
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      const Vec3d dir(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
      m.positions.push_back(dir.cast<float>().cwiseProduct(kCraniumRadii));
    }
  }
  auto at = [seg](int i, int j) { return i * seg + (j % seg); };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) m.triangles.emplace_back(a, b, d);
      if (i < rings - 1) m.triangles.emplace_back(d, b, c);
    }
  // neck: an open cylinder from inside the cranium down to the shoulders
  const int base = m.vertexCount();
  constexpr float kNeckRadius = 0.052f, kNeckTop = -0.045f, kNeckBottom = -0.22f, kNeckZ = -0.012f;
  constexpr int kNeckRows = 6;
  for (int i = 0; i <= kNeckRows; ++i) {
    const float y = kNeckTop + (kNeckBottom - kNeckTop) * static_cast<float>(i) / kNeckRows;
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      m.positions.emplace_back(kNeckRadius * static_cast<float>(std::sin(lon)), y,
                               kNeckZ + kNeckRadius * static_cast<float>(std::cos(lon)));
    }
  }
  for (int i = 0; i < kNeckRows; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = base + i * seg + j, b = base + (i + 1) * seg + j;
      const int c = base + (i + 1) * seg + (j + 1) % seg, d = base + i * seg + (j + 1) % seg;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(d, b, c);
    }
  m.computeNormals();
  return m;
}

void fitInnerEllipsoid(const TriangleMesh& mesh, Vec3& center, Vec3& radii) {
  Vec3 lo, hi;
  mesh.bounds(lo, hi);
  const float cut = lo.y() + 0.4f * (hi.y() - lo.y());
  Vec3 clo = Vec3::Constant(std::numeric_limits<float>::max()), chi = -clo;
  for (const Vec3& p : mesh.positions)
    if (p.y() >= cut) {
      clo = clo.cwiseMin(p);
      chi = chi.cwiseMax(p);
    }
  center = 0.5f * (clo + chi);
  radii = 0.5f * (chi - clo);
  // the cranium's vertical radius: from the top down to the centre of its width
  radii.y() = std::max(radii.y(), 0.5f * (radii.x() + radii.z()));
  center.y() = chi.y() - radii.y();
  // shrink until every vertex of the upper half (the cranium's outer surface; a neck or
  // jaw reaching up inside the head stays below the centre) is on or outside it
  float s = 1.0f;
  for (const Vec3& p : mesh.positions)
    if (p.y() >= center.y()) s = std::min(s, (p - center).cwiseQuotient(radii).norm());
  radii *= 0.99f * s;
}

Head buildHead(const HeadDesc& desc, const TriangleMesh* obj) {
  Head head;
  if (obj) {
    head.mesh = *obj;
    if (head.mesh.normals.size() != head.mesh.positions.size()) head.mesh.computeNormals();
    fitInnerEllipsoid(head.mesh, head.ellipsoid_center, head.ellipsoid_radii);
  } else {
    head.mesh = proceduralHead();
    head.ellipsoid_center = Vec3::Zero();
    // the facets of the lat-long mesh dip up to 0.25 % inside the true ellipsoid
    head.ellipsoid_radii = kCraniumRadii * 0.995f;
  }
  if (desc.has_ellipsoid) {
    head.ellipsoid_center = desc.ellipsoid_center;
    head.ellipsoid_radii = desc.ellipsoid_radii;
  }
  const double e = degToRad(desc.part_elevation_deg);
  head.part_direction =
      Vec3(0.0f, static_cast<float>(std::sin(e)), static_cast<float>(std::cos(e)));
  return head;
}

}  // namespace hairlod::style
