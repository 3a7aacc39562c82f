#include "style/model_builder.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/error.h"
#include "core/rod_energy.h"
#include "style/grouping.h"
#include "style/head.h"
#include "style/lod_layout.h"
#include "style/rest_shape.h"
#include "style/sag_free.h"
#include "style/sample_elimination.h"
#include "style/scalp.h"

namespace hairlod::style {
namespace {

constexpr float kMaxHairReach = 10.0f;  // m

const StyleDesc& sectionStyle(const HairDesc& hair, int strip) {
  const StyleDesc* s = &hair.style;
  for (const SectionStyle& o : hair.sections)
    if (strip >= o.first_strip && strip <= o.last_strip) s = &o.style;
  return *s;
}

// appends one skeleton's arrays to a pool
void addSkeleton(SkeletonPool& pool, int section, int parent, const Vec3& root, const Vec3& normal,
                 const Vec3& tangent, int n, const Vec3* local, const float* seg_len,
                 const Vec3* positions, float radius_top, float radius_bottom) {
  pool.section.push_back(section);
  pool.parent.push_back(parent);
  pool.root_position.push_back(root);
  pool.root_normal.push_back(normal);
  pool.root_tangent.push_back(tangent);
  for (int i = 0; i < n; ++i) {
    pool.rest_direction.push_back(local[i]);
    pool.segment_length.push_back(seg_len[i]);
    pool.rest_position.push_back(positions[i]);
    const float t = n > 1 ? static_cast<float>(i) / (n - 1) : 0.0f;
    pool.radius.push_back(radius_top + (radius_bottom - radius_top) * t);
  }
  pool.node_total += n;
  pool.node_offset.push_back(pool.node_total);
  pool.skeleton_count += 1;
}

// a root for a group of roots: their mean, with the mean frame re-orthogonalised
ScalpPoint meanRoot(const std::vector<ScalpPoint>& roots, const int* idx, int count) {
  ScalpPoint m;
  Vec3 p = Vec3::Zero(), n = Vec3::Zero(), t = Vec3::Zero();
  for (int i = 0; i < count; ++i) {
    p += roots[idx[i]].position;
    n += roots[idx[i]].normal;
    t += roots[idx[i]].tangent;
  }
  p /= static_cast<float>(count);
  n.normalize();
  // exactly the mean (a little under the curved scalp): the parent is then exactly where
  // its children are on average, at rest and after every transition
  m.position = p;
  m.normal = n;
  t -= n * t.dot(n);
  m.tangent = t.squaredNorm() > 1e-12f ? Vec3(t.normalized()) : roots[idx[0]].tangent;
  return m;
}

// resamples a polyline to n points equally spaced along its length
void resample(const Vec3* p, int count, int n, Vec3* out) {
  std::vector<float> acc(static_cast<std::size_t>(count), 0.0f);
  for (int i = 1; i < count; ++i) acc[i] = acc[i - 1] + (p[i] - p[i - 1]).norm();
  const float total = acc[count - 1];
  int j = 0;
  for (int k = 0; k < n; ++k) {
    const float s = total * static_cast<float>(k) / static_cast<float>(n - 1);
    while (j + 2 < count && acc[j + 1] < s) ++j;
    const float seg = acc[j + 1] - acc[j];
    const float t = seg > 0 ? std::clamp((s - acc[j]) / seg, 0.0f, 1.0f) : 0.0f;
    out[k] = p[j] + (p[j + 1] - p[j]) * t;
  }
}

float polylineLength(const Vec3* p, int n) {
  float L = 0;
  for (int i = 1; i < n; ++i) L += (p[i] - p[i - 1]).norm();
  return L;
}

}  // namespace

void setMasses(SkeletonPool& pool, float linear_density) {
  pool.node_mass.assign(static_cast<std::size_t>(pool.node_total), 0.0f);
  for (int s = 0; s < pool.skeleton_count; ++s) {
    const int o = pool.node_offset[s], n = pool.nodeCount(s);
    for (int i = 0; i < n; ++i) {
      const float before = i > 0 ? pool.segment_length[o + i - 1] : 0.0f;
      const float after = i + 1 < n ? pool.segment_length[o + i] : 0.0f;
      pool.node_mass[o + i] = linear_density * 0.5f * (before + after);
    }
  }
}

void buildBlocks(SkeletonPool& pool) {
  if (pool.node_mass.size() != static_cast<std::size_t>(pool.node_total))
    throw std::logic_error("buildBlocks: setMasses first");
  std::vector<int> order(static_cast<std::size_t>(pool.skeleton_count));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return pool.nodeCount(a) < pool.nodeCount(b); });
  pool.block_skeleton.clear();
  pool.block_lanes.clear();
  pool.block_consts.clear();
  pool.block_consts_offset.clear();
  pool.min_segment_length = 0.0f;
  pool.max_bend_stiffening = pool.max_root_stiffening = 1.0f;
  for (int s = 0; s < pool.skeleton_count; ++s)
    for (int i = pool.node_offset[s]; i + 1 < pool.node_offset[s + 1]; ++i) {
      // a joint's stiffness at its rest in angle terms over the parameter's: c·s² (1 but for
      // the clamp, rod::restStiffnessFactor)
      const Vec3& r = pool.rest_direction[i];
      const float f = 2.0f / std::max(1.0f + r.z(), kTransportMinDen);
      float& m = i == pool.node_offset[s] ? pool.max_root_stiffening : pool.max_bend_stiffening;
      m = std::max(m, rod::restStiffnessFactor(r) * f * f);
    }
  for (int s = 0; s < pool.skeleton_count; ++s)
    for (int i = pool.node_offset[s]; i + 1 < pool.node_offset[s + 1]; ++i)
      if (pool.min_segment_length == 0.0f || pool.segment_length[i] < pool.min_segment_length)
        pool.min_segment_length = pool.segment_length[i];
  for (std::size_t i = 0; i < order.size();) {
    const int n = pool.nodeCount(order[i]);
    std::size_t j = i;
    while (j < order.size() && j - i < static_cast<std::size_t>(kLanes) &&
           pool.nodeCount(order[j]) == n)
      ++j;
    for (int l = 0; l < kLanes; ++l)
      pool.block_skeleton.push_back(order[i + std::min<std::size_t>(l, j - i - 1)]);
    pool.block_lanes.push_back(static_cast<int>(j - i));
    // the block's joints, lengths and masses, laid out as the dynamics kernel loads them
    pool.block_consts_offset.push_back(static_cast<int>(pool.block_consts.size()));
    const int* lanes = &pool.block_skeleton[pool.block_skeleton.size() - kLanes];
    for (int node = 0; node < n; ++node)
      for (int comp = 0; comp < kBlockConsts; ++comp)
        for (int l = 0; l < kLanes; ++l) {
          const int k = pool.node_offset[lanes[l]] + node;
          float value = 0.0f;
          if (comp < 3)
            value = (pool.rest_target.empty() ? rod::bendOf(pool.rest_direction[k])
                                              : pool.rest_target[k])[comp];
          else if (comp == 3)
            value = pool.segment_length[k];
          else if (comp < 7)
            value = rod::azimuthDirection(pool.rest_direction[k], node == 0)[comp - 4];
          else if (comp == 7)
            value = pool.node_mass[k];
          else
            value = rod::restStiffnessFactor(pool.rest_direction[k]);
          pool.block_consts.push_back(value);
        }
    i = j;
  }
}

