#include "style/head.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hairlod::style {

TriangleMesh proceduralHead(int rings) {
  rings = std::max(rings, 4);
  TriangleMesh m;
  const int seg = 2 * rings;
  const int last = craniumLastRow(rings);
  // cranium: the latitude-longitude ellipsoid from the top pole (one vertex) down to row
  // `last`; vertex j of row i at i·seg + j in the lat-long grid, here 1 + (i − 1)·seg + j
  auto craniumPoint = [&](int i, int j) {
    const double lat = kPi * (0.5 - static_cast<double>(i) / rings);  // +π/2 top .. -π/2
    const double lon = 2.0 * kPi * j / seg;
    const Vec3d dir(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
    return Vec3(dir.cast<float>().cwiseProduct(kCraniumRadii));
  };
  m.positions.push_back(craniumPoint(0, 0));
  for (int i = 1; i <= last; ++i)
    for (int j = 0; j < seg; ++j) m.positions.push_back(craniumPoint(i, j));
  auto at = [seg](int i, int j) { return i == 0 ? 0 : 1 + (i - 1) * seg + (j % seg); };
  // the same triangles in the same order as the full lat-long ellipsoid's rows (the scalp's
  // roots are sampled from them, in this order)
  for (int i = 0; i < last; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(d, b, c);
    }
  // neck: a tube whose top ring lies a little below and inside the last cranium row, down to
  // the shoulders, with the same longitudes
  const int neck = m.vertexCount();
  constexpr float kNeckRadius = 0.052f, kNeckBottom = -0.22f, kNeckZ = -0.012f;
  constexpr float kCollarDrop = 0.012f;  // m, from the last cranium row down to the neck's top
  constexpr int kNeckRows = 6;
  const float neck_top = craniumPoint(last, 0).y() - kCollarDrop;
  for (int i = 0; i <= kNeckRows; ++i) {
    // the tube ends a radius above the bottom, where the round cap takes over
    const float tube_end = kNeckBottom + kNeckRadius;
    const float y = neck_top + (tube_end - neck_top) * static_cast<float>(i) / kNeckRows;
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      m.positions.emplace_back(kNeckRadius * static_cast<float>(std::sin(lon)), y,
                               kNeckZ + kNeckRadius * static_cast<float>(std::cos(lon)));
    }
  }
  auto neckAt = [neck, seg](int i, int j) { return neck + i * seg + (j % seg); };
  // collar: the band from the last cranium row in and down to the neck's top ring
  for (int j = 0; j < seg; ++j) {
    const int a = at(last, j), b = neckAt(0, j), c = neckAt(0, j + 1), d = at(last, j + 1);
    m.triangles.emplace_back(a, b, d);
    m.triangles.emplace_back(d, b, c);
  }
  for (int i = 0; i < kNeckRows; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = neckAt(i, j), b = neckAt(i + 1, j), c = neckAt(i + 1, j + 1),
                d = neckAt(i, j + 1);
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(d, b, c);
    }
  // cap: a hemisphere closing the neck's bottom (round, not a flat end: hair swinging under
  // the neck meets a convex surface there, with no edge to catch on)
  constexpr int kCapRows = 6;
  for (int k = 1; k < kCapRows; ++k) {
    const double theta = 0.5 * kPi * k / kCapRows;
    const float r = kNeckRadius * static_cast<float>(std::cos(theta));
    const float y = kNeckBottom + kNeckRadius * (1.0f - static_cast<float>(std::sin(theta)));
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      m.positions.emplace_back(r * static_cast<float>(std::sin(lon)), y,
                               kNeckZ + r * static_cast<float>(std::cos(lon)));
    }
  }
  for (int k = kNeckRows; k < kNeckRows + kCapRows - 1; ++k)
    for (int j = 0; j < seg; ++j) {
      const int a = neckAt(k, j), b = neckAt(k + 1, j), c = neckAt(k + 1, j + 1),
                d = neckAt(k, j + 1);
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(d, b, c);
    }
  const int pole = m.vertexCount();
  m.positions.emplace_back(0.0f, kNeckBottom, kNeckZ);
  for (int j = 0; j < seg; ++j)
    m.triangles.emplace_back(neckAt(kNeckRows + kCapRows - 1, j), pole,
                             neckAt(kNeckRows + kCapRows - 1, j + 1));
  m.computeNormals();
  return m;
}

