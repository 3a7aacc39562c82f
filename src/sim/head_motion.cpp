#include "sim/head_motion.h"

#include <algorithm>
#include <cmath>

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

// cubic Hermite between p1 (at t1) and p2 (at t2) with Catmull–Rom tangents scaled to the
// real key times, so that the curve is C¹ in time even for unevenly spaced keys
template <class V>
V hermite(const V& p0, const V& p1, const V& p2, const V& p3, double t0, double t1, double t2,
          double t3, double t) {
  // the first and last keys are held, so the curve arrives at them at rest
  const double h = t2 - t1, s = (t - t1) / h, s2 = s * s, s3 = s2 * s;
  const V m1 = t1 > t0 ? V((p2 - p0) / (t2 - t0)) : V(p1 * 0.0);
  const V m2 = t3 > t2 ? V((p3 - p1) / (t3 - t1)) : V(p1 * 0.0);
  return (2 * s3 - 3 * s2 + 1) * p1 + (s3 - 2 * s2 + s) * h * m1 + (-2 * s3 + 3 * s2) * p2 +
         (s3 - s2) * h * m2;
}

HeadPose keyframePose(const std::vector<KeyframeDesc>& keys, double t) {
  HeadPose pose;
  if (keys.empty()) return pose;
  const int n = static_cast<int>(keys.size());
  auto rot = [&](int i) {
    return keys[std::clamp(i, 0, n - 1)].rotation_deg.cast<double>().eval();
  };
  auto tra = [&](int i) { return keys[std::clamp(i, 0, n - 1)].translation.cast<double>().eval(); };
  if (n == 1 || t <= keys[0].time) {
    pose.rotation = eulerXYZ(rot(0));
    pose.translation = tra(0);
    return pose;
  }
  if (t >= keys[n - 1].time) {
    pose.rotation = eulerXYZ(rot(n - 1));
    pose.translation = tra(n - 1);
    return pose;
  }
  // segment [i, i+1] containing t
  int i = static_cast<int>(
              std::upper_bound(keys.begin(), keys.end(), t,
                               [](double v, const KeyframeDesc& k) { return v < k.time; }) -
              keys.begin()) -
          1;
  i = std::clamp(i, 0, n - 2);
  // the end keys are held: their neighbours outside the list repeat them
  auto time = [&](int j) { return static_cast<double>(keys[std::clamp(j, 0, n - 1)].time); };
  const double t0 = i > 0 ? time(i - 1) : time(i), t3 = i + 2 < n ? time(i + 2) : time(i + 1);
  pose.rotation = eulerXYZ(
      hermite(rot(i - 1), rot(i), rot(i + 1), rot(i + 2), t0, time(i), time(i + 1), t3, t));
  pose.translation =
      hermite(tra(i - 1), tra(i), tra(i + 1), tra(i + 2), t0, time(i), time(i + 1), t3, t);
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
