#include "lod/transition_measure.h"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>

#include "core/frames.h"
#include "lod/drawn_points.h"
#include "lod/transition.h"

namespace hairlod::lod {
namespace {

using Points = std::array<Vec3, 8 * kMaxNodes>;

// Skeleton k of `level` in section `sec`: its drawn points, and those of its drawn nodes
// carried by their velocities over dt.
void drawnNow(const Model& model, const State& state, Level level, int k, int sec, double dt,
              Points& drawn, Points* ahead) {
  const SkeletonPool& pool = model.pool(level);
  const int o = pool.node_offset[k], n = pool.nodeCount(k);
  std::array<Vec3, kMaxNodes> x;
  x.fill(Vec3::Zero());  // (only the first n are read)
  for (int i = 0; i < n; ++i) x[i] = state.drawnPosition(level, o + i, sec);
  drawnPoints(pool, level, k, x.data(), state.head_rotation, drawn.data());
  if (ahead == nullptr) return;
  const float h = static_cast<float>(dt);
  for (int i = 0; i < n; ++i) x[i] += h * state.level(level).velocity(o + i);
  drawnPoints(pool, level, k, x.data(), state.head_rotation, ahead->data());
}

}  // namespace

void TransitionMeasure::prepare(const Model& model) {
  model_id_ = model.id;
  for (int li = 0; li < kLevelCount; ++li) {
    const SkeletonPool& pool = model.pools[li];
    first_[li].assign(static_cast<std::size_t>(pool.skeleton_count) + 1, 0);
    for (int s = 0; s < pool.skeleton_count; ++s)
      first_[li][s + 1] =
          first_[li][s] + drawnPointCount(static_cast<Level>(li), pool.nodeCount(s));
    offset_[li].assign(static_cast<std::size_t>(first_[li].back()), Vec3::Zero());
    predicted_[li].assign(static_cast<std::size_t>(first_[li].back()), Vec3::Zero());
  }
  kept_level_.assign(model.sections.size(), -1);
  predicted_level_.assign(model.sections.size(), -1);
}

void TransitionMeasure::switched(const Model& model, const State& state, double dt) {
  if (model.id != model_id_) prepare(model);
  const int ns = static_cast<int>(model.sections.size());
  tbb::parallel_for(0, ns, [&](int sec) {
    const SectionLod& L = state.section_lod[sec];
    if (!L.fading || L.hidden || L.frames_at_level != 0) return;
    const Level level = state.section_level[sec];
    const int li = levelIndex(level);
    int first = 0, end = 0;
    sectionSkeletons(model.sections[sec], level, first, end);
    Points drawn, ahead;
    for (int k = first; k < end; ++k) {
      drawnNow(model, state, level, k, sec, dt, drawn, &ahead);
      const int f0 = first_[li][k], count = first_[li][k + 1] - f0;
      std::copy(ahead.begin(), ahead.begin() + count, predicted_[li].begin() + f0);
    }
    predicted_level_[sec] = li;
  });
}

float TransitionMeasure::measure(const Model& model, const State& state, double dt,
                                 const PlaceOutside* outside) {
  if (model.id != model_id_) prepare(model);
  const bool layout = !model.pool(Level::Cluster).parent_offset.empty() &&
                      !model.pool(Level::Strand).parent_offset.empty();
  tbb::combinable<float> worst(0.0f);
  const int ns = static_cast<int>(model.sections.size());
  const Mat3& R = state.head_rotation;
  // the shadows of the refined sections: every child where its parent (the old level,
  // simulated on) shows it
  auto refinedFrom = [&](int sec) {
    const SectionLod& L = state.section_lod[sec];
    const Level level = state.section_level[sec];
    return layout && L.fading && !L.hidden && levelIndex(L.fade_from) < levelIndex(level);
  };
  shadows_.prepare(model);
  for (int sec = 0; sec < ns; ++sec) {
    if (!refinedFrom(sec)) continue;
    int first = 0, end = 0;
    sectionSkeletons(model.sections[sec], state.section_level[sec], first, end);
    for (int k = first; k < end; ++k)
      shadows_.skeletons[levelIndex(state.section_level[sec])].push_back(k);
  }
  tbb::parallel_for(0, ns, [&](int sec) {
    if (!refinedFrom(sec)) return;
    const Level pl = state.section_lod[sec].fade_from;
    const int li = levelIndex(state.section_level[sec]);
    const SkeletonPool& pp = model.pool(pl);
    int first = 0, end = 0;
    sectionSkeletons(model.sections[sec], pl, first, end);
    std::array<Vec3, kMaxNodes> px;
    for (int p = first; p < end; ++p) {
      for (int i = 0; i < pp.nodeCount(p); ++i)
        px[i] = state.level(pl).position(pp.node_offset[p] + i);
      placeChildren(pp, p, px.data(), R, model.pools[li], shadows_.nodes[li]);
    }
  });
  for (int li = 1; li < kLevelCount; ++li)
    if (outside && !shadows_.skeletons[li].empty())
      (*outside)(static_cast<Level>(li), shadows_.nodes[li], shadows_.skeletons[li]);
  tbb::parallel_for(0, ns, [&](int sec) {
    const SectionLod& L = state.section_lod[sec];
    const Level level = state.section_level[sec];
    if (!layout || !L.fading || L.hidden || L.fade_from == level) {
      kept_level_[sec] = predicted_level_[sec] = -1;
      return;
    }
    const bool refined = levelIndex(L.fade_from) < levelIndex(level);
    const int li = levelIndex(level);
    const bool kept = kept_level_[sec] == li, predicted = predicted_level_[sec] == li;
    const SkeletonPool& pool = model.pool(level);
    int first = 0, end = 0;
    sectionSkeletons(model.sections[sec], level, first, end);
    std::array<Vec3, kMaxNodes> shadow;
    Points drawn, ahead, shown;
    float jump = 0.0f;
    for (int k = first; k < end; ++k) {
      const int n = pool.nodeCount(k);
      if (refined) {
        for (int i = 0; i < n; ++i)
          shadow[i] = shadows_.nodes[li].position(pool.node_offset[k] + i);
      } else {
        parentFromChildren(model, state, level, k, R, shadow.data());
      }
      drawnNow(model, state, level, k, sec, dt, drawn, &ahead);
      drawnPoints(pool, level, k, shadow.data(), R, shown.data());
      const int f0 = first_[li][k], count = first_[li][k + 1] - f0;
      for (int j = 0; j < count; ++j) {
        const Vec3 d = drawn[j] - shown[j];
        Vec3& before = offset_[li][f0 + j];
        Vec3& pred = predicted_[li][f0 + j];
        float r = (d - (kept ? before : Vec3(Vec3::Zero()))).norm();
        if (predicted) r = std::min(r, (drawn[j] - pred).norm());
        jump = std::max(jump, r);
        before = d;
        pred = ahead[j];
      }
    }
    kept_level_[sec] = predicted_level_[sec] = li;
    float& w = worst.local();
    w = std::max(w, jump);
  });
  return worst.combine([](float a, float b) { return std::max(a, b); });
}

}  // namespace hairlod::lod
