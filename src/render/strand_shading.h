#pragma once
// Strand points shaded on the CPU, for the CPU strand path (render/strand_raster.h): what
// strandPointColor (render/shaders/common.glsl) computes per point, lane for lane, from
// the same frame uniforms (FrameBlock, the Frame block of common.glsl) and the same opacity
// shadow maps (read back after the shadow pass, so the head and the surfaces are in them).
// On llvmpipe a compute shader did this at ~90 ns a point (its buffer reads and writes
// cost more than the shading); eight points to a vector here cost a few ns each.
//
// The maths is float, as a GPU's; pow, exp and log are polynomial (Cephes' exp2f and logf,
// relative error ~2e-7), so colours agree with GL's to within a step of 8 bits at most.
// Curves are shaded in parallel, eight points at a time; each point's colour depends on
// nothing else, so the result does not depend on the thread count.

#include <cstdint>
#include <vector>

namespace hairlod::render {

/// The Frame uniform block of common.glsl (std140: a mat4 is 4 vec4, every vec4 16 bytes);
/// the GL backend uploads it and the CPU shading reads it.
struct FrameBlock {
  float view_proj[16];
  float light_view_proj[16];
  float head_model[16];
  float camera_pos[4];
  float key_dir[4], key_color[4], fill_dir[4], fill_color[4];
  float root_color[4], tip_color[4], head_color[4];
  float bg_top[4], bg_bottom[4];
  float spec[4], params[4], shadow[4], view[4], misc[4], deep[4];
};

/// The opacity shadow maps as the shaders sample them (render/gl_shadow.h): `size`² texels,
/// `layers` layers stored four to an RGBA16F array slice, slice-major (slice, row, column,
/// layer % 4; halves as GL reads them back), followed by at least one spare value; and the
/// start map, start_size² floats (light depth where the layers start). Both are filtered
/// bilinearly and clamped to the edge, as GL_LINEAR with GL_CLAMP_TO_EDGE filters them.
struct OpacityMapsView {
  int size = 0, layers = 0;
  const std::uint16_t* maps = nullptr;
  int start_size = 0;
  const float* start = nullptr;
};

/// Per strand curve, what a point's colour reads of it (common.glsl's Curve).
struct ShadingCurve {
  float brightness = 1.0f;
  std::uint32_t flags = 0;  // bits 0-1: level (the overlay's colour)
  int first = 0, count = 0;
};

/// Point i of each curve (world position p[i], tangent t[i]; i < count) shaded as
/// strandPointColor shades it with frame `f` and, when frame shadows are on (f.params[2] >
/// 0.5), `maps`; into out[i] as packUnorm4x8 packs it (red in the low byte, alpha 255).
/// `out` is resized to `count`; points in no curve are left as they were.
void shadeStrandPoints(const FrameBlock& f, const OpacityMapsView& maps, const float* px,
                       const float* py, const float* pz, const float* tx, const float* ty,
                       const float* tz, const std::vector<ShadingCurve>& curves, int count,
                       std::vector<std::uint32_t>& out);

}  // namespace hairlod::render
