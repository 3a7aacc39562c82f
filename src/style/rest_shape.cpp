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

int nodeCountForCurve(const Vec3* p, int count, const StyleDesc& style, int min_nodes,
                      int max_nodes) {
  constexpr double kTurnPerSegment = 0.4;  // rad
  double turning = 0, length = 0;
  Vec3 prev = Vec3::Zero();
  for (int i = 1; i < count; ++i) {
    const Vec3 e = p[i] - p[i - 1];
    const float l = e.norm();
    if (!(l > 1e-9f)) continue;
    length += l;
    const Vec3 d = e / l;
    if (prev.squaredNorm() > 0)
      turning += std::acos(std::clamp(static_cast<double>(prev.dot(d)), -1.0, 1.0));
    prev = d;
  }
  const double by_turn = std::ceil(turning / kTurnPerSegment) + 1;
  const double by_length = std::ceil(length / std::max(style.smoothness, 1e-4f)) + 1;
  const int n = static_cast<int>(std::min<double>(std::max(by_turn, by_length), count));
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
  float amplitude = 0.0f;
  if (style.kind != StyleKind::Straight) {
    const float seg_max = *std::max_element(seg_len, seg_len + ns);
    const float a_max =
        static_cast<float>(degToRad(style.angle_deg)) * (1.0f + std::max(0.0f, style.variation));
    amplitude = seg_max * std::sin(std::min(a_max, 1.5f));
  }
  const float clearance = physics.collision_offset + 0.002f + amplitude +
                          style.layer_gap * std::clamp(layer, 0.0f, 1.0f);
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
    if (f < 1.0f) {
      q = head.ellipsoid_center + (q - head.ellipsoid_center) / f;
      dir = (q - base[i]).normalized();
      q = base[i] + dir * seg_len[i];
    }
    base[i + 1] = q;
  }
  localDirections(base.data(), n, normal, tangent, local);

  // the style laid on the drape: each styled direction is a fixed pattern relative to the
  // drape's own transported frame, so the style follows the drape wherever it turns
  if (style.kind != StyleKind::Straight || (rng && style.jitter_deg > 0)) {
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    const float jitter = static_cast<float>(degToRad(style.jitter_deg));
    std::vector<Vec3> p(static_cast<std::size_t>(n));
    p[0] = root;
    Vec3 u = tangent, z = normal;  // drape frame before segment i
    Mat3 helix = Mat3::Identity();
    for (int i = 0; i < ns; ++i) {
      const Vec3 D = (base[i + 1] - base[i]).normalized();
      u = transportAxis(u, z, D);
      z = D;
      const Vec3 y = D.cross(u);
      const float t = ns > 1 ? static_cast<float>(i) / (ns - 1) : 0.0f;
      const float alpha =
          static_cast<float>(degToRad(style.angle_deg)) * (1.0f + style.variation * t);
      Vec3 s = Vec3::UnitZ();
      if (style.kind == StyleKind::Wavy) {
        const float h = 0.5f * alpha * ((i % 2 == 0) ? 1.0f : -1.0f);
        s = Vec3(std::sin(h), 0.0f, std::cos(h));
      } else if (style.kind == StyleKind::Curly) {
        // the helix of bend alpha and theta += 90 deg per node, its axis on the drape
        const Mat3 T = (Eigen::AngleAxisf(alpha, Vec3::UnitY()) *
                        Eigen::AngleAxisf(static_cast<float>(kPi / 2), Vec3::UnitZ()))
                           .toRotationMatrix();
        if (i == 0) {
          Vec3 w = Eigen::AngleAxisf(T).axis();
          if (w.z() < 0) w = -w;
          const float phi0 = std::acos(std::clamp(w.z(), -1.0f, 1.0f));
          const float th0 = std::atan2(w.y(), w.x()) - static_cast<float>(kPi / 2);
          helix = (Eigen::AngleAxisf(th0, Vec3::UnitZ()) * Eigen::AngleAxisf(phi0, Vec3::UnitY()) *
                   Eigen::AngleAxisf(static_cast<float>(kPi / 2) - th0, Vec3::UnitZ()))
                      .toRotationMatrix();
        }
        s = helix.col(2);
        helix = helix * T;
      }
      if (rng && jitter > 0) {
        const Vec3 k(jitter * gauss(*rng), jitter * gauss(*rng), 0.0f);
        s = (Eigen::AngleAxisf(k.norm(), k.norm() > 0 ? Vec3(k.normalized()) : Vec3::UnitX()) * s)
                .normalized();
      }
      const Vec3 d = (u * s.x() + y * s.y() + D * s.z()).normalized();
      p[i + 1] = p[i] + d * seg_len[i];
    }
    localDirections(p.data(), n, normal, tangent, local);
  }
  integrateShape(local, seg_len, n, root, normal, tangent, positions);
}

}  // namespace hairlod::style
