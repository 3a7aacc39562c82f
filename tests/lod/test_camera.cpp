// The camera at one instant (src/lod/camera.*): keyframed and fixed cameras, projection,
// frustum culling of spheres.

#include "lod/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace hairlod {
namespace {

// four unevenly spaced keys that move the position, the target and the field of view
CameraDesc keyedCamera() {
  CameraDesc d;
  d.keyframes.clear();
  d.keyframes.push_back({0.0f, {0.0f, 0.0f, -0.5f}, {0.0f, -0.1f, 0.0f}, 40.0f});
  d.keyframes.push_back({1.0f, {0.3f, 0.1f, -1.2f}, {0.0f, -0.05f, 0.0f}, 35.0f});
  d.keyframes.push_back({3.0f, {1.5f, 0.4f, -3.0f}, {0.1f, -0.1f, 0.0f}, 50.0f});
  d.keyframes.push_back({4.0f, {2.0f, 1.0f, -6.0f}, {0.0f, 0.0f, 0.1f}, 30.0f});
  return d;
}

void expectNear(const Vec3& a, const Vec3& b, float tol) {
  EXPECT_LT((a - b).norm(), tol) << "(" << a.transpose() << ") vs (" << b.transpose() << ")";
}

void expectOrthonormal(const lod::CameraView& v) {
  EXPECT_NEAR(v.forward.norm(), 1.0f, 1e-5f);
  EXPECT_NEAR(v.right.norm(), 1.0f, 1e-5f);
  EXPECT_NEAR(v.up.norm(), 1.0f, 1e-5f);
  EXPECT_NEAR(v.forward.dot(v.right), 0.0f, 1e-5f);
  EXPECT_NEAR(v.forward.dot(v.up), 0.0f, 1e-5f);
  EXPECT_NEAR(v.right.dot(v.up), 0.0f, 1e-5f);
  // right-handed: right × up = −forward (camera space x right, y up, z forward)
  expectNear(v.right.cross(v.up), -v.forward, 1e-5f);
}

TEST(Camera, KeyframedCameraPassesThroughItsKeys) {
  const CameraDesc d = keyedCamera();
  for (const CameraKeyDesc& k : d.keyframes) {
    const lod::CameraView v = lod::evaluateCamera(d, k.time);
    expectNear(v.position, k.position, 1e-5f);
    expectNear(v.forward, (k.target - k.position).normalized(), 1e-5f);
    EXPECT_NEAR(v.fov_deg, k.fov_deg, 1e-4f);
    EXPECT_NEAR(v.tan_half_y, std::tan(degToRad(k.fov_deg) / 2), 1e-5f);
    EXPECT_NEAR(v.tan_half_x, v.tan_half_y * d.width / d.height, 1e-5f);
    expectOrthonormal(v);
    EXPECT_GT(v.up.y(), 0.0f);  // the up hint (0, 1, 0) keeps the image upright
  }
  // before the first and after the last key the end keys are held
  expectNear(lod::evaluateCamera(d, -1.0).position, d.keyframes.front().position, 1e-6f);
  expectNear(lod::evaluateCamera(d, 10.0).position, d.keyframes.back().position, 1e-6f);
}

TEST(Camera, KeyframedPathIsC1AcrossKeys) {
  const CameraDesc d = keyedCamera();
  const double h = 1e-3;
  auto pos = [&](double t) { return lod::evaluateCamera(d, t).position; };
  auto fov = [&](double t) { return static_cast<double>(lod::evaluateCamera(d, t).fov_deg); };
  for (int k = 1; k + 1 < static_cast<int>(d.keyframes.size()); ++k) {
    const double t = d.keyframes[k].time;
    // one-sided velocities just before and just after the key
    const Vec3 before = (pos(t) - pos(t - h)) / static_cast<float>(h);
    const Vec3 after = (pos(t + h) - pos(t)) / static_cast<float>(h);
    ASSERT_GT(after.norm(), 0.1f) << "the path should be moving through key " << k;
    // a kink would differ by O(1); the smooth curve by O(h · acceleration)
    EXPECT_LT((after - before).norm(), 0.02f * after.norm() + 0.02f) << "key " << k;
    const double fb = (fov(t) - fov(t - h)) / h, fa = (fov(t + h) - fov(t)) / h;
    EXPECT_NEAR(fa, fb, 0.05 * std::abs(fa) + 0.5) << "key " << k;
  }
  // and between keys the motion is continuous: small steps give small moves
  for (double t = 0.0; t < 4.0; t += 0.01)
    EXPECT_LT((pos(t + 0.01) - pos(t)).norm(), 0.1f) << "t = " << t;
}

TEST(Camera, FixedCameraWhenThereAreNoKeyframes) {
  CameraDesc d;
  d.keyframes.clear();
  d.position = Vec3(0.2f, 0.3f, 2.0f);
  d.target = Vec3(0.0f, 0.0f, 0.0f);
  d.fov_deg = 55.0f;
  for (double t : {0.0, 1.5, 100.0}) {
    const lod::CameraView v = lod::evaluateCamera(d, t);
    expectNear(v.position, d.position, 1e-6f);
    expectNear(v.forward, (d.target - d.position).normalized(), 1e-6f);
    EXPECT_FLOAT_EQ(v.fov_deg, 55.0f);
    EXPECT_EQ(v.width, d.width);
    EXPECT_EQ(v.height, d.height);
    EXPECT_FLOAT_EQ(v.near, d.near);
    EXPECT_FLOAT_EQ(v.far, d.far);
    expectOrthonormal(v);
  }
}

TEST(Camera, LookingStraightAlongUpStillGivesAFrame) {
  CameraDesc d;
  d.keyframes.clear();
  d.position = Vec3(0.0f, 2.0f, 0.0f);
  d.target = Vec3(0.0f, 0.0f, 0.0f);
  const lod::CameraView v = lod::evaluateCamera(d, 0.0);
  expectNear(v.forward, Vec3(0, -1, 0), 1e-6f);
  expectOrthonormal(v);
}

TEST(Camera, TargetProjectsToTheImageCentre) {
  CameraDesc d = keyedCamera();
  for (const CameraKeyDesc& k : d.keyframes) {
    const lod::CameraView v = lod::evaluateCamera(d, k.time);
    const Vec2 px = v.toPixels(v.toCamera(k.target));
    EXPECT_NEAR(px.x(), 0.5f * d.width, 1e-2f) << "t = " << k.time;
    EXPECT_NEAR(px.y(), 0.5f * d.height, 1e-2f) << "t = " << k.time;
  }
  d.keyframes.clear();
  d.position = Vec3(0.3f, -0.2f, 1.5f);
  d.target = Vec3(0.05f, 0.1f, -0.2f);
  const lod::CameraView v = lod::evaluateCamera(d, 0.0);
  const Vec3 c = v.toCamera(d.target);
  EXPECT_NEAR(c.z(), (d.target - d.position).norm(), 1e-5f);
  const Vec2 px = v.toPixels(c);
  EXPECT_NEAR(px.x(), 0.5f * d.width, 1e-3f);
  EXPECT_NEAR(px.y(), 0.5f * d.height, 1e-3f);
}

TEST(Camera, ProjectionEdgesAndScale) {
  CameraDesc d;
  d.keyframes.clear();
  d.position = Vec3(0, 0, 2);
  d.target = Vec3(0, 0, 0);
  const lod::CameraView v = lod::evaluateCamera(d, 0.0);
  const float z = 1.5f;
  // the top and right edges of the field of view land on the image's edges
  const Vec2 top = v.toPixels(Vec3(0.0f, z * v.tan_half_y, z));
  EXPECT_NEAR(top.y(), 0.0f, 1e-3f);
  const Vec2 right = v.toPixels(Vec3(z * v.tan_half_x, 0.0f, z));
  EXPECT_NEAR(right.x(), static_cast<float>(d.width), 1e-3f);
  // a world point up and to the right lands up (smaller y) and right (larger x)
  const Vec2 ur = v.toPixels(v.toCamera(Vec3(0.1f, 0.1f, 0.0f)));
  EXPECT_GT(ur.x(), 0.5f * d.width);
  EXPECT_LT(ur.y(), 0.5f * d.height);
  // pixelsPerMetre: a face-on segment of length L at depth z spans L · ppm(z) pixels
  const float L = 0.2f;
  const Vec2 a = v.toPixels(Vec3(0.0f, 0.0f, z)), b = v.toPixels(Vec3(0.0f, L, z));
  EXPECT_NEAR((a - b).norm(), L * v.pixelsPerMetre(z), 1e-2f);
  const Vec2 c = v.toPixels(Vec3(0.0f, 0.0f, z)), e = v.toPixels(Vec3(L, 0.0f, z));
  EXPECT_NEAR((c - e).norm(), L * v.pixelsPerMetre(z), 1e-2f);
}

TEST(Camera, SphereOutsideEachPlane) {
  CameraDesc d;
  d.keyframes.clear();
  d.near = 0.1f;
  d.far = 10.0f;
  const lod::CameraView v = lod::evaluateCamera(d, 0.0);
  const float r = 0.05f;
  EXPECT_FALSE(v.sphereOutside(Vec3(0, 0, 1), r));
  EXPECT_FALSE(v.sphereOutside(Vec3(0, 0, 5), 0.0f));
  // near and far: outside only when the whole sphere is past the plane
  EXPECT_TRUE(v.sphereOutside(Vec3(0, 0, -1), r));
  EXPECT_TRUE(v.sphereOutside(Vec3(0, 0, d.near - 1.5f * r), r));
  EXPECT_FALSE(v.sphereOutside(Vec3(0, 0, d.near - 0.5f * r), r));
  EXPECT_TRUE(v.sphereOutside(Vec3(0, 0, d.far + 1.5f * r), r));
  EXPECT_FALSE(v.sphereOutside(Vec3(0, 0, d.far + 0.5f * r), r));
  // the four side planes: a centre at perpendicular distance 1.5 r outside is culled,
  // one at 0.5 r outside (the sphere straddles the plane) or 0.5 r inside is not
  const float z = 2.0f;
  for (int axis = 0; axis < 2; ++axis) {
    const float t = axis == 0 ? v.tan_half_x : v.tan_half_y;
    const float ca = 1.0f / std::sqrt(1.0f + t * t), sa = t * ca;
    for (float sign : {1.0f, -1.0f}) {
      auto point = [&](float dist) {
        // on the plane at depth z, then `dist` along its outward normal (cos a, −sin a)
        Vec3 p(0, 0, z);
        p[axis] = sign * (z * t + dist * ca);
        p.z() = z - dist * sa;
        return p;
      };
      EXPECT_TRUE(v.sphereOutside(point(1.5f * r), r)) << "axis " << axis << " sign " << sign;
      EXPECT_FALSE(v.sphereOutside(point(0.5f * r), r)) << "axis " << axis << " sign " << sign;
      EXPECT_FALSE(v.sphereOutside(point(-0.5f * r), r)) << "axis " << axis << " sign " << sign;
    }
  }
}

TEST(Camera, FieldOfViewIsClamped) {
  CameraDesc d;
  d.keyframes.clear();
  d.fov_deg = 500.0f;
  EXPECT_LE(lod::evaluateCamera(d, 0.0).fov_deg, 170.0f);
  d.fov_deg = -3.0f;
  EXPECT_GE(lod::evaluateCamera(d, 0.0).fov_deg, 1.0f);
  EXPECT_TRUE(std::isfinite(lod::evaluateCamera(d, 0.0).tan_half_y));
}

}  // namespace
}  // namespace hairlod
