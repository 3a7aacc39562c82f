#include "sim/wind.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace hairlod::sim {
namespace {

WindDesc gusty(std::uint32_t seed = 7) {
  WindDesc d;
  d.direction = Vec3(1.0f, 0.0f, -1.0f);  // not normalised: at() must do it
  d.speed = 2.0f;
  d.gust_strength = 0.8f;
  d.gust_frequency = 0.7f;
  d.gust_scale = 0.6f;
  d.seed = seed;
  return d;
}

// random points around a head, in a box of ±0.5 m
std::vector<Vec3> samplePoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<Vec3> p(static_cast<std::size_t>(n));
  for (Vec3& q : p) q = Vec3(u(rng), u(rng), u(rng));
  return p;
}

Vec3 steadyOf(const WindDesc& d) {
  const Vec3d dir = d.direction.cast<double>().normalized();
  return (dir * d.speed).cast<float>();
}

TEST(Wind, DisabledIsZeroEverywhere) {
  const WindField f = WindField::at(gusty(), 3.2, false);
  EXPECT_EQ(f.waves, 0);
  EXPECT_EQ(f.steady, Vec3::Zero());
  for (const Vec3& x : samplePoints(50, 1)) EXPECT_EQ(f.sample(x), Vec3::Zero());
}

TEST(Wind, NoGustsIsTheUniformSteadyWind) {
  WindDesc d = gusty();
  d.gust_strength = 0.0f;
  const Vec3 expected = steadyOf(d);
  EXPECT_NEAR(expected.norm(), 2.0f, 1e-6f);
  for (double t : {0.0, 0.5, 17.3, 1e4}) {
    const WindField f = WindField::at(d, t);
    EXPECT_EQ(f.waves, 0);
    EXPECT_LT((f.steady - expected).norm(), 1e-6f);
    for (const Vec3& x : samplePoints(20, 2)) EXPECT_EQ(f.sample(x), f.steady) << "t=" << t;
  }
  // an already unit direction
  d.direction = Vec3(0, 0, -1);
  d.speed = 1.5f;
  EXPECT_EQ(WindField::at(d, 0.0).sample(Vec3(0.1f, 0.2f, 0.3f)), Vec3(0, 0, -1.5f));
}

TEST(Wind, GustsVaryInSpaceAndTime) {
  const WindDesc d = gusty();
  const WindField f0 = WindField::at(d, 1.0);
  EXPECT_EQ(f0.waves, WindField::kWaves);
  // space: points a fraction of a wavelength apart
  const std::vector<Vec3> pts = samplePoints(20, 3);
  double spread = 0.0;
  for (const Vec3& x : pts)
    spread = std::max(spread, double((f0.sample(x) - f0.sample(pts[0])).norm()));
  EXPECT_GT(spread, 0.1);
  // time: the same point a quarter of a gust period later
  const WindField f1 = WindField::at(d, 1.0 + 0.25 / d.gust_frequency);
  double change = 0.0;
  for (const Vec3& x : pts) change = std::max(change, double((f1.sample(x) - f0.sample(x)).norm()));
  EXPECT_GT(change, 0.1);
}

TEST(Wind, LongTimeMeanIsTheSteadyWind) {
  const WindDesc d = gusty();
  const Vec3 steady = steadyOf(d);
  for (const Vec3& x : {Vec3(0, 0, 0), Vec3(0.1f, 0.15f, -0.08f), Vec3(-0.3f, 0.2f, 0.4f)}) {
    Vec3d sum = Vec3d::Zero();
    const double dt = 0.01, duration = 300.0;
    int n = 0;
    for (double t = 0.0; t < duration; t += dt, ++n)
      sum += WindField::at(d, t).sample(x).cast<double>();
    const Vec3d mean = sum / n;
    EXPECT_LT((mean - steady.cast<double>()).norm(), 0.03 * steady.norm())
        << "mean " << mean.transpose() << " steady " << steady.transpose();
  }
}

TEST(Wind, DeterministicForASeedAndDifferentForAnother) {
  const WindField a = WindField::at(gusty(7), 2.5), b = WindField::at(gusty(7), 2.5);
  const WindField c = WindField::at(gusty(8), 2.5);
  int differ = 0;
  for (const Vec3& x : samplePoints(30, 4)) {
    EXPECT_EQ(a.sample(x), b.sample(x));
    differ += (a.sample(x) - c.sample(x)).norm() > 1e-3f ? 1 : 0;
  }
  EXPECT_GT(differ, 25);
  for (int k = 0; k < WindField::kWaves; ++k) {
    EXPECT_EQ(a.wave_vector[k], b.wave_vector[k]);
    EXPECT_EQ(a.amplitude[k], b.amplitude[k]);
    EXPECT_EQ(a.phase[k], b.phase[k]);
  }
}

