#include "sim/drawn_penetration.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>

#include "lod/drawn_points.h"

namespace hairlod::sim {
namespace {

// m, a point not found this near the surface is outside by at least this much
constexpr float kLook = 0.05f;

}  // namespace

void DrawnPenetration::prepare(const Model& model, std::uint64_t world_id) {
  model_id_ = model.id;
  world_id_ = world_id;
  for (int li = 0; li < kLevelCount; ++li) {
    const SkeletonPool& pool = model.pools[li];
    std::vector<int>& first = first_[li];
    first.assign(static_cast<std::size_t>(pool.skeleton_count) + 1, 0);
    for (int s = 0; s < pool.skeleton_count; ++s)
      first[s + 1] = first[s] + lod::drawnPointCount(static_cast<Level>(li), pool.nodeCount(s));
    for (Cache& c : cache_[li]) {
      c.clear.assign(static_cast<std::size_t>(first.back()), -1.0f);
      c.at.assign(static_cast<std::size_t>(first.back()), Vec3::Zero());
      c.hint.assign(static_cast<std::size_t>(first.back()), -1);
    }
  }
}

float DrawnPenetration::measure(const Model& model, const collide::CollisionWorld& world,
                                const State& state, const collide::RigidMotion& head) {
  if (model.id != model_id_ || world.modelId() != world_id_) prepare(model, world.modelId());
  struct Mesh {
    const collide::MeshBvh* bvh;
    const collide::DistanceField* field;
    Mat3 R;
    Vec3 T;
  };
  std::array<Mesh, 2> meshes;
  int nm = 0;
  if (!world.head().empty()) meshes[nm++] = {&world.head(), &world.headField(), head.R, head.T};
  if (!world.body().empty())
    meshes[nm++] = {&world.body(), &world.bodyField(), Mat3::Identity(), head.T};
  queries_ = 0;
  if (nm == 0) return 0.0f;
  struct Acc {
    float depth = 0.0f;
    int queries = 0;
  };
  tbb::combinable<Acc> acc;
  for (int li = 0; li < kLevelCount; ++li) {
    const Level lv = static_cast<Level>(li);
    const SkeletonPool& pool = model.pools[li];
    tbb::parallel_for(tbb::blocked_range<int>(0, pool.skeleton_count, 32), [&](const auto& r) {
      Acc& a = acc.local();
      std::array<Vec3, kMaxNodes> x;
      std::array<Vec3, 8 * kMaxNodes> pts;
      for (int s = r.begin(); s != r.end(); ++s) {
        const int sec = pool.section[s];
        if (!collide::sectionSimulated(state, lv, sec)) continue;
        const int o = pool.node_offset[s], n = pool.nodeCount(s);
        for (int i = 0; i < n; ++i) x[i] = state.drawnPosition(lv, o + i, sec);
        lod::drawnPoints(pool, lv, s, x.data(), state.head_rotation, pts.data());
        const int f0 = first_[li][s], count = first_[li][s + 1] - f0;
        for (int m = 0; m < nm; ++m) {
          const Mesh& mesh = meshes[m];
          Cache& c = cache_[li][m];
          for (int k = 0; k < count; ++k) {
            const int j = f0 + k;
            const Vec3 local = mesh.R.transpose() * (pts[k] - mesh.T);
            if (c.clear[j] > 0.0f && (local - c.at[j]).norm() < c.clear[j]) continue;
            c.at[j] = local;
            const float certain = mesh.field->empty() ? 0.0f : mesh.field->clearance(local);
            if (certain > 0.0f) {
              c.clear[j] = certain;
              continue;
            }
            ++a.queries;
            collide::MeshContact hit;
            if (!mesh.bvh->closestToPoint(local, kLook, hit, c.hint[j])) {
              c.clear[j] = kLook;
              continue;
            }
            c.hint[j] = hit.triangle;
            c.clear[j] = hit.inside ? -1.0f : hit.distance;
            if (hit.inside) a.depth = std::max(a.depth, hit.distance);
          }
        }
      }
    });
  }
  Acc total;
  acc.combine_each([&](const Acc& a) {
    total.depth = std::max(total.depth, a.depth);
    total.queries += a.queries;
  });
  queries_ = total.queries;
  return total.depth;
}

}  // namespace hairlod::sim
