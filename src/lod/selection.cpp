#include "lod/selection.h"

#include <algorithm>
#include <cmath>

namespace hairlod::lod {
namespace {

// whether the sphere (p, r) is hidden from the eye e behind the sphere (c, rho)
bool behindSphere(const Vec3& e, const Vec3& c, float rho, const Vec3& p, float r) {
  const Vec3 vc = c - e;
  const float dc = vc.norm();
  if (dc <= rho) return false;  // the eye is inside the occluder
  const Vec3 vp = p - e;
  const float dp = vp.norm();
  if (dp <= r) return false;
  // farther than where the occluder's silhouette touches, and inside its cone
  const float tangent = std::sqrt(dc * dc - rho * rho);
  if (dp - r < tangent) return false;
  const float cos_theta = std::clamp(vp.dot(vc) / (dp * dc), -1.0f, 1.0f);
  const float theta = std::acos(cos_theta);
  const float alpha = std::asin(rho / dc);
  const float beta = std::asin(std::min(1.0f, r / dp));
  return theta + beta <= alpha;
}

Level step(Level l, int by) {
  return static_cast<Level>(std::clamp(levelIndex(l) + by, 0, kLevelCount - 1));
}

}  // namespace

Level thresholdLevel(float x, float t1, float t2, Level current, float h) {
  auto level = [&](float scale) { return x > t2 * scale ? 2 : x > t1 * scale ? 1 : 0; };
  const int c = levelIndex(current);
  int l = level(1.0f);
  if (l > c) l = std::max(level(1.0f + h), c);  // finer only past the band
  if (l < c) l = std::min(level(1.0f - h), c);  // coarser only below it
  return static_cast<Level>(l);
}

int representative(const Section& sec, Level level) {
  switch (level) {
    case Level::Strip:
      return sec.strip;
    case Level::Cluster:
      return (sec.cluster_begin + sec.cluster_end - 1) / 2;
    case Level::Strand:
      return (sec.strand_begin + sec.strand_end - 1) / 2;
  }
  return sec.strip;
}

void Selector::prepare(const Model& model) {
  model_id = model.id;
  const int ns = static_cast<int>(model.sections.size());
  const SkeletonPool& strands = model.pool(Level::Strand);
  node_base.assign(ns + 1, 0);
  for (int s = 0; s < ns; ++s) node_base[s + 1] = node_base[s] + model.sections[s].node_count;
  // how far, at each node, the section's strands reach from each level's representative
  // skeleton (at rest), plus the cluster thickness
  for (int l = 0; l < kLevelCount; ++l) {
    const SkeletonPool& pool = model.pools[l];
    reach[l].assign(static_cast<std::size_t>(node_base[ns]), 0.0f);
    for (int s = 0; s < ns; ++s) {
      const Section& S = model.sections[s];
      const int ro = pool.node_offset[representative(S, static_cast<Level>(l))];
      float* r = &reach[l][static_cast<std::size_t>(node_base[s])];
      for (int k = S.strand_begin; k < S.strand_end; ++k) {
        const int ko = strands.node_offset[k];
        for (int i = 0; i < std::min(S.node_count, strands.nodeCount(k)); ++i)
          r[i] =
              std::max(r[i], (strands.rest_position[ko + i] - pool.rest_position[ro + i]).norm());
      }
      for (int i = 0; i < S.node_count; ++i) r[i] += pool.radius[ro + i];
    }
  }
  const Vec3 radii = model.head.ellipsoid_radii;
  occluder_center = model.head.ellipsoid_center;
  occluder_radius = model.scene.lod.occluder_scale * radii.minCoeff();
  measures.assign(ns, SectionMeasure{});
  velocity_before.assign(3 * static_cast<std::size_t>(node_base[ns]), 0.0f);
}

void measureSections(const Model& model, const State& state, const LodDesc& lod,
                     const CameraView& camera, const HeadFrame& head, Vec3 head_translation,
                     Selector& sel) {
  if (!sel.prepared(model)) sel.prepare(model);
  const Vec3 occ = head.rotation * sel.occluder_center + head_translation;
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Section& S = model.sections[s];
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int k = representative(S, cur);
    const int o = pool.node_offset[k], n = pool.nodeCount(k);
    SectionMeasure& m = sel.measures[s];
    // culling: every node, grown by the section's reach there, outside the view or behind
    // the head
    const float* reach = &sel.reach[levelIndex(cur)][static_cast<std::size_t>(sel.node_base[s])];
    bool outside = true, behind = true;
    for (int i = 0; i < n && (outside || behind); ++i) {
      const Vec3 p = ns.position(o + i);
      const float r = reach[i];
      if (outside && !camera.sphereOutside(camera.toCamera(p), r + lod.frustum_margin))
        outside = false;
      if (behind && !behindSphere(camera.position, occ, sel.occluder_radius, p, r)) behind = false;
    }
    m.occluded = outside || behind;
    // distance: the first-to-last-node line on screen (a node behind the camera: close)
    float px = camera.screenLength(ns.position(o), ns.position(o + n - 1));
    px *= 1.0f + lod.height_weight * (S.root_height - 0.5f);
    m.screen_px = px;
    m.distance_level =
        thresholdLevel(px, lod.strip_max_px, lod.cluster_max_px, cur, lod.hysteresis);
    m.force = state.section_lod.empty() ? 0.0f : state.section_lod[s].force;
    m.motion_level =
        thresholdLevel(m.force, lod.strip_max_force, lod.cluster_max_force, cur, lod.hysteresis);
    m.wanted = m.occluded ? Level::Strip : std::max(m.distance_level, m.motion_level);
  }
}

