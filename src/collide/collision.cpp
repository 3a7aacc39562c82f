#include "collide/collision.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "collide/lanes.h"
#include "core/frames.h"

// The response's parts, each job its own file, compiled as this one translation unit with
// internal linkage: g++ contracts a·b + c into a fused multiply-add wherever inlining brings
// the two together (-ffp-contract=fast, C++'s default), and which calls it inlines depends on
// the whole unit (its size, and which functions only it can call). One unit keeps the
// response's rounding, and so its results, independent of how its source is divided.
#include "collide/collide_internal.inc"
#include "collide/hair_response.inc"
#include "collide/head_response.inc"

namespace hairlod::collide {

void CollisionWorld::build(const Model& model) {
  model_ = &model;
  model_id_ = model.id;
  head_.build(model.head.mesh);
  body_.build(model.head.body);
  head_field_ = DistanceField{};
  body_field_ = DistanceField{};
  const PhysicsDesc& ph = model.scene.physics;
  if (ph.collision_surface != PhysicsDesc::CollisionSurface::Mesh)
    buildFields(ph.field_spacing);
  else if (ph.hair_hair == PhysicsDesc::HairHair::Volume)
    buildClearanceFields();  // (hair as a volume reads them from the first frame: its solids)
  const SkeletonPool& strips = model.pool(Level::Strip);
  rest_strip_width_.assign(static_cast<std::size_t>(strips.node_total), Vec3::Zero());
  if (strips.half_width.empty()) return;
  Frame frames[kMaxNodes];
  for (int s = 0; s < strips.skeleton_count; ++s) {
    restFrames(strips, s, frames);
    const int o = strips.node_offset[s];
    for (int i = 1; i < strips.nodeCount(s); ++i) {
      Vec3 w = frames[i].toWorld(stripCoreHalfWidth(strips, o + i));
      w -= w.dot(frames[i].z) * frames[i].z;
      rest_strip_width_[o + i] = w;
    }
  }
}

void CollisionWorld::buildFields(float spacing) {
  const float band = std::max(kFieldBand, 4.0f * spacing);
  head_field_.build(model_->head.mesh, head_, spacing, band);
  body_field_.build(model_->head.body, body_, spacing, band);
}

void CollisionWorld::buildClearanceFields() {
  // with the meshes the fields only bound clearances, for which a coarse grid does as well
  // (and builds in a fraction of the time). (With no meshes there is nothing to build: the
  // fields stay empty and this costs a check a frame.)
  if (model_ != nullptr && head_field_.empty() && body_field_.empty())
    buildFields(kClearanceFieldSpacing);
}

namespace {

// The clearances kept between frames, sized for the model and forgotten when the world was
// built for another (they hold for the meshes they were found against).
void prepareClearances(const Model& model, const CollisionWorld& world, CollisionScratch& w) {
  if (w.world_model != world.modelId()) {
    for (auto& level : w.clearance)
      for (CollisionScratch::Clearance& cl : level) cl = CollisionScratch::Clearance{};
    w.world_model = world.modelId();
  }
  for (int li = 0; li < kLevelCount; ++li) {
    const std::size_t nn = static_cast<std::size_t>(model.pools[li].node_total);
    for (CollisionScratch::Clearance& cl : w.clearance[li]) {
      grow(cl.distance, nn, -1.0f);
      grow(cl.a, nn, Vec3(Vec3::Zero()));
      grow(cl.b, nn, Vec3(Vec3::Zero()));
      if (li == levelIndex(Level::Strip)) {
        grow(cl.w, nn, Vec3(Vec3::Zero()));
        grow(cl.w0, nn, Vec3(Vec3::Zero()));
      }
      grow(cl.hint, nn, -1);
    }
  }
}

}  // namespace

CollisionStats resolveSkeletons(const Model& model, const CollisionWorld& world, NodeState& ns,
                                const RigidMotion& head, const CollisionParams& P, Level level,
                                const std::vector<int>& skeletons, CollisionScratch& w) {
  CollisionStats out;
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (ncol == 0 || skeletons.empty()) return out;
  prepareClearances(model, world, w);
  const int li = levelIndex(level);
  const SkeletonPool& pool = model.pools[li];
  const bool strip = level == Level::Strip && !pool.half_width.empty();
  tbb::combinable<SkeletonResult> acc;
  if (P.field[li] && !strip) {
    // eight skeletons at a time (lanes change the cost, never the result)
    const int groups = static_cast<int>((skeletons.size() + 7) / 8);
    tbb::parallel_for(tbb::blocked_range<int>(0, groups, 8), [&](const auto& r) {
      SkeletonResult& a = acc.local();
      for (int g = r.begin(); g != r.end(); ++g) {
        const int first = 8 * g;
        const int count = std::min(8, static_cast<int>(skeletons.size()) - first);
        a.add(fieldsForSkeletons(pool, ns, skeletons.data() + first, count, cols, ncol, P,
                                 w.clearance[li]));
      }
    });
    acc.combine_each([&](const SkeletonResult& a) { a.addTo(out); });
    return out;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, skeletons.size(), 16), [&](const auto& r) {
    SkeletonResult& a = acc.local();
    int seed[2] = {-1, -1};
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const int s = skeletons[k];
      const SkeletonResult res =
          strip && P.field[li] ? fieldsForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
          : strip              ? meshesForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
                  : meshesForSkeleton(pool, ns, s, cols, ncol, P, w.clearance[li], seed);
      a.add(res);
    }
  });
  acc.combine_each([&](const SkeletonResult& a) { a.addTo(out); });
  return out;
}

