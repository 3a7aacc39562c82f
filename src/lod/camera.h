#pragma once
// The camera at one instant: where it is, what it sees, and how points land on screen.

#include <limits>

#include "core/scene.h"
#include "core/types.h"

namespace hairlod::lod {

struct CameraView {
  Vec3 position{0, 0, 1};
  Vec3 forward{0, 0, -1};  // unit, toward the target
  Vec3 right{1, 0, 0};     // unit
  Vec3 up{0, 1, 0};        // unit, ⊥ forward
  float fov_deg = 40.0f;   // vertical
  float tan_half_y = 0.0f, tan_half_x = 0.0f;
  int width = 1280, height = 720;
  float near = 0.01f, far = 100.0f;

  /// Camera-space coordinates (right, up, forward) of a world point.
  Vec3 toCamera(const Vec3& p) const {
    const Vec3 d = p - position;
    return {right.dot(d), up.dot(d), forward.dot(d)};
  }
  /// Pixels per metre of a length seen face-on at camera depth z (> 0).
  float pixelsPerMetre(float z) const {
    return 0.5f * static_cast<float>(height) / (tan_half_y * z);
  }
  /// Pixel coordinates (x right, y down) of a camera-space point in front of the camera.
  Vec2 toPixels(const Vec3& c) const {
    return {0.5f * width * (1.0f + c.x() / (c.z() * tan_half_x)),
            0.5f * height * (1.0f - c.y() / (c.z() * tan_half_y))};
  }
  /// Length in pixels of the segment between two world points; a point at or behind the
  /// near plane counts as infinitely close (the largest float).
  float screenLength(const Vec3& a, const Vec3& b) const {
    const Vec3 ca = toCamera(a), cb = toCamera(b);
    if (ca.z() <= near || cb.z() <= near) return std::numeric_limits<float>::max();
    return (toPixels(ca) - toPixels(cb)).norm();
  }
  /// Whether a sphere (centre in camera space, radius r) lies wholly outside the frustum.
  bool sphereOutside(const Vec3& c, float r) const;
};

/// The camera of `desc` at time t (s): the keyframed path if there is one, else the
/// fixed camera. Position, target and field of view follow C¹ Hermite curves.
CameraView evaluateCamera(const CameraDesc& desc, double t);

}  // namespace hairlod::lod
