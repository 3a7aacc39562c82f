#include "sim/head_motion.h"

#include <algorithm>
#include <cmath>

#include "core/keyframes.h"

namespace hairlod::sim {
namespace {

Mat3d eulerXYZ(const Vec3d& deg) {
  const Vec3d r = deg * (kPi / 180.0);
  return (Eigen::AngleAxisd(r.z(), Vec3d::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3d::UnitY()) *
          Eigen::AngleAxisd(r.x(), Vec3d::UnitX()))
      .toRotationMatrix();
}

// smooth ease-in of an amplitude: 0 at t = 0, 1 from t = ramp on (C¹)
double ease(double t, double ramp) {
  if (ramp <= 0) return 1.0;
  const double s = std::clamp(t / ramp, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

HeadPose keyframePose(const std::vector<KeyframeDesc>& keys, double t) {
  HeadPose pose;
  if (keys.empty()) return pose;
  pose.rotation = eulerXYZ(sampleKeys(
      keys, t, [](const KeyframeDesc& k) { return k.rotation_deg.cast<double>().eval(); }));
  pose.translation = sampleKeys(
      keys, t, [](const KeyframeDesc& k) { return k.translation.cast<double>().eval(); });
  return pose;
}

}  // namespace

HeadPose headPose(const MotionDesc& m, double t) {
  HeadPose pose;
  const double w = 2.0 * kPi * m.frequency;
  const double angle = degToRad(m.amplitude_deg) * ease(t, m.ramp) * std::sin(w * t);
  switch (m.kind) {
    case MotionKind::Still:
      break;
    case MotionKind::Nod:
      pose.rotation = Eigen::AngleAxisd(angle, Vec3d::UnitX()).toRotationMatrix();
      break;
    case MotionKind::Shake:
      pose.rotation = Eigen::AngleAxisd(angle, Vec3d::UnitY()).toRotationMatrix();
      break;
    case MotionKind::Keyframes:
      pose = keyframePose(m.keyframes, t);
      break;
  }
  return pose;
}

HeadKinematics headKinematics(const MotionDesc& m, double t) {
  HeadKinematics k;
  const HeadPose p0 = headPose(m, t);
  k.R = p0.rotation;
  k.T = p0.translation;
  if (m.kind == MotionKind::Still) return k;
  constexpr double h = 1e-4;
  const HeadPose pm = headPose(m, t - h), pp = headPose(m, t + h);
  k.dR = (pp.rotation - pm.rotation) / (2 * h);
  k.ddR = (pp.rotation - 2.0 * p0.rotation + pm.rotation) / (h * h);
  k.dT = (pp.translation - pm.translation) / (2 * h);
  k.ddT = (pp.translation - 2.0 * p0.translation + pm.translation) / (h * h);
  // angular velocity: skew(ω) = dR·Rᵀ
  const Mat3d W = k.dR * k.R.transpose();
  k.omega = Vec3d(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
  return k;
}

}  // namespace hairlod::sim