TriangleMesh proceduralShoulders() {
  // a superquadric (Barr 1981) x = a·C(η)^ε1·S(ω)^ε2, y = b·S(η)^ε1, z = c·C(η)^ε1·C(ω)^ε2
  // with C, S the signed powers of cos and sin: ε1 < 1 flattens the top and bottom into a slab,
  // ε2 < 1 squares the cross-section a little. Both exponents ≤ 1 keep it convex.
  constexpr int kRings = 20, kSegments = 40;
  constexpr double kHalfWidth = 0.20, kHalfHeight = 0.095, kHalfDepth = 0.11;
  constexpr double kCentreY = -0.305, kCentreZ = -0.02;  // top at y = −0.21, over the neck's end
  constexpr double kEps1 = 0.35, kEps2 = 0.75;
  const auto power = [](double x, double e) { return std::copysign(std::pow(std::abs(x), e), x); };
  TriangleMesh m;
  // vertices: top pole, rows 1 .. kRings − 1 of kSegments, bottom pole
  m.positions.emplace_back(0.0f, static_cast<float>(kCentreY + kHalfHeight),
                           static_cast<float>(kCentreZ));
  for (int i = 1; i < kRings; ++i) {
    const double eta = kPi * (0.5 - static_cast<double>(i) / kRings);
    for (int j = 0; j < kSegments; ++j) {
      const double omega = 2.0 * kPi * j / kSegments;
      const double ce = power(std::cos(eta), kEps1);
      m.positions.emplace_back(
          static_cast<float>(kHalfWidth * ce * power(std::sin(omega), kEps2)),
          static_cast<float>(kCentreY + kHalfHeight * power(std::sin(eta), kEps1)),
          static_cast<float>(kCentreZ + kHalfDepth * ce * power(std::cos(omega), kEps2)));
    }
  }
  const int bottom = m.vertexCount();
  m.positions.emplace_back(0.0f, static_cast<float>(kCentreY - kHalfHeight),
                           static_cast<float>(kCentreZ));
  // the lat-long pattern of the head, counter-clockwise outside
  auto at = [bottom](int i, int j) {
    if (i == 0) return 0;
    if (i == kRings) return bottom;
    return 1 + (i - 1) * kSegments + (j % kSegments);
  };
  for (int i = 0; i < kRings; ++i)
    for (int j = 0; j < kSegments; ++j) {
      const int a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) m.triangles.emplace_back(a, b, d);
      if (i < kRings - 1) m.triangles.emplace_back(d, b, c);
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

Head buildHead(const HeadDesc& desc, const TriangleMesh* obj, const BodyDesc& body,
               const TriangleMesh* body_obj) {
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

  // the body: an OBJ (scaled and offset by the caller) or the built-in shoulders, scaled and
  // offset here
  if (body_obj) {
    head.body = *body_obj;
  } else if (body.mesh == kBuiltInShoulders) {
    head.body = proceduralShoulders();
    for (Vec3& p : head.body.positions) p = p * body.scale + body.offset;
  }
  if (!head.body.positions.empty() && head.body.normals.size() != head.body.positions.size())
    head.body.computeNormals();
  return head;
}

TriangleMesh sphereMesh(const Vec3& c, float r, int rings) {
  TriangleMesh m;
  rings = std::max(rings, 2);
  const int seg = 2 * rings;
  for (int i = 0; i <= rings; ++i) {
    const double lat = kPi * (0.5 - static_cast<double>(i) / rings);
    for (int j = 0; j < seg; ++j) {
      const double lon = 2.0 * kPi * j / seg;
      const Vec3d d(std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon));
      m.positions.push_back(c + r * d.cast<float>());
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      const int a = i * seg + j, b = (i + 1) * seg + j, cc = (i + 1) * seg + (j + 1) % seg,
                d = i * seg + (j + 1) % seg;
      if (i > 0) m.triangles.emplace_back(a, b, d);
      if (i < rings - 1) m.triangles.emplace_back(d, b, cc);
    }
  return m;
}

}  // namespace hairlod::style
