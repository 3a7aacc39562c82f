#pragma once
// The OpenGL backend (paper §6): draws a DrawList into an image.
//
// Passes of one frame:
//  1. opacity shadow maps from the key light (gl_shadow: Kim & Neumann 2001): the strands'
//     opacity summed into the layers on the CPU, then the head and the surfaces added in
//     one additive GL pass (all layers at once);
//  2. the main pass into a multisampled framebuffer: background gradient, the head (lit,
//     receiving hair shadows), strip and cluster surfaces (strand texture), strands (lines,
//     or ribbons wider than a pixel); Kajiya–Kay shading; transparency (surface alpha and
//     cross-fades) as MSAA coverage, so nothing needs sorting;
//  3. MSAA resolve; with motion blur, sub-frames are accumulated before the read-back.
// On a software GL (llvmpipe) the strands are drawn on the CPU instead (StrandRasterizer,
// RenderDesc::strand_raster): the main pass leaves them out, the points are shaded on the
// CPU as the strand shader shades them (render/strand_shading.h, with the opacity maps read
// back), and they are rasterised by GL's multisample rules into the resolved image read
// back with its depth.
// Buffers grow to the largest frame and are reused; what depends only on the layout of
// the geometry (indices, curve and piece ids, texture coordinates) is rebuilt only when
// the layout changes.

#include <memory>

#include "core/scene.h"
#include "render/draw_list.h"
#include "render/gl_context.h"
#include "render/image.h"

namespace hairlod::render {

/// Per-part times of a frame. GL runs asynchronously, so by default a pass's time is what
/// issuing it cost and the read-back waits for the rest; with synchronous timings
/// (setSynchronousTimings) every part ends in glFinish, so each is what the part costs.
struct RenderTimings {
  double upload_ms = 0.0;         // CPU: copying the frame's buffers to GL
  double shadow_ms = 0.0;         // the shadow pass
  double draw_ms = 0.0;           // the main pass
  double resolve_ms = 0.0;        // the MSAA resolve (and motion-blur accumulation)
  double readback_ms = 0.0;       // waiting for the frame and reading it back
  double strand_raster_ms = 0.0;  // the CPU strand path: shading, read-backs and raster
  int strand_segments = 0, surface_triangles = 0;  // drawn in the main pass
};

class GlRenderer {
 public:
  /// A renderer of width × height (each 1..16384) pixels with the scene's render settings.
  /// The context must be current. Throws RenderError (bad size, no framebuffer, shaders).
  GlRenderer(GlContext& context, const RenderDesc& desc, int width, int height);
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// One frame without motion blur: shadow maps, main pass, read-back into `out`.
  void render(const DrawList& list, Image& out);
  /// Motion blur: beginFrame, then addSubframe for each sub-frame (weights summing to 1),
  /// then finishFrame.
  void beginFrame();
  void addSubframe(const DrawList& list, float weight);
  void finishFrame(Image& out);

  int width() const;
  int height() const;
  const RenderDesc& desc() const;
  /// Whether the strands are rasterised on the CPU (RenderDesc::strand_raster).
  bool cpuStrands() const;
  /// Timings of the last frame (summed over its sub-frames).
  const RenderTimings& timings() const;
  /// Ends every part of a frame in glFinish, so timings() splits the frame's cost by part
  /// (for benchmarks; it costs a little overlap).
  void setSynchronousTimings(bool on);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hairlod::render