TEST(Wind, GustPartIsBoundedByTheSumOfTheAmplitudes) {
  const WindDesc d = gusty(11);
  float bound = 0.0f;
  {
    const WindField f = WindField::at(d, 0.0);
    for (int k = 0; k < f.waves; ++k) bound += f.amplitude[k].norm();
  }
  EXPECT_GT(bound, 0.0f);
  // each wave's amplitude is at most the gust strength
  EXPECT_LE(bound, WindField::kWaves * d.gust_strength);
  float largest = 0.0f;
  for (double t = 0.0; t < 30.0; t += 0.37) {
    const WindField f = WindField::at(d, t);
    for (const Vec3& x : samplePoints(40, static_cast<unsigned>(t * 100))) {
      const float gust = (f.sample(x) - f.steady).norm();
      EXPECT_LE(gust, bound * (1.0f + 1e-5f)) << "t=" << t;
      largest = std::max(largest, gust);
    }
  }
  // and the bound is not loose by orders of magnitude
  EXPECT_GT(largest, 0.3f * bound);
}

TEST(Wind, WavesHaveTheirDescribedScalesAndTravelDownwind) {
  const WindDesc d = gusty(5);
  const double dt = 1e-3;
  const WindField f0 = WindField::at(d, 10.0), f1 = WindField::at(d, 10.0 + dt);
  const Vec3 dir = steadyOf(d).normalized();
  const double k0 = 2 * kPi / d.gust_scale, w0 = 2 * kPi * d.gust_frequency;
  for (int k = 0; k < f0.waves; ++k) {
    // only the phase changes with time
    EXPECT_EQ(f0.wave_vector[k], f1.wave_vector[k]);
    EXPECT_EQ(f0.amplitude[k], f1.amplitude[k]);
    const double kk = f0.wave_vector[k].norm();
    EXPECT_GE(kk, 0.7 * k0 * (1 - 1e-5));
    EXPECT_LE(kk, 1.3 * k0 * (1 + 1e-5));
    // the wave moves downwind: κ·d > 0 (within ±35° on each cross axis)
    EXPECT_GT(f0.wave_vector[k].normalized().dot(dir), std::cos(degToRad(50.0)));
    // angular frequency from the phase change (sin(κ·x − ωt + φ))
    const double dphi = std::remainder(double(f1.phase[k]) - f0.phase[k], 2 * kPi);
    const double omega = -dphi / dt;
    EXPECT_GE(omega, 0.7 * w0 * 0.99);
    EXPECT_LE(omega, 1.3 * w0 * 1.01);
    // phases are reduced to [-π, π]
    EXPECT_LE(std::abs(f0.phase[k]), kPi + 1e-6);
  }
}

TEST(Wind, SampleMatchesTheDirectFormula) {
  const WindDesc d = gusty(3);
  for (double t : {0.0, 1.25, 40.0}) {
    const WindField f = WindField::at(d, t);
    for (const Vec3& x : samplePoints(25, 6)) {
      // w(x) = s·d + Σ a_k sin(κ_k·x + φ_k), in double
      Vec3d w = f.steady.cast<double>();
      for (int k = 0; k < f.waves; ++k)
        w += f.amplitude[k].cast<double>() *
             std::sin(f.wave_vector[k].cast<double>().dot(x.cast<double>()) + f.phase[k]);
      EXPECT_LT((f.sample(x).cast<double>() - w).norm(), 1e-5) << "t=" << t;
    }
  }
}

TEST(Wind, LongRunsKeepPhasePrecision) {
  // the field a gust period apart far into a run: phases are reduced in double, so the
  // field at t and t + n/ω-periods of one wave keeps that wave's phase to float precision
  const WindDesc d = gusty(9);
  const WindField early = WindField::at(d, 5.0), late = WindField::at(d, 5.0 + 1e5);
  for (int k = 0; k < early.waves; ++k) {
    EXPECT_TRUE(std::isfinite(late.phase[k]));
    EXPECT_LE(std::abs(late.phase[k]), kPi + 1e-6);
  }
  // a small step late in the run changes the phase by −ω·dt, as it does early
  const WindField early2 = WindField::at(d, 5.0 + 0.01), late2 = WindField::at(d, 5.0 + 1e5 + 0.01);
  for (int k = 0; k < early.waves; ++k) {
    const double de = std::remainder(double(early2.phase[k]) - early.phase[k], 2 * kPi);
    const double dl = std::remainder(double(late2.phase[k]) - late.phase[k], 2 * kPi);
    EXPECT_NEAR(de, dl, 1e-5);
  }
}

}  // namespace
}  // namespace hairlod::sim