void resetLevels(const Model& model, State& state, Level level) {
  const std::size_t ns = model.sections.size();
  state.section_level.assign(ns, level);
  state.section_lod.assign(ns, SectionLod{});
  for (int l = 0; l < kLevelCount; ++l) {
    state.simulated[l].assign(ns, static_cast<std::uint8_t>(l == levelIndex(level) ? 1 : 0));
    const bool parent_level = l != levelIndex(Level::Strand);
    state.morph_offset[l].assign(parent_level ? model.pools[l].node_total : 0, Vec3::Zero());
  }
}

void initialLevels(const Model& model, State& state, const CameraView& camera,
                   const HeadFrame& head, Vec3 head_translation) {
  resetLevels(model, state, Level::Strip);
  Selector sel;
  measureSections(model, state, model.scene.lod, camera, head, head_translation, sel);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Level l = sel.measures[s].wanted;
    state.section_level[s] = l;
    state.section_lod[s].hidden = sel.measures[s].occluded;
    for (int k = 0; k < kLevelCount; ++k)
      state.simulated[k][s] = static_cast<std::uint8_t>(k == levelIndex(l) ? 1 : 0);
  }
}

LodStats updateLevels(const Model& model, State& state, LodMode mode, const CameraView& camera,
                      const HeadFrame& head, Vec3 head_translation, Selector& sel) {
  const LodDesc& lod = model.scene.lod;
  const int ns = static_cast<int>(model.sections.size());
  if (!sel.prepared(model)) sel.prepare(model);
  if (static_cast<int>(state.section_lod.size()) != ns) {
    const std::vector<Level> keep = state.section_level;
    state.section_lod.assign(ns, SectionLod{});
    for (auto& m : state.simulated) m.assign(ns, 0);
    state.section_level = keep;
  }
  const bool automatic = mode == LodMode::Auto;
  if (automatic) measureSections(model, state, lod, camera, head, head_translation, sel);
  const Level fixed = mode == LodMode::Strips     ? Level::Strip
                      : mode == LodMode::Clusters ? Level::Cluster
                                                  : Level::Strand;
  LodStats st;
  for (int s = 0; s < ns; ++s) {
    SectionLod& L = state.section_lod[s];
    const Level cur = state.section_level[s];
    L.frames_at_level += 1;
    if (L.morph > 0.0f) {
      // the geomorph eases on by at most kMorphPerFrame of drawn displacement a frame (and
      // at least kMinMorphStep of the way, so it ends), and the parent fades in as it goes
      const float fastest = 1.0f / static_cast<float>(std::max(model.scene.lod.fade_frames, 1));
      const float step_len = std::min(
          L.morph, std::max(kMinMorphStep,
                            std::min(fastest, kMorphPerFrame / std::max(L.morph_size, 1e-9f))));
      L.morph_rate = step_len;
      L.morph -= step_len;
      if (L.morph < 1e-6f) L.morph = 0.0f;
      if (!L.hidden) st.max_jump = std::max(st.max_jump, step_len * L.morph_size);
      L.blend = 1.0f - L.morph;
      if (L.morph == 0.0f) L.fading = false;
    } else if (L.fading) {
      L.blend = std::min(
          1.0f, static_cast<float>(L.frames_at_level + 1) / static_cast<float>(L.fade_length + 1));
      if (L.blend >= 1.0f) L.fading = false;
    }
    const bool settling = L.fading || L.morph > 0.0f;
    Level target = cur;
    bool faded = false;   // a visible switch: one level, old level cross-faded out
    bool unseen = false;  // a switch on the hidden side: not drawn before or after
    if (!automatic) {
      L.hidden = false;
      if (cur != fixed && !settling) {
        target = step(cur, fixed > cur ? 1 : -1);
        faded = true;
      }
    } else {
      const SectionMeasure& m = sel.measures[s];
      const bool dwelt = L.frames_at_level >= lod.min_frames;
      if (m.occluded) {
        if (!L.hidden && (dwelt || cur == Level::Strip)) {
          L.hidden = true;
          L.fading = false;
          L.blend = 1.0f;
          L.morph = 0.0f;
          target = Level::Strip;
          unseen = true;
        }
      } else if (L.hidden) {
        L.hidden = false;
        target = m.wanted;
        unseen = true;
      } else if (!settling && dwelt && m.wanted != cur) {
        target = step(cur, m.wanted > cur ? 1 : -1);
        faded = true;
      }
    }
    if (L.hidden) st.hidden_sections += 1;
    if (target != cur) {
      Level at = cur;
      float jump = 0.0f;
      while (at != target) {
        if (target > at) {
          jump = std::max(jump, refineSection(model, state, s, at, head));
          at = step(at, 1);
        } else {
          jump = std::max(jump, coarsenSection(model, state, s, at, head));
          at = step(at, -1);
        }
        st.transitions += 1;
      }
      L.morph = 0.0f;
      L.fade_length = faded ? lod.fade_frames : 0;
      state.section_level[s] = target;
      L.frames_at_level = 0;
      L.fading = L.fade_length > 0;
      L.fade_from = cur;
      L.blend = L.fading ? 1.0f / static_cast<float>(L.fade_length + 1) : 1.0f;
      if (faded && target < cur) {
        // a visible coarsening: the parent is drawn where its children are (and invisible)
        // in the switch frame, then eases onto its own nodes while it fades in and the
        // children, still simulated, fade out (a geomorph; updateMorphs keeps its offsets)
        L.morph = 1.0f;
        L.morph_rate = 0.0f;
        L.morph_size = jump;
        L.fading = true;
        L.blend = 0.0f;
      } else if (!unseen) {
        st.max_jump = std::max(st.max_jump, jump);
      }
    }
    for (int l = 0; l < kLevelCount; ++l) {
      const Level lv = static_cast<Level>(l);
      state.simulated[l][s] = static_cast<std::uint8_t>(state.section_level[s] == lv ||
                                                        (L.fading && L.fade_from == lv));
    }
  }
  return st;
}

