#pragma once
// HairSegments: the swept-sphere volume of every active hair segment of one frame (paper
// §5), structure of arrays, refreshed from the nodes after the dynamics.
//
//  - Strand and cluster segments are line-swept spheres: the core runs from node i to node
//    i + 1, the radius is the skeleton's thickness there (the larger of the two nodes'
//    radii: a cluster's radius is interpolated from its top to its bottom radius along it).
//  - Strip segments are rectangle-swept spheres: along the segment, across the strip by its
//    core half width at the segment's tip (stripCoreHalfWidth: to its outer clusters' centre
//    lines, carried by its node frame), swept by the thickness of the strip's clusters — "a
//    box as thick as its clusters", as wide as the strip is drawn.
//
// A segment is active when its section is simulated at its level this frame (the section's
// level, and the level it is fading from while it fades).
//
// Strands collide with other hair one by one (StrandVolumes::Each: a volume per strand
// segment) or by groups (StrandVolumes::Groups, the paper's "each strand or group of
// strands" whose volume's radius "is varied based on the thickness of a group of strands",
// §5.3): the strands of one cluster share one line-swept sphere per segment, around their
// mean nodes, as thick as their cluster. Groups keep the hair–hair cost linear in the strands (a
// cluster's worth of strands is one volume, so hair that is denser does not test more pairs per
// strand) and make a section collide alike at strands and at clusters; every strand segment still
// has its own volume against the head and body.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "collide/ssv.h"
#include "core/frames.h"
#include "core/model.h"
#include "core/state.h"

namespace hairlod::collide {

enum class StrandVolumes : std::uint8_t { Groups, Each };

struct HairSegments {
  int count = 0;
  // the core: a → b along the hair; strips also ±w across it (w ⊥ b − a, zero for lines)
  std::vector<float> ax, ay, az, bx, by, bz;
  std::vector<float> wx, wy, wz;
  std::vector<float> r;  // sphere radius, m
  // velocities of the core's ends (a strand group's: its strands' mean)
  std::vector<Vec3> va, vb;
  // axis-aligned bounds of the whole volume (core, width and radius)
  std::vector<float> lox, loy, loz, hix, hiy, hiz;
  std::vector<int> node;       // node a's index in its level's node arrays (b is node + 1)
  std::vector<int> skeleton;   // in its level's pool
  std::vector<int> section;    // owning section
  std::vector<int> index;      // segment index along its skeleton (0: the root segment)
  std::vector<float> strands;  // strands the segment stands for (its mass in strands)
  std::vector<std::uint8_t> level;
  std::vector<std::uint8_t> group;  // 1: a strand group (skeleton is the cluster; node is the
                                    //   cluster's node, the strands move with it)
  float mean_length = 0.0f;         // m, mean core length (sets the grid's cell size)
  // the strip volumes' rectangles in double (what the rectangle distances work on), kept by
  // setVolume for volumes below rects.size(): gather sizes it to its strips, which come first;
  // resize empties it (rectD then builds a rectangle where it is asked for)
  std::vector<detail::RectD> rects;
  // the active skeletons and their first segment (scratch of gather)
  struct Run {
    int level, skeleton, first, group;
  };
  std::vector<Run> runs;

  /// Every active segment of `state` in level order (strips, clusters, strands), then
  /// skeleton and node order. Reuses storage: no allocation once grown.
  void gather(const Model& model, const State& state, StrandVolumes strands_as);

  /// Sets the count (for hosts and tests that fill the arrays themselves; gather does this).
  void resize(int n);
  /// Sets segment g's volume (w = 0 for a line) and its bounds.
  void setVolume(int g, const Vec3& a, const Vec3& b, const Vec3& w, float radius);

  bool isStrip(int s) const { return level[s] == levelIndex(Level::Strip); }
  LineSSV line(int s) const { return {{ax[s], ay[s], az[s]}, {bx[s], by[s], bz[s]}, r[s]}; }
  /// A strip segment's rectangle-swept sphere (a line's as a rectangle of zero width).
  RectSSV rect(int s) const;
  /// Its core in double, detail::toRectD(rect(s)): kept by gather for the strips.
  detail::RectD rectD(int s) const {
    return s < static_cast<int>(rects.size()) ? rects[s] : detail::toRectD(rect(s));
  }
};

/// The pool whose nodes a hair volume lies on: a strand group's is its cluster's, the
/// others' their own level's.
inline const SkeletonPool& volumePool(const Model& model, bool group, int level) {
  return group ? model.pool(Level::Cluster) : model.pools[level];
}

/// The core half width of a strip at its node `node` (strip pool, the strip's rest node
/// frame): the drawn half width (SkeletonPool::half_width, out to its last cluster's edge)
/// less the radius there, so that the rectangle swept by that radius reaches the drawn edge
/// and no further: a box as wide as the clusters it stands for and as thick as one (§5.3).
inline Vec3 stripCoreHalfWidth(const SkeletonPool& strips, int node) {
  const Vec3 h = strips.half_width[node];
  const float l = h.norm(), r = strips.radius[node];
  return l > r ? Vec3(h * ((l - r) / l)) : Vec3(Vec3::Zero());
}

/// A strip's core half width at its node `node` in the world: carried by the node's frame f,
/// less its part along the segment (f.z). (collision.cpp's unit writes the same out: g++
/// contracts that unit's arithmetic differently through a call, and its results would move by
/// rounding.)
inline Vec3 stripCoreWidth(const SkeletonPool& strips, int node, const Frame& f) {
  Vec3 w = f.toWorld(stripCoreHalfWidth(strips, node));
  w -= w.dot(f.z) * f.z;
  return w;
}

/// How many strands skeleton s of `level` stands for (its mass in strands): a strip its
/// section's, a cluster its own, a strand one.
inline float strandsOf(const Model& model, Level level, int s) {
  const SkeletonPool& pool = model.pool(level);
  if (level == Level::Cluster) return float(pool.weight(s));
  if (level == Level::Strand) return 1.0f;
  const Section& sec = model.sections[pool.section[s]];
  return float(std::max(sec.strand_end - sec.strand_begin, 1));
}

/// The rectangle-swept sphere of a strip segment a → b, ±w across it (w ⊥ b − a).
RectSSV stripVolume(const Vec3& a, const Vec3& b, const Vec3& w, float radius);

/// Whether the skeletons of `level` in section `sec` are simulated this frame.
inline bool sectionSimulated(const State& state, Level level, int sec) {
  const std::vector<std::uint8_t>& mask = state.simulated[levelIndex(level)];
  return mask.empty() ? state.section_level[sec] == level : mask[sec] != 0;
}

}  // namespace hairlod::collide