CollisionStats collide(const Model& model, const CollisionWorld& world, State& state,
                       const RigidMotion& head, const CollisionParams& P, CollisionScratch& w) {
  CollisionStats out;
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (P.hair && P.hair_hair == CollisionParams::HairHair::Volume) {
    DensityParams dp = P.density;
    dp.max_push = P.max_push;
    for (int c = 0; c < ncol; ++c) dp.solids[c] = {cols[c].field, cols[c].R, cols[c].T};
    const DensityStats ds = w.density.resolve(model, state, dp);
    out.hair_volumes = ds.samples;
    out.hair_contacts = ds.packed;
    out.hair_pushes = ds.pushes;
    out.hair_pushes_capped = ds.capped;
    out.hair_pushes_large = ds.large;
    out.hair_max_push = ds.max_push;
    w.response_chunks = 0;  // (no pairs pushed)
  } else if (P.hair) {
    w.segments.gather(model, state, P.strands_as);
    out.segments = out.hair_volumes = w.segments.count;
    hairHair(model, world, state, P, w, out);
  }
  if (ncol == 0) return out;
  prepareClearances(model, world, w);
  for (int li = 0; li < kLevelCount; ++li) {
    const Level lv = static_cast<Level>(li);
    const SkeletonPool& pool = model.pools[li];
    NodeState& ns = state.nodes[li];
    tbb::combinable<SkeletonResult> acc;
    if (P.field[li]) {
      // eight skeletons at a time, in fixed groups (lanes change the cost, never the result)
      const int groups = (pool.skeleton_count + 7) / 8;
      tbb::parallel_for(tbb::blocked_range<int>(0, groups, 8), [&](const auto& r) {
        SkeletonResult& a = acc.local();
        for (int g = r.begin(); g != r.end(); ++g) {
          int skel[8], count = 0;
          for (int s = 8 * g; s < std::min(8 * g + 8, pool.skeleton_count); ++s)
            if (sectionSimulated(state, lv, pool.section[s])) skel[count++] = s;
          if (count == 0) continue;
          if (lv == Level::Strip && !pool.half_width.empty()) {
            for (int k = 0; k < count; ++k)
              a.add(fieldsForStrip(pool, ns, skel[k], head.R, cols, ncol, P, w.clearance[li]));
            continue;
          }
          a.add(fieldsForSkeletons(pool, ns, skel, count, cols, ncol, P, w.clearance[li]));
        }
      });
    } else {
      tbb::parallel_for(tbb::blocked_range<int>(0, pool.skeleton_count, 64), [&](const auto& r) {
        SkeletonResult& a = acc.local();
        int seed[2] = {-1, -1};  // hints for root segments never queried (they change the cost)
        for (int s = r.begin(); s != r.end(); ++s) {
          if (!sectionSimulated(state, lv, pool.section[s])) continue;
          a.add(lv == Level::Strip && !pool.half_width.empty()
                    ? meshesForStrip(pool, ns, s, head.R, cols, ncol, P, w.clearance[li])
                    : meshesForSkeleton(pool, ns, s, cols, ncol, P, w.clearance[li], seed));
        }
      });
    }
    acc.combine_each([&](const SkeletonResult& a) { a.addTo(out); });
  }
  return out;
}

int keepMorphsOutside(const Model& model, const CollisionWorld& world, State& state,
                      const RigidMotion& head, const CollisionParams& P) {
  Collider cols[2];
  const int ncol = P.head ? colliders(world, head, cols) : 0;
  if (ncol == 0) return 0;
  const int ns = static_cast<int>(model.sections.size());
  tbb::combinable<int> moved(0);
  tbb::parallel_for(0, ns, [&](int sec) {
    const SectionLod& L = state.section_lod[sec];
    if (L.morph <= 0.0f || L.hidden) return;
    const Level level = state.section_level[sec];
    const int li = levelIndex(level);
    std::vector<Vec3>& off = state.morph_offset[li];
    if (off.empty()) return;
    const SkeletonPool& pool = model.pools[li];
    const bool strip = level == Level::Strip && !pool.half_width.empty();
    const Section& S = model.sections[sec];
    const int first = strip ? S.strip : S.cluster_begin, end = strip ? S.strip + 1 : S.cluster_end;
    const float m = L.morph;
    std::array<Vec3, kMaxNodes> x;
    std::array<Frame, kMaxNodes> f;
    int& count = moved.local();
    for (int k = first; k < end; ++k) {
      const int o = pool.node_offset[k], n = pool.nodeCount(k);
      for (int i = 0; i < n; ++i) x[i] = state.level(level).position(o + i) + m * off[o + i];
      if (strip) nodeFrames([&](int i) { return x[i]; }, n, rootFrame(pool, k, head.R), f.data());
      for (int i = 1; i < n; ++i) {
        const float reach = std::max(pool.radius[o + i - 1], pool.radius[o + i]) + P.offset;
        Vec3 w = Vec3::Zero();
        if (strip) {
          w = f[i].toWorld(stripCoreHalfWidth(pool, o + i));
          w -= w.dot(f[i].z) * f[i].z;
        }
        Vec3 push = Vec3::Zero();
        for (int c = 0; c < ncol; ++c)
          for (int e = strip ? -1 : 0; e <= (strip ? 1 : 0); ++e) {
            MeshContact hit;
            const Vec3 local = cols[c].toLocal(x[i] + push + static_cast<float>(e) * w);
            if (!cols[c].bvh->closestToPoint(local, kFar, hit)) continue;
            const float d = hit.inside ? -hit.distance : hit.distance;
            if (d >= reach) continue;
            push += (reach - d) * (cols[c].R * hit.normal);
          }
        if (push.squaredNorm() == 0.0f) continue;
        off[o + i] += push / m;
        ++count;
      }
    }
  });
  return moved.combine([](int a, int b) { return a + b; });
}

}  // namespace hairlod::collide

#include "collide/measures.inc"
