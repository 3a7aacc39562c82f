#include "lod/camera.h"

#include <cmath>

#include "core/keyframes.h"

namespace hairlod::lod {

bool CameraView::sphereOutside(const Vec3& c, float r) const {
  if (c.z() < near - r || c.z() > far + r) return true;
  // side planes through the eye: outward normals (cos a, 0, −sin a) with tan a = tan_half
  const float cx = 1.0f / std::sqrt(1.0f + tan_half_x * tan_half_x);
  const float cy = 1.0f / std::sqrt(1.0f + tan_half_y * tan_half_y);
  if ((std::abs(c.x()) - c.z() * tan_half_x) * cx > r) return true;
  if ((std::abs(c.y()) - c.z() * tan_half_y) * cy > r) return true;
  return false;
}

CameraView evaluateCamera(const CameraDesc& desc, double t) {
  Vec3d pos = desc.position.cast<double>(), target = desc.target.cast<double>();
  double fov = desc.fov_deg;
  if (!desc.keyframes.empty()) {
    pos = sampleKeys(desc.keyframes, t,
                     [](const CameraKeyDesc& k) { return k.position.cast<double>().eval(); });
    target = sampleKeys(desc.keyframes, t,
                        [](const CameraKeyDesc& k) { return k.target.cast<double>().eval(); });
    fov = sampleKeys(desc.keyframes, t,
                     [](const CameraKeyDesc& k) { return static_cast<double>(k.fov_deg); });
  }
  CameraView v;
  v.position = pos.cast<float>();
  Vec3 f = (target - pos).cast<float>();
  v.forward = f.norm() > 1e-9f ? Vec3(f.normalized()) : Vec3(0, 0, -1);
  Vec3 r = v.forward.cross(desc.up);
  if (r.norm() < 1e-6f) r = v.forward.cross(Vec3(1, 0, 0));  // looking along up
  v.right = r.normalized();
  v.up = v.right.cross(v.forward);
  v.fov_deg = static_cast<float>(std::clamp(fov, 1.0, 170.0));
  v.width = desc.width;
  v.height = desc.height;
  v.tan_half_y = static_cast<float>(std::tan(degToRad(v.fov_deg) * 0.5));
  v.tan_half_x = v.tan_half_y * static_cast<float>(desc.width) / static_cast<float>(desc.height);
  v.near = desc.near;
  v.far = desc.far;
  return v;
}

}  // namespace hairlod::lod
