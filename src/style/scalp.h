#pragma once
// The scalp: where hair grows, coordinates on it, blue-noise root sampling and the
// combing direction the hair leaves the scalp in.
//
// Scalp coordinates of a point: s, the angle (rad) seen from the collision ellipsoid's
// centre (in its normalised space) between the point and the parting point, and the
// azimuth around the parting point (0 toward the back over the crown, ±π toward the face).
// The hairline lies at s = h(azimuth), a smooth blend of the front, side and back angles.

#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

struct ScalpPoint {
  Vec3 position;      // head frame, on the head mesh
  Vec3 normal;        // unit
  Vec3 tangent;       // unit combing direction: away from the parting point along the scalp
  float s = 0;        // rad, angle from the parting point
  float azimuth = 0;  // rad
};

void scalpCoordinates(const Head& head, const Vec3& p, float& s, float& azimuth);
/// Angle (rad) from the parting point at which the hairline lies at this azimuth.
float hairlineAngle(const HeadDesc& desc, float azimuth);
bool onScalp(const Head& head, const HeadDesc& desc, const Vec3& p);
/// Unit direction along the scalp (⊥ normal) away from the parting point.
Vec3 combDirection(const Head& head, const Vec3& p, const Vec3& normal);

/// Exactly `count` roots spread as blue noise over the scalp part of the head mesh
/// (candidates sampled by area, then weighted sample elimination). Deterministic in seed.
/// Throws std::runtime_error when the mesh has no scalp.
std::vector<ScalpPoint> sampleRoots(const Head& head, const HeadDesc& desc, int count,
                                    std::uint32_t seed);

}  // namespace hairlod::style
