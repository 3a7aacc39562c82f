#pragma once
// StrandRasterizer: strands drawn into a multisampled image on the CPU, for the software GL
// path (llvmpipe), where GL's own line rasteriser is the frame's bottleneck.
//
// It does what GL does for the strands' lines in the main pass, sample for sample: a
// segment covers the samples inside its rectangle (its width across, no end caps: GL's
// rule for multisampled lines), at the standard sample positions of 1, 2 or 4 samples; a
// covered sample keeps the nearest depth (window z, interpolated along the segment, as GL
// interpolates it per sample) and takes the segment's colour at the pixel centre (GL shades
// a fragment once per pixel), interpolated perspective-correct as GL interpolates it; a
// segment with an end behind the camera is clipped at the near plane as GL's clipper clips
// it; a curve whose alpha is below 1 (cross-fades, strands thinner
// than a pixel) covers only alpha × samples of a pixel's samples, chosen as the GL path's
// coverage mask chooses them (render/shaders/common.glsl). The image and its depth are what
// GL drew before (background, surfaces, head), read back; each sample starts as its pixel,
// and the pixel ends as the mean of its samples (GL's resolve). So a strand behind the head
// is hidden, and the strands the image shows are the ones GL would show; the difference is
// at the edges of what GL drew (a GL pixel's samples are taken as its resolved colour and
// one depth).
//
// A segment walks the rows its rectangle reaches; across a row, the columns within the
// bounds its sides and ends set at the row's lowest and highest samples; two pixels'
// samples are tested as one eight-lane vector. The bounds only limit the visits: each
// sample's own test decides. Rows go in bands of kBandRows, in parallel, each band reading
// its segments as records gathered while binning (render/bands.h) and drawing them in curve
// order, so the image does not depend on the thread count. No allocation once the scratch
// has grown.
#include <tbb/enumerable_thread_specific.h>

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hairlod::render {

/// A strand point as the rasteriser reads it: window coordinates (pixels, rows bottom-up as
/// GL has them), window depth z in [0, 1] and clip w; a point with w ≤ 0 (behind the camera)
/// holds its clip coordinates x, y, z instead, and a segment from it to a point in front is
/// clipped where it crosses the near plane, as GL clips it. Its colour comes beside it
/// (draw's `colors`).
struct RasterPoint {
  float x = 0, y = 0, z = 0, w = 1;
};

/// Points (world x, y, z arrays of `count`) in the window coordinates of clip transform
/// `view_proj` and a width × height viewport, as GL's viewport transform puts them (depth
/// range [0, 1]), or in clip coordinates where w ≤ 0 (RasterPoint); in parallel, into `out`.
void projectToWindow(const Eigen::Matrix4f& view_proj, const float* x, const float* y,
                     const float* z, std::size_t count, int width, int height,
                     std::vector<RasterPoint>& out);

/// A colour as packUnorm4x8 packs it (gamma-encoded; render/strand_shading.h): red in the low
/// byte, then green and blue.
inline std::uint32_t packColor(float r, float g, float b) {
  const auto c = [](float v) {
    return static_cast<std::uint32_t>((v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v) * 255.0f + 0.5f);
  };
  return c(r) | (c(g) << 8) | (c(b) << 16);
}

/// One curve: points [first, first + count) of the point array.
struct RasterCurve {
  int first = 0, count = 0;
  float alpha = 1.0f;       // < 1: coverage-masked (the GL path's alpha × strand coverage)
  bool fading_out = false;  // the old level of a cross-fade (fills its samples from the top)
  std::uint32_t salt = 0;   // the mask's per-curve salt (curve & 63)
};

class StrandRasterizer {
 public:
  static constexpr int kBandRows = 64;

  /// Draws `curves` into `rgba` (width × height pixels, RGBA8, rows bottom-up) whose
  /// per-pixel window depth is `depth` (the same layout, one float a pixel), with `samples`
  /// (1, 2 or 4) samples a pixel and lines `line_width` pixels wide (at least 1: thinner
  /// strands come as alpha). Segments join consecutive points of a curve; point k's
  /// colour is colors[k] (packColor's layout).
  void draw(const RasterPoint* points, const std::uint32_t* colors,
            const std::vector<RasterCurve>& curves, int width, int height, int samples,
            float line_width, std::uint8_t* rgba, const float* depth);

  /// Segments drawn by the last draw (those with a part in front of the near plane).
  int segments() const { return segments_; }

 private:
  std::vector<int> seg_point_;  // per segment: its first point
  std::vector<int> seg_curve_;  // per segment: its curve
  // per segment: -1, or (a segment with an end behind the camera) its entry in near_ends_,
  // the end that replaces the one behind: where the segment crosses the near plane
  std::vector<int> seg_near_;
  struct NearEnd {
    RasterPoint p;
    std::uint32_t color;
    bool at_b;  // it replaces the segment's second end (else its first)
  };
  std::vector<NearEnd> near_ends_;
  // a segment as the bands read it
  struct Record {
    struct End {
      float x, y, z;
      std::uint32_t color;  // packColor's layout
      float q;              // 1 / clip w (linear across the window, for perspective)
    } a, b;
    float alpha;
    std::uint32_t fading_out, salt;
  };
  std::vector<int> band_first_, band_counts_;
  std::vector<Record> band_records_;
  // per thread: one band's samples, colour (RGBA8) and depth, four slots a pixel
  struct BandSamples {
    std::vector<std::uint32_t> color;
    std::vector<float> depth;
  };
  tbb::enumerable_thread_specific<BandSamples> band_samples_;
  int segments_ = 0;
};

}  // namespace hairlod::render
