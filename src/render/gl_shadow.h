#pragma once
// Opacity shadow maps (Kim & Neumann 2001) from the key light: `layers` slices along the
// light through the hair's depth, stored four per RGBA16F slice of a 2D array texture and
// all filled in one additive pass (one colour attachment per array slice, at most 8, so
// at most 32 layers). The light's orthographic frustum is fitted each frame to the hair
// and head across, and to the hair alone in depth: the layers are spent on the hair, and
// anything nearer the light (the head, say) counts in every layer.
//
// The layers start where the hair starts, texel by texel, as in deep opacity maps (Yuksel &
// Keyser 2008): a start map (size / 2 texels across) holds the depth of the hair nearest
// the light, the least over the frame's drawn points in each texel and its eight
// neighbours, so that it never lies behind hair drawn there. Layer boundaries lie behind
// that start at depths growing with the square of their index (the first 1/layers² of the
// hair's depth, ~2 mm for 16 layers on a long head of hair; the last ones a few cm), so the
// fine layers fall where light enters the hair. Fixed layers through the whole depth
// (Kim & Neumann's) put the hair on the lit crown, ~1 cm deep, into one 3 cm layer: all of
// it then read the opacity of all of it and the crown came out dark. Built on the CPU from
// the geometry's points (no extra pass).
//
// The strands' opacity is added on the CPU too (addStrands): each segment of the shadow
// lines is stepped texel by texel as GL steps a one-pixel line (a texel per column of its
// major axis) and adds its opacity to the layer its depth falls in; a sum over the layers
// then gives each map everything in front of its boundary. llvmpipe rasterised those
// lines into four render targets at ~80 ms a frame for the default head; this is a few ms.
// The head and the strip and cluster surfaces are still drawn by GL, additively on top
// (beginPass(false)).

#include <epoxy/gl.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "render/draw_list.h"
#include "render/strand_shading.h"

namespace hairlod::render {

class OpacityShadowMap {
 public:
  /// Textures and framebuffer for `size`² texels and `layers` (8..32) layers.
  void create(int size, int layers);
  void destroy();
  /// Fits the light frustum to the list's bounds; returns world → light clip.
  Eigen::Matrix4f fit(const DrawList& list);
  /// The start of the layers: the depth (light clip z in [0, 1]) of the geometry's points
  /// nearest the light per coarse texel, dilated by a texel, uploaded to startTexture().
  void buildStart(const lod::HairGeometry& geometry, const Eigen::Matrix4f& light);
  /// The strands' opacity, after buildStart of the same geometry (whose projection of the
  /// strand points it reuses): segment i joins points pairs[2i] and pairs[2i + 1] of the
  /// geometry's curves and adds opacity[i] to each texel it crosses, in the layer its depth
  /// falls in. Uploads the maps (zero where no segment is), which beginPass(false) then
  /// keeps. Rows of the map are filled in parallel, each by one task in segment order, so
  /// the sums do not depend on the thread count.
  void addStrands(const lod::HairGeometry& geometry, const std::vector<std::uint32_t>& pairs,
                  const std::vector<float>& opacity);
  /// The maps as the shadow pass left them (the strands, the head and the surfaces), read
  /// back from GL, and the start map: for shading on the CPU (render/strand_shading.h). The
  /// view holds until the next readBack.
  OpacityMapsView readBack();
  /// Binds the framebuffer for the additive pass (viewport, draw buffers); `clear` zeroes
  /// the maps first, otherwise they keep what addStrands uploaded.
  void beginPass(bool clear) const;
  GLuint texture() const { return texture_; }
  GLuint startTexture() const { return start_; }
  int layers() const { return layers_; }
  int size() const { return size_; }
  /// Array slices (four layers each) that `layers` layers take.
  static int slicesFor(int layers);
  /// What the opacity a strand adds to a texel it crosses is multiplied by: size / 1024,
  /// since a wider texel is crossed by proportionally more strands (scene strand_opacity
  /// is per texel of a 1024² map).
  float opacityScale() const { return static_cast<float>(size_) / 1024.0f; }
  float texelSize() const { return texel_m_; }   // m across one texel, after fit()
  float depthRange() const { return depth_m_; }  // m the layers span, after fit()

 private:
  GLuint texture_ = 0, fbo_ = 0, start_ = 0;
  int size_ = 0, layers_ = 0, slices_ = 0, start_size_ = 0;
  std::vector<float> nearest_, start_texels_;  // (start_size²) before and after dilation
  // points in light map texel coordinates and depth (clamped to [0, 1], as GL_DEPTH_CLAMP
  // does), in parallel into pu_, pv_, pd_
  void project(const Eigen::Matrix4f& light, const float* x, const float* y, const float* z,
               std::size_t count);
  // pu_, pv_, pd_: the strand points projected (buildStart, kept for addStrands); the segments of
  // each band of rows (counting sort), as the bands read them; for one group of rows at a time
  // (uploaded before the next, so the scratch does not grow with the map): the layers' start
  // per texel, opacity per texel and layer (texel-major) and the maps as uploaded (RGBA16F
  // slices)
  std::vector<float> pu_, pv_, pd_, start_full_;
  struct BandSegment {
    float u[2], v[2], d[2];  // its ends in texels and light depth
    float opacity;
  };
  std::vector<int> band_first_, band_counts_;
  std::vector<BandSegment> band_segments_;
  std::vector<float> bins_;
  std::vector<std::uint16_t> half_, readback_;
  float texel_m_ = 0.0f, depth_m_ = 0.0f;
};

}  // namespace hairlod::render
