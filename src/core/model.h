#pragma once
// Model: everything fixed after load (head, sections, skeleton rest shapes, parameters).
// Built once by style::buildModel from a SceneDesc; never changed by step().

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/scene.h"
#include "core/types.h"

namespace hairlod {

/// Lanes of one dynamics block: skeletons with the same node count are integrated
/// kLanes at a time, node-major, so the node loop vectorises across skeletons.
constexpr int kLanes = 16;
/// Upper bound on nodes per skeleton (scene hair.max_nodes is checked against it).
constexpr int kMaxNodes = 64;
/// Parallel transport of a frame axis from direction z to d divides by 1 + z·d; it is
/// clamped here (a bend of about 160°) so that a hair folded back on itself stays finite.
constexpr float kTransportMinDen = 0.05f;
/// Floats per node and lane in SkeletonPool::block_consts.
constexpr int kBlockConsts = 9;

/// Every skeleton of one level of detail, structure-of-arrays.
/// A skeleton's nodes are node_offset[s] .. node_offset[s+1]-1; node 0 is the root.
struct SkeletonPool {
  int skeleton_count = 0;
  int node_total = 0;
  std::vector<int> node_offset;       // (nskel+1) first node of each skeleton
  std::vector<int> section;           // (nskel) owning section
  std::vector<int> parent;            // (nskel) skeleton one level coarser; -1 for strips
  std::vector<Vec3> root_position;    // (nskel) root on the scalp, head frame
  std::vector<Vec3> root_normal;      // (nskel) scalp normal at the root, head frame
  std::vector<Vec3> root_tangent;     // (nskel) combing direction, unit, ⊥ root_normal
  std::vector<float> segment_length;  // (nnode) length of segment i (node i → i+1); 0 at tip
  std::vector<Vec3> rest_direction;   // (nnode) unit rest direction of segment i in the frame
                                      //   of segment i-1 (x: carried normal, y: d×x, z: d);
                                      //   for i = 0 the root frame (tangent, n×t, normal)
  std::vector<Vec3> rest_target;    // (nnode) the springs' rest bend κ̄ of joint i, (κx, κy, 0)
                                    //   in the same frame (core/rod_energy.h): rest_direction's,
                                    //   or where the styled shape hangs still under gravity
                                    //   (sag-free). Empty: rest_direction's
  std::vector<float> node_mass;     // (nnode) kg: hair_linear_density × half of each segment
                                    //   at the node
  std::vector<Vec3> rest_position;  // (nnode) rest shape, head frame
  std::vector<float> radius;        // (nnode) thickness radius at each node, m
  float min_segment_length = 0.0f;  // shortest segment (sets the stable time step)
  float max_bend_stiffening = 1.0f;  // largest (2/(1 + a_z))² of a rest direction: a joint bent
                                     //   by φ is stiffer by 1/cos⁴(φ/2) (core/rod_energy.h);
                                     //   the root joint's counted apart
  float max_root_stiffening = 1.0f;  // the same over the root joints
  // level of detail (frames: core/frames.h, on the rest shape with the unturned root frame)
  std::vector<int> child_begin;         // (nskel+1) strips, clusters: children are skeletons
                                        //   [child_begin[s], child_begin[s+1]) one level finer
  std::vector<Vec3> parent_offset;      // (nnode) clusters, strands: rest position minus the
                                        //   parent's node, in the parent's rest node frame
  std::vector<Vec3> child_mean_offset;  // (nnode) strips, clusters: mean parent_offset of the
                                        //   children at each node
  std::vector<Vec3> half_width;         // (nnode) strips: half the strip across (to the edge of
                                        //   its last cluster), in the strip's rest node frame
  // dynamics blocks
  std::vector<int> block_skeleton;       // (nblock*kLanes) skeleton per lane; pad lanes repeat
  std::vector<int> block_lanes;          // (nblock) live lanes in each block
  std::vector<int> block_consts_offset;  // (nblock) first float of each block in block_consts
  std::vector<float> block_consts;  // per block, node-major: [node][κ̄x, κ̄y, 0, length, qx,
                                    //   qy, 0, mass, c][lane] (kLanes lanes; κ̄ the rest bend,
                                    //   q the azimuthal direction, c the joint's rest
                                    //   stiffness factor, rod::restStiffnessFactor): what the
                                    //   kernel reads

