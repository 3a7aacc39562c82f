#include "sim/head_motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hairlod::sim {
namespace {

// max |a - b| over the entries of two matrices or vectors
template <class A, class B>
double maxDiff(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

MotionDesc periodic(MotionKind kind, float amplitude_deg, float frequency, float ramp) {
  MotionDesc m;
  m.kind = kind;
  m.amplitude_deg = amplitude_deg;
  m.frequency = frequency;
  m.ramp = ramp;
  return m;
}

KeyframeDesc key(float time, const Vec3& rotation_deg, const Vec3& translation) {
  KeyframeDesc k;
  k.time = time;
  k.rotation_deg = rotation_deg;
  k.translation = translation;
  return k;
}

// four keyframes at the given times, turning about one more axis and moving at each
MotionDesc keyframes(const std::vector<float>& times) {
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  const Vec3 rot[4] = {{0, 0, 0}, {15, 0, 0}, {15, -20, 0}, {0, -20, 10}};
  const Vec3 tra[4] = {{0, 0, 0}, {0.01f, 0, 0}, {0.01f, 0.02f, 0}, {-0.01f, 0.02f, 0.03f}};
  for (std::size_t i = 0; i < times.size(); ++i)
    m.keyframes.push_back(key(times[i], rot[i], tra[i]));
  return m;
}

// the rotation about one axis by `deg` degrees
Mat3d axisRotation(const Vec3d& axis, double deg) {
  return Eigen::AngleAxisd(degToRad(deg), axis).toRotationMatrix();
}

// the signed angle (rad) of a rotation about x, and about y
double angleAboutX(const Mat3d& R) {
  return std::atan2(R(2, 1), R(1, 1));
}
double angleAboutY(const Mat3d& R) {
  return std::atan2(R(0, 2), R(0, 0));
}

// central differences of headPose with a small step, independent of headKinematics
struct Differences {
  Mat3d dR, ddR;
  Vec3d dT, ddT;
};
Differences differences(const MotionDesc& m, double t, double h) {
  const HeadPose pm = headPose(m, t - h), p0 = headPose(m, t), pp = headPose(m, t + h);
  Differences d;
  d.dR = (pp.rotation - pm.rotation) / (2 * h);
  d.ddR = (pp.rotation - 2.0 * p0.rotation + pm.rotation) / (h * h);
  d.dT = (pp.translation - pm.translation) / (2 * h);
  d.ddT = (pp.translation - 2.0 * p0.translation + pm.translation) / (h * h);
  return d;
}

TEST(HeadMotion, StillIsIdentityAtRest) {
  const MotionDesc m = periodic(MotionKind::Still, 30, 2, 0.5f);
  for (double t : {0.0, 0.1, 1.7, 100.0}) {
    const HeadPose p = headPose(m, t);
    EXPECT_EQ(p.rotation, Mat3d::Identity()) << "t=" << t;
    EXPECT_EQ(p.translation, Vec3d::Zero()) << "t=" << t;
    const HeadKinematics k = headKinematics(m, t);
    EXPECT_EQ(k.R, Mat3d::Identity());
    EXPECT_EQ(k.dR, Mat3d::Zero());
    EXPECT_EQ(k.ddR, Mat3d::Zero());
    EXPECT_EQ(k.dT, Vec3d::Zero());
    EXPECT_EQ(k.ddT, Vec3d::Zero());
    EXPECT_EQ(k.omega, Vec3d::Zero());
    const Vec3d p0(0.03, 0.1, -0.02);
    EXPECT_EQ(k.position(p0), p0);
    EXPECT_EQ(k.velocity(p0), Vec3d::Zero());
    EXPECT_EQ(k.acceleration(p0), Vec3d::Zero());
  }
}

TEST(HeadMotion, NodRotatesAboutXWithTheAmplitudeAtThePeak) {
  const MotionDesc m = periodic(MotionKind::Nod, 20, 0.8f, 0.5f);
  const double f = m.frequency;
  // first peak of sin(2πft) after the ramp: 2πft = π/2 + 2π
  const double t_peak = (0.25 + 1.0) / f;
  ASSERT_GT(t_peak, m.ramp);
  const HeadPose p = headPose(m, t_peak);
  EXPECT_LT(maxDiff(p.rotation * Vec3d::UnitX(), Vec3d::UnitX()), 1e-12);
  EXPECT_NEAR(angleAboutX(p.rotation), degToRad(20.0), 1e-9);
  EXPECT_LT(maxDiff(p.rotation, axisRotation(Vec3d::UnitX(), 20.0)), 1e-9);
  EXPECT_EQ(p.translation, Vec3d::Zero());
  // the trough half a period later
  const HeadPose q = headPose(m, t_peak + 0.5 / f);
  EXPECT_NEAR(angleAboutX(q.rotation), degToRad(-20.0), 1e-9);
}

TEST(HeadMotion, ShakeRotatesAboutYWithTheAmplitudeAtThePeak) {
  const MotionDesc m = periodic(MotionKind::Shake, 35, 1.5f, 0.4f);
  const double f = m.frequency;
  const double t_peak = (0.25 + 2.0) / f;
  ASSERT_GT(t_peak, m.ramp);
  const HeadPose p = headPose(m, t_peak);
  EXPECT_LT(maxDiff(p.rotation * Vec3d::UnitY(), Vec3d::UnitY()), 1e-12);
  EXPECT_NEAR(angleAboutY(p.rotation), degToRad(35.0), 1e-9);
  EXPECT_LT(maxDiff(p.rotation, axisRotation(Vec3d::UnitY(), 35.0)), 1e-9);
  EXPECT_EQ(p.translation, Vec3d::Zero());
}

TEST(HeadMotion, PeriodicAngleFollowsTheSineAfterTheRamp) {
  const MotionDesc m = periodic(MotionKind::Nod, 25, 0.7f, 0.5f);
  const double w = 2 * kPi * m.frequency;
  for (double t = 0.5; t < 5.0; t += 0.137) {
    const double expected = degToRad(25.0) * std::sin(w * t);
    EXPECT_NEAR(angleAboutX(headPose(m, t).rotation), expected, 1e-9) << "t=" << t;
  }
}

TEST(HeadMotion, RampEasesIn) {
  const MotionDesc m = periodic(MotionKind::Shake, 30, 0.8f, 1.0f);
  const double w = 2 * kPi * m.frequency;
  const double a = degToRad(30.0);
  // at t = 0 the head is at rest in its start pose
  EXPECT_LT(maxDiff(headPose(m, 0.0).rotation, Mat3d::Identity()), 1e-15);
  // the envelope angle / (a sin ωt) rises from 0 to 1 over the ramp, monotonically
  double previous = 0.0;
  for (double t = 0.02; t < 0.3; t += 0.02) {  // sin ωt > 0 here
    const double envelope = angleAboutY(headPose(m, t).rotation) / (a * std::sin(w * t));
    EXPECT_GT(envelope, previous) << "t=" << t;
    EXPECT_LT(envelope, 1.0) << "t=" << t;
    previous = envelope;
  }
  // it starts flat: the angle is o(t) near 0, so the velocity at t = 0 is zero
  const double h = 1e-4;
  EXPECT_LT(std::abs(angleAboutY(headPose(m, h).rotation)) / h, 1e-3);
  const HeadKinematics k0 = headKinematics(m, 0.0);
  EXPECT_LT(k0.omega.norm(), 1e-3);
  // no jump in angular velocity at the end of the ramp (C¹)
  const double below = angleAboutY(headPose(m, m.ramp - 1e-6).rotation);
  const double at = angleAboutY(headPose(m, m.ramp).rotation);
  const double above = angleAboutY(headPose(m, m.ramp + 1e-6).rotation);
  EXPECT_NEAR((at - below) / 1e-6, (above - at) / 1e-6, 1e-3);
  // with no ramp the full amplitude applies at once
  const MotionDesc sharp = periodic(MotionKind::Shake, 30, 0.8f, 0.0f);
  const double t = 0.1;
  EXPECT_NEAR(angleAboutY(headPose(sharp, t).rotation), a * std::sin(w * t), 1e-12);
}

TEST(HeadMotion, KinematicsMatchFiniteDifferencesOfThePose) {
  const std::vector<MotionDesc> motions = {
      periodic(MotionKind::Nod, 20, 0.8f, 0.5f),
      periodic(MotionKind::Shake, 40, 1.3f, 0.3f),
      keyframes({0.0f, 0.5f, 1.0f, 1.5f}),
  };
  const double h = 1e-5;
  const Vec3d p(0.02, 0.11, -0.04);  // a head-frame point
  for (const MotionDesc& m : motions) {
    // times inside the ramp, after it, and mid-segment for keyframes (where the pose is
    // smooth enough for a second difference)
    for (double t : {0.12, 0.33, 0.71, 1.18, 2.4}) {
      if (m.kind == MotionKind::Keyframes && t > 1.5) continue;
      SCOPED_TRACE(testing::Message() << motionKindName(m.kind) << " t=" << t);
      const HeadKinematics k = headKinematics(m, t);
      const HeadPose pose = headPose(m, t);
      const Differences d = differences(m, t, h);
      EXPECT_LT(maxDiff(k.R, pose.rotation), 1e-15);
      EXPECT_LT(maxDiff(k.T, pose.translation), 1e-15);
      EXPECT_LT(maxDiff(k.dR, d.dR), 1e-4 * std::max(1.0, d.dR.cwiseAbs().maxCoeff()));
      EXPECT_LT(maxDiff(k.dT, d.dT), 1e-4 * std::max(1e-2, d.dT.cwiseAbs().maxCoeff()));
      EXPECT_LT(maxDiff(k.ddR, d.ddR), 2e-2 * std::max(1.0, d.ddR.cwiseAbs().maxCoeff()));
      EXPECT_LT(maxDiff(k.ddT, d.ddT), 2e-2 * std::max(1.0, d.ddT.cwiseAbs().maxCoeff()));
      // the point maps agree with the matrices
      EXPECT_LT(maxDiff(k.position(p), pose.rotation * p + pose.translation), 1e-15);
      EXPECT_LT(maxDiff(k.velocity(p), d.dR * p + d.dT),
                1e-4 * std::max(1.0, d.dR.cwiseAbs().maxCoeff()));
      EXPECT_LT(maxDiff(k.acceleration(p), d.ddR * p + d.ddT),
                2e-2 * std::max(1.0, d.ddR.cwiseAbs().maxCoeff()));
      // dR·Rᵀ is skew (R stays a rotation), and omega is its axial vector (to the O(h²)
      // truncation of headKinematics's 1 ms differences)
      const Mat3d W = k.dR * k.R.transpose();
      const double scale_W = std::max(1.0, W.cwiseAbs().maxCoeff());
      EXPECT_LT(maxDiff(W, Mat3d(-W.transpose())), 1e-4 * scale_W);
      EXPECT_LT(maxDiff(k.omega.cross(p), W * p), 1e-4 * scale_W);
    }
  }
}

TEST(HeadMotion, ShakeAngularVelocityIsAnalyticAfterTheRamp) {
  const MotionDesc m = periodic(MotionKind::Shake, 25, 0.9f, 0.5f);
  const double f = m.frequency;
  const double a = degToRad(25.0);
  for (double t : {0.6, 0.83, 1.0, 1.41, 2.77, 9.03}) {
    const HeadKinematics k = headKinematics(m, t);
    const Vec3d expected(0, a * 2 * kPi * f * std::cos(2 * kPi * f * t), 0);
    EXPECT_LT(maxDiff(k.omega, expected), 1e-4) << "t=" << t;
  }
  // and nod about x
  const MotionDesc nod = periodic(MotionKind::Nod, 25, 0.9f, 0.5f);
  for (double t : {0.6, 1.41}) {
    const HeadKinematics k = headKinematics(nod, t);
    const Vec3d expected(a * 2 * kPi * f * std::cos(2 * kPi * f * t), 0, 0);
    EXPECT_LT(maxDiff(k.omega, expected), 1e-4) << "t=" << t;
  }
}

TEST(HeadMotion, KeyframesPassThroughEachKeyframe) {
  const MotionDesc m = keyframes({0.0f, 0.4f, 0.8f, 1.2f});
  for (const KeyframeDesc& k : m.keyframes) {
    const HeadPose p = headPose(m, k.time);
    EXPECT_LT(maxDiff(p.translation, k.translation.cast<double>()), 1e-7) << "t=" << k.time;
  }
  // the rotations at the first two keys (one about no axis, one about x)
  const HeadPose p1 = headPose(m, 0.4f);
  EXPECT_LT(maxDiff(p1.rotation, axisRotation(Vec3d::UnitX(), 15.0)), 1e-7);
  const HeadPose p0 = headPose(m, 0.0);
  EXPECT_LT(maxDiff(p0.rotation, Mat3d::Identity()), 1e-12);
  // every pose is a rotation
  for (double t = -0.5; t < 2.0; t += 0.05) {
    const Mat3d R = headPose(m, t).rotation;
    EXPECT_LT(maxDiff(R * R.transpose(), Mat3d::Identity()), 1e-12) << "t=" << t;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << "t=" << t;
  }
}

TEST(HeadMotion, KeyframesMatchSingleAxisRotations) {
  // keyframes turning about one axis at a time: the pose at a key is that rotation
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  m.keyframes = {key(0.0f, {0, 0, 0}, {0, 0, 0}), key(1.0f, {0, 30, 0}, {0, 0, 0}),
                 key(2.0f, {0, 0, -25}, {0, 0, 0}), key(3.0f, {10, 0, 0}, {0, 0, 0})};
  EXPECT_LT(maxDiff(headPose(m, 1.0).rotation, axisRotation(Vec3d::UnitY(), 30.0)), 1e-7);
  EXPECT_LT(maxDiff(headPose(m, 2.0).rotation, axisRotation(Vec3d::UnitZ(), -25.0)), 1e-7);
  EXPECT_LT(maxDiff(headPose(m, 3.0).rotation, axisRotation(Vec3d::UnitX(), 10.0)), 1e-7);
}

TEST(HeadMotion, KeyframesHoldBeforeTheFirstAndAfterTheLast) {
  const MotionDesc m = keyframes({0.5f, 1.0f, 1.5f, 2.0f});
  const HeadPose first = headPose(m, 0.5), last = headPose(m, 2.0);
  for (double t : {-3.0, 0.0, 0.25, 0.4999}) {
    const HeadPose p = headPose(m, t);
    EXPECT_EQ(p.rotation, first.rotation) << "t=" << t;
    EXPECT_EQ(p.translation, first.translation) << "t=" << t;
  }
  for (double t : {2.0001, 2.5, 100.0}) {
    const HeadPose p = headPose(m, t);
    EXPECT_EQ(p.rotation, last.rotation) << "t=" << t;
    EXPECT_EQ(p.translation, last.translation) << "t=" << t;
  }
  // held poses do not move
  const HeadKinematics k = headKinematics(m, 0.1);
  EXPECT_EQ(k.dR, Mat3d::Zero());
  EXPECT_EQ(k.dT, Vec3d::Zero());
  const HeadKinematics k2 = headKinematics(m, 10.0);
  EXPECT_EQ(k2.dR, Mat3d::Zero());
  EXPECT_EQ(k2.dT, Vec3d::Zero());
}

// one-sided first differences on either side of each interior keyframe agree (C¹)
void expectC1AtInteriorKeys(const MotionDesc& m) {
  const double h = 1e-6;
  for (std::size_t i = 1; i + 1 < m.keyframes.size(); ++i) {
    const double t = m.keyframes[i].time;
    const HeadPose pm = headPose(m, t - h), p0 = headPose(m, t), pp = headPose(m, t + h);
    const Mat3d left_R = (p0.rotation - pm.rotation) / h, right_R = (pp.rotation - p0.rotation) / h;
    const Vec3d left_T = (p0.translation - pm.translation) / h;
    const Vec3d right_T = (pp.translation - p0.translation) / h;
    const double scale_R = std::max(1.0, left_R.cwiseAbs().maxCoeff());
    const double scale_T = std::max(1e-2, left_T.cwiseAbs().maxCoeff());
    EXPECT_LT(maxDiff(left_R, right_R), 1e-3 * scale_R) << "key " << i << " t=" << t;
    EXPECT_LT(maxDiff(left_T, right_T), 1e-3 * scale_T) << "key " << i << " t=" << t;
    // and the head really moves there (the test is not vacuous)
    EXPECT_GT(left_R.cwiseAbs().maxCoeff() + left_T.cwiseAbs().maxCoeff(), 1e-3);
  }
}

TEST(HeadMotion, KeyframesAreC1AcrossKeyframes) {
  expectC1AtInteriorKeys(keyframes({0.0f, 0.5f, 1.0f, 1.5f}));
}

TEST(HeadMotion, KeyframesAreC1AcrossUnevenlySpacedKeyframes) {
  // headPose documents the keyframe motion as C¹; that must hold for any increasing times
  expectC1AtInteriorKeys(keyframes({0.0f, 0.3f, 1.2f, 1.5f}));
}

TEST(HeadMotion, SingleKeyframeIsConstant) {
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  m.keyframes = {key(0.7f, {0, 0, 40}, {0.01f, -0.02f, 0.05f})};
  const HeadPose ref = headPose(m, 0.7);
  EXPECT_LT(maxDiff(ref.rotation, axisRotation(Vec3d::UnitZ(), 40.0)), 1e-7);
  EXPECT_LT(maxDiff(ref.translation, Vec3d(0.01, -0.02, 0.05)), 1e-7);
  for (double t : {-1.0, 0.0, 0.7, 0.9, 5.0}) {
    const HeadPose p = headPose(m, t);
    EXPECT_EQ(p.rotation, ref.rotation) << "t=" << t;
    EXPECT_EQ(p.translation, ref.translation) << "t=" << t;
    const HeadKinematics k = headKinematics(m, t);
    EXPECT_EQ(k.dR, Mat3d::Zero());
    EXPECT_EQ(k.ddR, Mat3d::Zero());
    EXPECT_EQ(k.dT, Vec3d::Zero());
    EXPECT_EQ(k.ddT, Vec3d::Zero());
    EXPECT_EQ(k.omega, Vec3d::Zero());
  }
}

TEST(HeadMotion, EmptyKeyframesAreIdentity) {
  MotionDesc m;
  m.kind = MotionKind::Keyframes;
  const HeadPose p = headPose(m, 1.0);
  EXPECT_EQ(p.rotation, Mat3d::Identity());
  EXPECT_EQ(p.translation, Vec3d::Zero());
}

}  // namespace
}  // namespace hairlod::sim
