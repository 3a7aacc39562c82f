#include "style/scalp.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "style/sample_elimination.h"

namespace hairlod::style {
namespace {

// the parting point's azimuth basis: e1 toward the back over the crown, e2 sideways
void partBasis(const Head& head, Vec3& P, Vec3& e1, Vec3& e2) {
  P = head.part_direction.normalized();
  e1 = (Vec3::UnitY() - P * P.y()).normalized();
  if (e1.z() > 0) e1 = -e1;  // toward the back
  e2 = P.cross(e1);
}

Vec3 normalisedDirection(const Head& head, const Vec3& p) {
  const Vec3 q = (p - head.ellipsoid_center).cwiseQuotient(head.ellipsoid_radii);
  const float len = q.norm();
  return len > 0 ? Vec3(q / len) : Vec3::UnitY();
}

}  // namespace

void scalpCoordinates(const Head& head, const Vec3& p, float& s, float& azimuth) {
  Vec3 P, e1, e2;
  partBasis(head, P, e1, e2);
  const Vec3 q = normalisedDirection(head, p);
  s = std::acos(std::clamp(q.dot(P), -1.0f, 1.0f));
  azimuth = std::atan2(q.dot(e2), q.dot(e1));
}

float hairlineAngle(const HeadDesc& d, float azimuth) {
  // h(α) = a + b cos α + c cos 2α through back (α = 0), side (±π/2) and front (±π)
  const double back = degToRad(d.hairline_back_deg), side = degToRad(d.hairline_side_deg),
               front = degToRad(d.hairline_front_deg);
  const double b = 0.5 * (back - front);
  const double a = 0.5 * (0.5 * (back + front) + side);
  const double c = 0.5 * (0.5 * (back + front) - side);
  return static_cast<float>(a + b * std::cos(azimuth) + c * std::cos(2.0 * azimuth));
}

bool onScalp(const Head& head, const HeadDesc& desc, const Vec3& p) {
  float s, az;
  scalpCoordinates(head, p, s, az);
  return s <= hairlineAngle(desc, az);
}

Vec3 combDirection(const Head& head, const Vec3& p, const Vec3& n) {
  Vec3 P, e1, e2;
  partBasis(head, P, e1, e2);
  const Vec3 q = normalisedDirection(head, p);
  // direction of increasing s on the unit sphere, mapped back through the radii
  Vec3 away = q * q.dot(P) - P;
  if (away.squaredNorm() < 1e-8f) away = e1;
  away = away.cwiseProduct(head.ellipsoid_radii);
  Vec3 t = away - n * away.dot(n);
  if (t.squaredNorm() < 1e-12f) t = e1 - n * e1.dot(n);
  return t.normalized();
}

std::vector<ScalpPoint> sampleRoots(const Head& head, const HeadDesc& desc, int count,
                                    std::uint32_t seed) {
  const TriangleMesh& m = head.mesh;
  // scalp triangles and their cumulative areas
  std::vector<int> tris;
  std::vector<double> cdf;
  double area = 0.0;
  for (int t = 0; t < m.triangleCount(); ++t) {
    const auto& tri = m.triangles[t];
    const Vec3 &a = m.positions[tri[0]], &b = m.positions[tri[1]], &c = m.positions[tri[2]];
    if (!onScalp(head, desc, (a + b + c) / 3.0f)) continue;
    const double ar = 0.5 * (b - a).cross(c - a).norm();
    if (!(ar > 0)) continue;
    area += ar;
    tris.push_back(t);
    cdf.push_back(area);
  }
  if (tris.empty() || count <= 0) throw std::runtime_error("the head mesh has no scalp");

  // candidates: about 5 per root, uniform by area
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int want = 5 * count;
  std::vector<ScalpPoint> cand;
  std::vector<Vec3> cpos;
  cand.reserve(static_cast<std::size_t>(want));
  cpos.reserve(static_cast<std::size_t>(want));
  for (int tries = 0; static_cast<int>(cand.size()) < want && tries < 20 * want; ++tries) {
    const double r = u01(rng) * area;
    const int k = static_cast<int>(std::lower_bound(cdf.begin(), cdf.end(), r) - cdf.begin());
    const auto& tri = m.triangles[tris[std::min<std::size_t>(k, tris.size() - 1)]];
    double s1 = std::sqrt(u01(rng)), s2 = u01(rng);
    const float wa = static_cast<float>(1 - s1), wb = static_cast<float>(s1 * (1 - s2)),
                wc = static_cast<float>(s1 * s2);
    ScalpPoint sp;
    sp.position = wa * m.positions[tri[0]] + wb * m.positions[tri[1]] + wc * m.positions[tri[2]];
    if (!onScalp(head, desc, sp.position)) continue;
    Vec3 n = wa * m.normals[tri[0]] + wb * m.normals[tri[1]] + wc * m.normals[tri[2]];
    sp.normal = n.squaredNorm() > 0 ? Vec3(n.normalized()) : Vec3::UnitY();
    sp.tangent = combDirection(head, sp.position, sp.normal);
    scalpCoordinates(head, sp.position, sp.s, sp.azimuth);
    cand.push_back(sp);
    cpos.push_back(sp.position);
  }
  if (static_cast<int>(cand.size()) < count)
    throw std::runtime_error("the scalp is too small for the number of strands");
  const std::vector<int> keep = eliminateSamples(cpos, count, area);
  std::vector<ScalpPoint> roots;
  roots.reserve(keep.size());
  for (int i : keep) roots.push_back(cand[i]);
  return roots;
}

}  // namespace hairlod::style
