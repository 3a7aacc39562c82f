// A part of collision.cpp's translation unit (see there): what the response's parts share —
// the meshes as the hair meets them this frame (Collider) and small helpers. Textually
// included, once, by collision.cpp; its names have internal linkage.
#include <cstddef>
#include <vector>

#include "collide/collision.h"

namespace hairlod::collide {

namespace {

constexpr float kFar = 10.0f;  // m, a bound that finds the surface from anywhere

// One mesh the hair collides with, and where it is this frame.
struct Collider {
  const MeshBvh* bvh;
  const DistanceField* field;
  Mat3 R;  // mesh frame → world
  Vec3 T;
  Mat3 dR;
  Vec3 dT;
  int mesh;  // 1 the head, 2 the body (NodeState's contacts)
  Vec3 toLocal(const Vec3& w) const { return R.transpose() * (w - T); }
  Vec3 velocity(const Vec3& local) const { return dR * local + dT; }
};

int colliders(const CollisionWorld& world, const RigidMotion& head, Collider out[2]) {
  int n = 0;
  if (!world.head().empty())
    out[n++] = {&world.head(), &world.headField(), head.R, head.T, head.dR, head.dT, 1};
  // the body follows the head's translation only
  if (!world.body().empty())
    out[n++] = {
        &world.body(), &world.bodyField(), Mat3::Identity(), head.T, Mat3::Zero(), head.dT, 2};
  return n;
}

template <class T>
void grow(std::vector<T>& v, std::size_t n, const T& value) {
  if (v.size() < n) v.resize(n, value);
}

}  // namespace

}  // namespace hairlod::collide