  int nodeCount(int s) const { return node_offset[s + 1] - node_offset[s]; }
  /// How many strands skeleton s stands for in its parent's mean: a cluster its strands,
  /// a strand 1. (A strip is the mean of its strands, so of its clusters weighted so.)
  int weight(int s) const {
    return child_begin.empty() ? 1 : std::max(child_begin[s + 1] - child_begin[s], 1);
  }
  int blockCount() const { return static_cast<int>(block_lanes.size()); }
};

/// One strip's worth of hair (paper: a section): 1 strip, k clusters and their strands.
struct Section {
  int strip = 0;          // skeleton in the strip pool
  int cluster_begin = 0;  // clusters [begin, end) in the cluster pool
  int cluster_end = 0;
  int strand_begin = 0;  // strands [begin, end) in the strand pool
  int strand_end = 0;
  int node_count = 0;             // every skeleton of the section has this many nodes
  int ring = 0;                   // row of strips on the scalp the section lies in
  int file_points = 0;            // from a .hair file: the most points of its curves (else 0)
  float arc_kept = 1.0f;          // from a .hair file: the least arc length its strands keep
                                  //   after resampling onto node_count nodes, / the file's
  float root_height = 0.0f;       // 0 at the lowest root of the head, 1 at the highest
  Vec3 width_direction{1, 0, 0};  // head frame, across the strip at its root
  StyleDesc style;
};

struct Head {
  TriangleMesh mesh;               // head frame, metres
  TriangleMesh body;               // optional body under the head (empty: none), metres, in the
                                   //   world frame at rest: it follows the head's translation
                                   //   but not its rotation (the head turns on the neck, the
                                   //   shoulders stay level)
  Vec3 ellipsoid_center{0, 0, 0};  // inner collision ellipsoid, head frame
  Vec3 ellipsoid_radii{0.07f, 0.08f, 0.09f};
  Vec3 part_direction{0, 0, 1};  // from ellipsoid centre to the parting point
};

/// A number no model made before in this process has (from 1).
std::uint64_t newModelId();

struct Model {
  // this model's, new for each Model made (a copy has the original's: the same contents; a
  // copy then changed should take newModelId()): what the caches kept for a model between
  // frames (sim::Stepper) are keyed on, since a model assigned over another has its address
  std::uint64_t id = newModelId();
  SceneDesc scene;  // the parameters it was built from
  Head head;
  std::array<SkeletonPool, kLevelCount> pools;  // indexed by levelIndex(Level)
  std::vector<Section> sections;
  std::vector<float> strand_color_jitter;  // (nstrand) brightness factor per strand
  // hybrid (paper §3.7): each strand skeleton drives `hybrid` rendered strands; rendered
  // strand r follows skeleton r / hybrid, offset in its node frames' x, y by hybrid_offset[r]
  // (zero for the skeleton's own strand, r % hybrid == 0)
  int hybrid = 1;
  std::vector<Vec2> hybrid_offset;         // (nstrand·hybrid)
  std::vector<float> hybrid_color_jitter;  // (nstrand·hybrid) brightness factor

  // what sag-free styling did at each level (physics.sag_free; style/sag_free.h)
  struct SagFree {
    int capped = 0;     // joints that could not hold all their share
    int supported = 0;  // nodes the head holds a part of
    int joints = 0;
    float max_target_change = 0;  // largest |ρ − r| of a joint
    float mean_target_change = 0;
  };
  std::array<SagFree, kLevelCount> sag_free{};

  const SkeletonPool& pool(Level l) const { return pools[levelIndex(l)]; }
  int strandCount() const { return pools[levelIndex(Level::Strand)].skeleton_count; }
  int clusterCount() const { return pools[levelIndex(Level::Cluster)].skeleton_count; }
  int stripCount() const { return pools[levelIndex(Level::Strip)].skeleton_count; }
  int renderedStrandCount() const { return strandCount() * hybrid; }
  /// Bytes held by the model's arrays (for `hairlod info`).
  std::size_t memoryBytes() const;
};

}  // namespace hairlod