Model buildModel(const SceneDesc& scene, const TriangleMesh* head_obj, const HairCurves* rest,
                 const TriangleMesh* body_obj) {
  Model model;
  model.scene = scene;
  const HairDesc& hair = scene.hair;
  const std::string file = scene.source.empty() ? std::string("<built-in scene>") : scene.source;
  model.head = buildHead(scene.head, head_obj, scene.body, body_obj);
  const Head& head = model.head;

  // roots: blue noise over the scalp, or the first points of the rest curves
  std::vector<ScalpPoint> roots;
  std::vector<std::vector<Vec3>> curves;  // per root, rest polyline (from a file)
  std::vector<float> curve_length;        // per root, its arc length
  if (rest) {
    const double s = scene.hair.file_scale;
    const Vec3d r = scene.hair.file_rotation_deg.cast<double>() * (kPi / 180.0);
    const Mat3 R =
        (Eigen::AngleAxisd(r.z(), Vec3d::UnitZ()) * Eigen::AngleAxisd(r.y(), Vec3d::UnitY()) *
         Eigen::AngleAxisd(r.x(), Vec3d::UnitX()))
            .toRotationMatrix()
            .cast<float>();
    std::vector<Vec3> first;
    for (int c = 0; c < rest->curveCount(); ++c) {
      if (rest->curvePointCount(c) < 2) continue;
      std::vector<Vec3> pts;
      for (std::uint32_t i = rest->point_offset[c]; i < rest->point_offset[c + 1]; ++i) {
        pts.push_back(R * (rest->points[i] * static_cast<float>(s)) + hair.file_offset);
        // a hairstyle lies within a few metres of its head (after hair.file_scale)
        if (!((pts.back() - head.ellipsoid_center).norm() < kMaxHairReach))
          throw InputError(hair.file,
                           "point " + std::to_string(i) + " of curve " + std::to_string(c),
                           "expected a point within 10 m of the head after hair.file_scale, "
                           "rotation and offset");
      }
      if (!(polylineLength(pts.data(), static_cast<int>(pts.size())) > 1e-5f)) continue;
      first.push_back(pts[0]);
      curves.push_back(std::move(pts));
    }
    if (curves.empty())
      throw InputError(hair.file, "curves",
                       "expected at least one curve of 2 or more distinct points");
    std::vector<int> keep(curves.size());
    std::iota(keep.begin(), keep.end(), 0);
    if (static_cast<int>(curves.size()) > hair.strands) {
      // scalp area for the spacing bound: roots on a sphere patch, estimated from bounds
      Vec3 lo = first[0], hi = first[0];
      for (const Vec3& p : first) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      const Vec3 ext = hi - lo;
      const double area = 2.0 * (ext.x() * ext.y() + ext.y() * ext.z() + ext.z() * ext.x()) / 2.0;
      keep = eliminateSamples(first, hair.strands, std::max(area, 1e-6));
    }
    std::vector<std::vector<Vec3>> chosen;
    for (int k : keep) {
      ScalpPoint sp;
      const std::vector<Vec3>& pts = curves[k];
      sp.position = pts[0];
      const Vec3 g = (pts[0] - head.ellipsoid_center)
                         .cwiseQuotient(head.ellipsoid_radii.cwiseProduct(head.ellipsoid_radii));
      sp.normal = g.squaredNorm() > 0 ? Vec3(g.normalized()) : Vec3::UnitY();
      const Vec3 d = pts[1] - pts[0];
      Vec3 t = d - sp.normal * d.dot(sp.normal);
      // a first segment within ~0.6° of the normal gives no usable direction
      if (t.squaredNorm() > 1e-4f * d.squaredNorm()) {
        t.normalize();
        t -= sp.normal * t.dot(sp.normal);
        sp.tangent = t.normalized();
      } else {
        sp.tangent = combDirection(head, sp.position, sp.normal);
      }
      scalpCoordinates(head, sp.position, sp.s, sp.azimuth);
      roots.push_back(sp);
      chosen.push_back(curves[k]);
    }
    curves = std::move(chosen);
    curve_length.reserve(curves.size());
    for (const auto& c : curves)
      curve_length.push_back(polylineLength(c.data(), static_cast<int>(c.size())));
  } else {
    try {
      roots = sampleRoots(head, scene.head, hair.strands, scene.seed);
    } catch (const std::exception& e) {
      throw InputError(file, "head", e.what());
    }
  }
  const int nstrand = static_cast<int>(roots.size());
  if (static_cast<long long>(hair.strips) * hair.clusters_per_strip > nstrand)
    throw InputError(
        file, "hair.strips",
        "expected strips × clusters_per_strip ≤ strands (" + std::to_string(nstrand) + ")");
  const Grouping g = groupStrands(roots, hair.strips, hair.clusters_per_strip);

  // layer: 1 at the parting, 0 at the farthest root
  float smax = 1e-3f;
  for (const ScalpPoint& r : roots) smax = std::max(smax, r.s);

  SkeletonPool& strips = model.pools[levelIndex(Level::Strip)];
  SkeletonPool& clusters = model.pools[levelIndex(Level::Cluster)];
  SkeletonPool& strands = model.pools[levelIndex(Level::Strand)];
  for (SkeletonPool* p : {&strips, &clusters, &strands}) p->node_offset.assign(1, 0);

  std::mt19937 rng(scene.seed * 2654435761u + 17u);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<Vec3> local(kMaxNodes), pos(kMaxNodes), mean(kMaxNodes), tmp(kMaxNodes);
  std::vector<float> len(kMaxNodes);
  const int nsec = g.stripCount();
  float ylo = 1e9f, yhi = -1e9f;
  for (int sec = 0; sec < nsec; ++sec) {
    const StyleDesc& style = sectionStyle(hair, sec);
    Section S;
    S.strip = sec;
    S.ring = g.strip_ring[sec];
    S.style = style;
    S.cluster_begin = g.strip_begin[sec];
    S.cluster_end = g.strip_begin[sec + 1];
    S.strand_begin = g.cluster_begin[S.cluster_begin];
    S.strand_end = g.cluster_begin[S.cluster_end];
    // node count: from the style, or from the section's rest curves (by the style's rule on
    // the longest, or by their own detail: hair.file_nodes)
    float length = style.length;
    int detail = 0;
    if (rest) {
      length = 0;
      for (int s = S.strand_begin; s < S.strand_end; ++s) {
        const auto& c = curves[g.strand_root[s]];
        const int points = static_cast<int>(c.size());
        length = std::max(length, curve_length[g.strand_root[s]]);
        S.file_points = std::max(S.file_points, points);
        if (hair.file_nodes == HairDesc::FileNodes::Detail)
          detail = std::max(
              detail, nodeCountForCurve(c.data(), points, style, hair.min_nodes, hair.max_nodes));
      }
    }
    const int n = detail > 0 ? detail : nodeCountFor(style, length, hair.min_nodes, hair.max_nodes);
    S.node_count = n;

    // strands
    const float cr0 = hair.cluster_radius_top, cr1 = hair.cluster_radius_bottom;
    for (int c = S.cluster_begin; c < S.cluster_end; ++c) {
      for (int s = g.cluster_begin[c]; s < g.cluster_begin[c + 1]; ++s) {
        const ScalpPoint& r = roots[g.strand_root[s]];
        const float layer = 1.0f - r.s / smax;
        if (rest) {
          const auto& cv = curves[g.strand_root[s]];
          resample(cv.data(), static_cast<int>(cv.size()), n, pos.data());
          S.arc_kept =
              std::min(S.arc_kept, polylineLength(pos.data(), n) / curve_length[g.strand_root[s]]);
          localDirections(pos.data(), n, r.normal, r.tangent, local.data());
          for (int i = 0; i + 1 < n; ++i) len[i] = (pos[i + 1] - pos[i]).norm();
          len[n - 1] = 0;
        } else {
          const float L = style.length * (1.0f + style.length_variation * (2.0f * u01(rng) - 1.0f));
          styledShape(head, scene.physics, style, r.position, r.normal, r.tangent, n, L, layer,
                      &rng, local.data(), len.data(), pos.data());
        }
        addSkeleton(strands, sec, c, r.position, r.normal, r.tangent, n, local.data(), len.data(),
                    pos.data(), hair.strand_radius, hair.strand_radius);
        model.strand_color_jitter.push_back(0.85f + 0.3f * u01(rng));
      }
    }
    // clusters, then the strip: a skeleton at the middle of its children
    auto addParent = [&](SkeletonPool& pool, int parent, int first_strand, int end_strand, float r0,
                         float r1) {
      const int count = end_strand - first_strand;
      const ScalpPoint m = meanRoot(roots, &g.strand_root[first_strand], count);
      // node-wise mean of the children's rest shapes, moved onto this root: the parent is
      // then exactly where its children are on average, so a switch keeps the hair's mass
      // where it was (and a strip moves like the mean of its strands)
      std::fill(mean.begin(), mean.begin() + n, Vec3::Zero());
      for (int s = first_strand; s < end_strand; ++s) {
        const int o = strands.node_offset[s];
        for (int i = 0; i < n; ++i)
          mean[i] += strands.rest_position[o + i] - strands.root_position[s];
      }
      for (int i = 0; i < n; ++i) pos[i] = m.position + mean[i] / static_cast<float>(count);
      localDirections(pos.data(), n, m.normal, m.tangent, local.data());
      for (int i = 0; i + 1 < n; ++i) len[i] = (pos[i + 1] - pos[i]).norm();
      len[n - 1] = 0;
      addSkeleton(pool, sec, parent, m.position, m.normal, m.tangent, n, local.data(), len.data(),
                  pos.data(), r0, r1);
      return m;
    };
    for (int c = S.cluster_begin; c < S.cluster_end; ++c)
      addParent(clusters, sec, g.cluster_begin[c], g.cluster_begin[c + 1], cr0, cr1);
    const ScalpPoint sm = addParent(strips, -1, S.strand_begin, S.strand_end, cr0, cr1);
    S.width_direction = sm.normal.cross(sm.tangent).normalized();
    ylo = std::min(ylo, sm.position.y());
    yhi = std::max(yhi, sm.position.y());
    model.sections.push_back(S);
  }
  for (Section& S : model.sections)
    S.root_height = yhi > ylo ? (strips.root_position[S.strip].y() - ylo) / (yhi - ylo) : 1.0f;
  for (int li = 0; li < kLevelCount; ++li) {
    SkeletonPool& p = model.pools[li];
    setMasses(p, scene.physics.hair_linear_density);
    if (scene.physics.sag_free) {
      const SagFreeStats st =
          solveSagFree(p, scene.physics, scene.physics.gravity, scene.physics.sag_free_limit,
                       headSupport(model.head, scene.physics));
      Model::SagFree& out = model.sag_free[li];
      out.capped = st.capped;
      out.supported = st.supported;
      out.joints = st.joints;
      out.max_target_change = st.max_target_change;
      out.mean_target_change = st.mean_target_change;
    }
    buildBlocks(p);
  }
  buildLodLayout(model, scene.seed);
  return model;
}

}  // namespace hairlod::style
