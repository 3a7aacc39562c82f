#pragma once
// The drawn geometry of one frame (paper §3.4–3.7): control points of each section's
// representation, subdivided with precomputed stencil tables, as plain arrays a renderer
// uploads (no GL here).
//
//  - Strands: each rendered strand (hybrid ones included) is its skeleton's nodes refined
//    by the four-point curve scheme (geom/subdivision_curve), with unit tangents.
//  - Clusters: a ring of lod.ring_points control points around each node, in the node's
//    frame, radius from the cluster's top to bottom radius (scaled up by the ring's Loop
//    shrinkage so the surface has that radius), refined by Loop (geom/surface).
//  - Strips: two control points per node, at the node ∓ its half width in the node frame.
//  - Depth is continuous level of detail (paper §3.7): a section gets the fewest levels
//    that make an edge along the hair at most lod.pixels_per_edge pixels long on screen,
//    up to lod.max_depth. Surfaces take one level less than curves: Loop refines across
//    the strip or tube as well as along it (four times the triangles per level), and a
//    tube a few pixels wide needs no more than its shading tangents there.
//  - A section that is fading is drawn at both levels, the new one with alpha = blend and
//    the old one with 1 − blend; a coarsened section's nodes are drawn with its geomorph.
//    Hidden sections are not drawn.

#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/state.h"
#include "geom/subdivision_curve.h"
#include "geom/surface.h"
#include "lod/camera.h"

namespace hairlod::lod {

/// Every stencil table the model's sections can need, built once.
class GeometryTables {
 public:
  void build(const Model& model);
  const geom::CurveStencils* curve(int nodes, int depth) const;
  const geom::SurfaceTable* surface(Level level, int nodes, int depth) const;
  int ringPoints() const { return ring_points_; }
  int maxDepth() const { return max_depth_; }

 private:
  int ring_points_ = 4, max_depth_ = 0;
  std::vector<geom::CurveStencils> curves_;  // [(nodes)·(max_depth+1) + depth]
  geom::SurfaceLibrary surfaces_;
};

/// One drawn strip or cluster surface.
struct SurfacePiece {
  const geom::SurfaceTable* table = nullptr;  // triangles, u, v
  int first_vertex = 0;                       // into HairGeometry's surface vertices
  int section = 0;
  int skeleton = 0;  // in the pool of `level`
  Level level = Level::Strip;
  float alpha = 1.0f;
};

/// One section's strands drawn at one alpha: curves [first_curve, first_curve + count).
struct StrandPiece {
  int first_curve = 0, curve_count = 0;
  int section = 0;
  float alpha = 1.0f;
};

/// What one section draws in a frame and where its output goes (buildGeometry's plan).
struct SectionPlan {
  int count = 0;  // drawn levels (0: hidden, 2: fading)
  Level level[2] = {Level::Strip, Level::Strip};
  float alpha[2] = {1.0f, 1.0f};
  int depth = 0;
  int curve = 0, point = 0;   // first curve and strand point
  int piece = 0, vertex = 0;  // first surface piece and vertex
  int strand_piece = 0;       // first StrandPiece
};

struct HairGeometry {
  // strand curves, one after another: points and unit tangents
  std::vector<float> px, py, pz, tx, ty, tz;
  std::vector<int> curve_first;   // (ncurve+1) first point of each curve
  std::vector<int> curve_strand;  // (ncurve) rendered strand (colour, hybrid) it draws
  std::vector<StrandPiece> strands;
  // strip and cluster surfaces: vertices (positions, tangents along the hair)
  std::vector<float> sx, sy, sz, stx, sty, stz;
  std::vector<SurfacePiece> surfaces;
  std::vector<std::uint8_t> section_depth;  // (nsection) subdivision levels used
  std::vector<SectionPlan> plans;           // (nsection) scratch of buildGeometry

  int curveCount() const { return static_cast<int>(curve_first.size()) - 1; }
  int strandPointCount() const { return curve_first.empty() ? 0 : curve_first.back(); }
  int surfaceVertexCount() const { return static_cast<int>(sx.size()); }
};

/// Subdivision levels of the curves of a section whose first-to-last-node line is
/// `pixels` long and whose skeleton has `nodes` nodes; surfaceDepth the surfaces' levels.
int subdivisionDepth(float pixels, int nodes, const LodDesc& lod);
int surfaceDepth(int curve_depth);

/// Builds the frame's geometry into `out` (reusing its storage: no allocation once the
/// arrays have grown to the frame's size). Sections are filled in parallel.
void buildGeometry(const Model& model, const State& state, const CameraView& camera,
                   const GeometryTables& tables, HairGeometry& out);

}  // namespace hairlod::lod
