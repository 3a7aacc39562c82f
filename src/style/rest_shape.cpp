#include "style/rest_shape.h"

#include <algorithm>
#include <cmath>

namespace hairlod::style {

int nodeCountFor(const StyleDesc& style, float length, int min_nodes, int max_nodes) {
  float seg = style.smoothness;
  if (style.kind == StyleKind::Wavy) seg = std::min(seg, style.period / 2.0f);
  if (style.kind == StyleKind::Curly) seg = std::min(seg, style.period / 4.0f);
  const int n = static_cast<int>(std::lround(length / seg)) + 1;
  return std::clamp(n, std::max(3, min_nodes), std::min(max_nodes, kMaxNodes));
}

void segmentLengths(const StyleDesc& style, float length, int n, float* out) {
  const int ns = n - 1;
  double sum = 0.0;
  for (int i = 0; i < ns; ++i) {
    const double t = ns > 1 ? static_cast<double>(i) / (ns - 1) : 0.0;
    out[i] = static_cast<float>(1.0 + style.variation * t);
    sum += out[i];
  }
  for (int i = 0; i < ns; ++i) out[i] = static_cast<float>(out[i] * length / sum);
  out[ns] = 0.0f;
}

void localDirections(const Vec3* p, int n, const Vec3& normal, const Vec3& tangent, Vec3* local) {
  Vec3 u = tangent, z = normal;
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 d = (p[i + 1] - p[i]).normalized();
    const Vec3 y = z.cross(u);
    local[i] = Vec3(d.dot(u), d.dot(y), d.dot(z)).normalized();
    u = transportAxis(u, z, d);
    z = d;
  }
  local[n - 1] = Vec3::UnitZ();
}

void integrateShape(const Vec3* local, const float* seg_len, int n, const Vec3& root,
                    const Vec3& normal, const Vec3& tangent, Vec3* p) {
  Vec3 u = tangent, z = normal;
  p[0] = root;
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 y = z.cross(u);
    const Vec3 d = (u * local[i].x() + y * local[i].y() + z * local[i].z()).normalized();
    p[i + 1] = p[i] + d * seg_len[i];
    u = transportAxis(u, z, d);
    z = d;
  }
}

void styledShape(const Head& head, const PhysicsDesc& physics, const StyleDesc& style,
                 const Vec3& root, const Vec3& normal, const Vec3& tangent, int n, float length,
                 float layer, std::mt19937* rng, Vec3* local, float* seg_len, Vec3* positions) {
  const int ns = n - 1;
  segmentLengths(style, length, n, seg_len);

  // the drape: leave the scalp at the lift angle, turn down, stay outside the head
  const float lift = static_cast<float>(degToRad(style.lift_deg));
  const Vec3 down(0.0f, -1.0f, 0.0f);
  const float clearance = physics.collision_offset + 0.002f + 0.008f * std::clamp(layer, 0.0f, 1.0f);
  const Vec3 radii = head.ellipsoid_radii + Vec3::Constant(clearance);
  constexpr float kTurnRadius = 0.12f;  // m: droop 1 turns 90° in about 19 cm
  std::vector<Vec3> base(static_cast<std::size_t>(n));
  base[0] = root;
  Vec3 dir = (tangent * std::cos(lift) + normal * std::sin(lift)).normalized();
  for (int i = 0; i < ns; ++i) {
    if (i > 0 && style.droop > 0) {
      const float ang = std::acos(std::clamp(dir.dot(down), -1.0f, 1.0f));
      const float turn = std::min(ang, seg_len[i] * style.droop / kTurnRadius);
      if (ang > 1e-4f) {
        Vec3 axis = dir.cross(down);
        if (axis.squaredNorm() < 1e-12f) axis = normal.cross(dir);
        dir = Eigen::AngleAxisf(turn, axis.normalized()) * dir;
      }
    }
    Vec3 q = base[i] + dir * seg_len[i];
    const Vec3 e = (q - head.ellipsoid_center).cwiseQuotient(radii);
    const float f = e.norm();
    if (f < 1.0f && i > 0) {
      q = head.ellipsoid_center + (q - head.ellipsoid_center) / f;
      dir = (q - base[i]).normalized();
      q = base[i] + dir * seg_len[i];
    }
    base[i + 1] = q;
  }
  localDirections(base.data(), n, normal, tangent, local);

  // the style laid on the drape's local directions
  if (style.kind != StyleKind::Straight || (rng && style.jitter_deg > 0)) {
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    const float jitter = static_cast<float>(degToRad(style.jitter_deg));
    for (int i = 0; i < ns; ++i) {
      const float t = ns > 1 ? static_cast<float>(i) / (ns - 1) : 0.0f;
      float alpha = static_cast<float>(degToRad(style.angle_deg)) * (1.0f + style.variation * t);
      float phi = 0.0f, theta = 0.0f;
      if (style.kind == StyleKind::Wavy) {
        // the first segment takes half the bend so the zig-zag's mean follows the drape
        phi = i == 0 ? 0.5f * alpha : alpha;
        theta = (i % 2 == 0) ? 0.0f : static_cast<float>(kPi);
      } else if (style.kind == StyleKind::Curly) {
        // the first segment leans by the helix's pitch angle ψ, cos ψ = sqrt(cos α)
        phi = i == 0 ? std::acos(std::sqrt(std::cos(alpha))) : alpha;
        theta = static_cast<float>(kPi / 2) * static_cast<float>(i);
      }
      if (rng && jitter > 0) {
        phi += jitter * gauss(*rng);
        theta += 3.0f * jitter * gauss(*rng);
      }
      const Vec3 s(std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta), std::cos(phi));
      local[i] = (Eigen::Quaternionf::FromTwoVectors(Vec3::UnitZ(), local[i]) * s).normalized();
    }
  }
  integrateShape(local, seg_len, n, root, normal, tangent, positions);
}

}  // namespace hairlod::style
