#pragma once
// DrawnPenetration: how deep the drawn hair lies inside the head or body (m), for
// max_penetration_mm and max_penetration_before_response_mm in stats.json.
//
// Every drawn point (lod/drawn_points.h: strand curve points, cluster tube rings, strip edges
// and corners, from the drawn nodes, geomorphs included) of every simulated skeleton is
// measured against the true meshes by the hierarchy's exact point query: the measure of
// what a user sees, independent of the response's own bookkeeping. Only its cost is saved: a
// point keeps the clearance its last query found and where it was (in the mesh's frame), and
// while it has moved less than that it is still outside (distance is 1-Lipschitz); a point the
// world's distance field shows outside by its exact vertex values (DistanceField::clearance)
// needs no query either. The result does not depend on what is skipped or on the threads.

#include <array>
#include <cstdint>
#include <vector>

#include "collide/collision.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::sim {

class DrawnPenetration {
 public:
  /// The deepest drawn point inside the head or body (m, 0 if none), the head moving by
  /// `head` and the body by its translation (as collide::collide sees them).
  float measure(const Model& model, const collide::CollisionWorld& world, const State& state,
                const collide::RigidMotion& head);
  /// Point queries the last measure made (the rest were skipped as outside for certain).
  int queries() const { return queries_; }

 private:
  void prepare(const Model& model, std::uint64_t world_id);
  std::uint64_t model_id_ = 0, world_id_ = 0;
  // per level: each skeleton's first drawn point; per level and mesh, per point: the clearance
  // last found (< 0: unknown), where it was found (the mesh's frame) and the triangle found
  std::array<std::vector<int>, kLevelCount> first_;
  struct Cache {
    std::vector<float> clear;
    std::vector<Vec3> at;
    std::vector<int> hint;
  };
  std::array<std::array<Cache, 2>, kLevelCount> cache_;
  int queries_ = 0;
};

}  // namespace hairlod::sim
