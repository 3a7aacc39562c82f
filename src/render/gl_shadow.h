#pragma once
// Opacity shadow maps (Kim & Neumann 2001) from the key light: `layers` slices along the
// light through the hair's depth, stored four per RGBA16F slice of a 2D array texture and
// all filled in one additive pass (one colour attachment per array slice, at most 8, so
// at most 32 layers). The light's orthographic frustum is fitted each frame to the hair
// and head across, and to the hair alone in depth: the layers are spent on the hair, and
// anything nearer the light (the head, say) counts in every layer.

#include <epoxy/gl.h>

#include <Eigen/Core>

#include "render/draw_list.h"

namespace hairlod::render {

class OpacityShadowMap {
 public:
  /// Textures and framebuffer for `size`² texels and `layers` (8..32) layers.
  void create(int size, int layers);
  void destroy();
  /// Fits the light frustum to the list's bounds; returns world → light clip.
  Eigen::Matrix4f fit(const DrawList& list);
  /// Binds the framebuffer for the additive pass (viewport, draw buffers, cleared).
  void beginPass() const;
  GLuint texture() const { return texture_; }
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
  GLuint texture_ = 0, fbo_ = 0;
  int size_ = 0, layers_ = 0, slices_ = 0;
  float texel_m_ = 0.0f, depth_m_ = 0.0f;
};

}  // namespace hairlod::render
