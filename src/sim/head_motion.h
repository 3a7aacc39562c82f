#pragma once
// The head's rigid motion (still, nod, shake, keyframes) and its time derivatives.
// Roots are head-frame points; their world position, velocity and acceleration are
// affine maps of the head-frame point, which is what HeadKinematics holds.

#include "core/scene.h"
#include "core/types.h"

namespace hairlod::sim {

struct HeadPose {
  Mat3d rotation = Mat3d::Identity();  // head frame → world
  Vec3d translation = Vec3d::Zero();   // m
};

/// The head pose at time t (s). Nod rotates about x, shake about y, both eased in over
/// `ramp` seconds; keyframes are interpolated by cubic Hermite splines with Catmull–Rom
/// tangents in time (C¹ also for uneven key spacing, and at rest at the first and last
/// keys, which are held) on the Euler angles and translation.
HeadPose headPose(const MotionDesc& motion, double t);

/// world position x = R·p + T, velocity dR·p + dT, acceleration ddR·p + ddT of a
/// head-frame point p at one instant, and the head's angular velocity.
struct HeadKinematics {
  Mat3d R = Mat3d::Identity(), dR = Mat3d::Zero(), ddR = Mat3d::Zero();
  Vec3d T = Vec3d::Zero(), dT = Vec3d::Zero(), ddT = Vec3d::Zero();
  Vec3d omega = Vec3d::Zero();  // rad/s, world frame

  Vec3d position(const Vec3d& p) const { return R * p + T; }
  Vec3d velocity(const Vec3d& p) const { return dR * p + dT; }
  Vec3d acceleration(const Vec3d& p) const { return ddR * p + ddT; }
};

/// Kinematics at time t by central differences of headPose (h = 0.1 ms, double precision).
HeadKinematics headKinematics(const MotionDesc& motion, double t);

}  // namespace hairlod::sim
