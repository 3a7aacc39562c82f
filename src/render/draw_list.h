#pragma once
// The draw list (paper §6): what one frame draws, as plain data and no graphics API,
// built from Model + State + the frame's lod::HairGeometry. The GL backend
// (gl_renderer) uploads and draws it; a viewer or an engine could draw the same list.
//
// Per section the geometry says which levels are drawn and with which alpha (a fading
// section draws its new level with alpha = blend and the old one with 1 − blend). The
// list adds, per strand curve and per strip or cluster surface piece:
//  - colour: the strand's brightness (the model's per-strand jitter), the level's overlay
//    colour when the overlay is on;
//  - alpha and whether the piece is the old level of a cross-fade (the backend gives old
//    and new level complementary MSAA samples, so the fade neither darkens nor brightens);
//  - for the opacity shadow maps, how many strands a piece stands for per metre across it,
//    so clusters and strips cast as much shadow as the strands they replace.

#include <cstdint>
#include <vector>

#include "core/hair_curves.h"
#include "core/model.h"
#include "core/scene.h"
#include "core/state.h"
#include "lod/camera.h"
#include "lod/geometry.h"

namespace hairlod::render {

/// Per-item flags (bits).
enum DrawFlags : std::uint32_t {
  kFlagLevelMask = 3u,  // Level (0 strip, 1 cluster, 2 strand)
  kFlagFadingOut = 4u,  // the old level of a cross-fade: covers samples from the top down
};

struct Light {
  Vec3 direction{0, 1, 0};  // unit, from the scene toward the light
  Vec3 color{1, 1, 1};      // colour × intensity
};

struct DrawList {
  const lod::HairGeometry* geometry = nullptr;  // curves and surfaces (not owned)
  // per strand curve (geometry->curveCount())
  std::vector<float> curve_brightness;  // colour factor (per-strand variation)
  std::vector<float> curve_alpha;       // cross-fade weight, 1 when not fading
  std::vector<std::uint32_t> curve_flags;
  // per surface piece (geometry->surfaces.size())
  std::vector<float> piece_alpha;
  std::vector<std::uint32_t> piece_flags;
  std::vector<float> piece_strands;       // strands the piece stands for
  std::vector<float> piece_width;         // m, mean width across (a cluster: its diameter)
  std::vector<std::uint8_t> piece_sides;  // surfaces a light ray crosses: tube 2, strip 1
  // the head, a lit mesh that receives hair shadows (not owned)
  const TriangleMesh* head = nullptr;
  Mat3 head_rotation = Mat3::Identity();  // head frame → world
  Vec3 head_translation = Vec3::Zero();
  // view and lights
  lod::CameraView camera;
  Light key, fill;  // the key light casts the opacity shadows
  float ambient = 0.1f;
  // world bounds of the hair and of the head (the light's frustum is fitted to them)
  Vec3 hair_lo = Vec3::Zero(), hair_hi = Vec3::Zero();
  Vec3 head_lo = Vec3::Zero(), head_hi = Vec3::Zero();
  // colours (linear RGB)
  Vec3 root_color{0.35f, 0.22f, 0.12f}, tip_color{0.55f, 0.38f, 0.22f};
  Vec3 head_color{0.72f, 0.52f, 0.42f};
  Vec3 background_top{0.3f, 0.3f, 0.3f}, background_bottom{0.1f, 0.1f, 0.1f};
  bool overlay = false;  // tint by level (overlayColor)

  int curveCount() const { return static_cast<int>(curve_alpha.size()); }
  int pieceCount() const { return static_cast<int>(piece_alpha.size()); }
};

/// World → clip coordinates of `camera` (GL's conventions: the camera looks down −z, depth
/// −1 at the near plane and 1 at the far one).
Eigen::Matrix4f viewProjection(const lod::CameraView& camera);

/// The overlay colour of a level: strip red, cluster green, strand blue.
Vec3 overlayColor(Level level);

/// Fills `out` for the frame's geometry `g` (built by lod::buildGeometry from the same
/// model and state, or by curvesGeometry from a cache), seen by `camera`. Reuses out's
/// storage: no allocation once its arrays have grown. `out` keeps pointers to g and
/// model.head.mesh.
void buildDrawList(const Model& model, const State& state, const lod::HairGeometry& g,
                   const lod::CameraView& camera, DrawList& out);

/// Geometry of cached strand curves (a .hair frame: one curve per rendered strand, each of
/// its skeleton's node count): each curve refined by the four-point scheme at the depth
/// its screen length asks for (lod::subdivisionDepth), with tangents; one StrandPiece.
void curvesGeometry(const HairCurves& curves, const lod::CameraView& camera, const LodDesc& lod,
                    lod::HairGeometry& out);

/// A state that is `t` of the way from `a` to `b` (same model): node positions of every
/// level and the head pose interpolated (rotation by quaternion slerp), everything else
/// from `b`. For motion blur: sub-frames between two simulated frames. Reuses out.
void interpolateState(const State& a, const State& b, float t, State& out);

}  // namespace hairlod::render