void updateMorphs(const Model& model, State& state) {
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    SectionLod& L = state.section_lod[s];
    if (L.morph <= 0.0f || !L.fading || L.fade_from <= state.section_level[s]) continue;
    const Level parent = state.section_level[s];
    const Level child = step(parent, 1);
    const SkeletonPool& pp = model.pool(parent);
    const SkeletonPool& cp = model.pool(child);
    const NodeState& pn = state.level(parent);
    const NodeState& cn = state.level(child);
    std::vector<Vec3>& off = state.morph_offset[levelIndex(parent)];
    int first = 0, end = 0;
    sectionSkeletons(model.sections[s], parent, first, end);
    float size = 0.0f;
    for (int p = first; p < end; ++p) {
      const int c0 = pp.child_begin[p], c1 = pp.child_begin[p + 1];
      if (c1 <= c0) continue;
      float total = 0.0f;
      for (int c = c0; c < c1; ++c) total += static_cast<float>(cp.weight(c));
      for (int i = 0; i < pp.nodeCount(p); ++i) {
        Vec3 mean = Vec3::Zero();
        for (int c = c0; c < c1; ++c)
          mean += static_cast<float>(cp.weight(c)) * cn.position(cp.node_offset[c] + i);
        const int q = pp.node_offset[p] + i;
        off[q] = mean / total - pn.position(q);
        size = std::max(size, off[q].norm());
      }
    }
    L.morph_size = size;
  }
}

void captureVelocities(const Model& model, const State& state, Selector& sel) {
  if (!sel.prepared(model)) sel.prepare(model);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int o = pool.node_offset[representative(model.sections[s], cur)];
    float* v = &sel.velocity_before[3 * static_cast<std::size_t>(sel.node_base[s])];
    for (int i = 0; i < model.sections[s].node_count; ++i) {
      v[3 * i + 0] = ns.vx[o + i];
      v[3 * i + 1] = ns.vy[o + i];
      v[3 * i + 2] = ns.vz[o + i];
    }
  }
}

void measureForces(const Model& model, State& state, double dt, Selector& sel) {
  const float m_over_dt = static_cast<float>(model.scene.physics.node_mass / dt);
  for (int s = 0; s < static_cast<int>(model.sections.size()); ++s) {
    SectionLod& L = state.section_lod[s];
    // a peak that decays by a tenth per frame, so a brief gust does not flip the level
    // back and forth; right after a switch the new skeletons still settle (their forces
    // are the switch's, not the hair's motion), so those frames only decay it
    L.force *= kForceHold;
    sel.measures[s].force = L.force;
    if (L.fading || L.morph > 0.0f || L.frames_at_level < 2) continue;
    const Level cur = state.section_level[s];
    const SkeletonPool& pool = model.pool(cur);
    const NodeState& ns = state.level(cur);
    const int o = pool.node_offset[representative(model.sections[s], cur)];
    const float* v = &sel.velocity_before[3 * static_cast<std::size_t>(sel.node_base[s])];
    float f2 = 0.0f;
    for (int i = 1; i < model.sections[s].node_count; ++i) {  // the root is driven, not pushed
      const float dx = ns.vx[o + i] - v[3 * i], dy = ns.vy[o + i] - v[3 * i + 1],
                  dz = ns.vz[o + i] - v[3 * i + 2];
      f2 = std::max(f2, dx * dx + dy * dy + dz * dz);
    }
    L.force = std::max(L.force, m_over_dt * std::sqrt(f2));
    sel.measures[s].force = L.force;
  }
}

}  // namespace hairlod::lod
