#pragma once
// What the render tests share: one headless context per process (nullptr when this
// machine has no EGL display: the tests then skip), tiny scenes, and image measures.

#include <string>

#include "core/controls.h"
#include "core/model.h"
#include "core/state.h"
#include "lod/geometry.h"
#include "render/draw_list.h"
#include "render/gl_context.h"
#include "render/gl_renderer.h"
#include "render/image.h"

namespace hairlod::render {

GlContext* testContext();
const std::string& testContextError();

/// A small head of hair (few strands) seen from behind at `distance` m, simulated
/// `frames` frames at the given level of detail.
struct TinyScene {
  Model model;
  State state;
  lod::GeometryTables tables;
  lod::HairGeometry geometry;
  DrawList list;
};
SceneDesc tinySceneDesc(int size = 128);
void prepare(TinyScene& t, const SceneDesc& desc, LodMode mode, int frames = 2);
/// Renders t (geometry, draw list, renderer of the scene's settings) into `out`.
void renderTiny(TinyScene& t, Image& out);

/// Mean luminance (0..1, Rec. 709 weights on the 8-bit values) of a rectangle.
double meanLuminance(const Image& im, int x0, int y0, int x1, int y1);
/// Structural similarity of two images' luminance (Gaussian window σ = 1.5, 11 taps,
/// Wang et al. 2004 constants), mean over the image.
double ssim(const Image& a, const Image& b);

}  // namespace hairlod::render
