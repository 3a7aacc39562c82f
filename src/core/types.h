#pragma once
// Math aliases and small helpers shared by every layer.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace hairlod {

using Vec3 = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Vec2 = Eigen::Vector2f;
using Mat3 = Eigen::Matrix3f;
using Mat3d = Eigen::Matrix3d;
using Quatd = Eigen::Quaterniond;

constexpr double kPi = 3.14159265358979323846;

inline constexpr double degToRad(double d) {
  return d * kPi / 180.0;
}
inline constexpr double radToDeg(double r) {
  return r * 180.0 / kPi;
}

/// The three discrete levels of detail of the paper (§3.4-3.6), coarsest first.
enum class Level : std::uint8_t { Strip = 0, Cluster = 1, Strand = 2 };
constexpr int kLevelCount = 3;
inline constexpr int levelIndex(Level l) {
  return static_cast<int>(l);
}
const char* levelName(Level l);

}  // namespace hairlod
