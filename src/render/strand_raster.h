#pragma once
// StrandRasterizer: strands drawn into a multisampled image on the CPU, for the software GL
// path (llvmpipe), where GL's own line rasteriser is the frame's bottleneck.
//
// It does what GL does for the strands' lines in the main pass, sample for sample: a
// segment covers the samples inside its rectangle (its width across, no end caps: GL's
// rule for multisampled lines), at the standard sample positions of 1, 2 or 4 samples; a
// covered sample keeps the nearest depth (window z, interpolated along the segment, as GL
// interpolates it per sample) and takes the segment's colour at the pixel centre (GL shades
// a fragment once per pixel); a curve whose alpha is below 1 (cross-fades, strands thinner
// than a pixel) covers only alpha × samples of a pixel's samples, chosen as the GL path's
// coverage mask chooses them (render/shaders/common.glsl). The image and its depth are what
// GL drew before (background, surfaces, head), read back; each sample starts as its pixel,
// and the pixel ends as the mean of its samples (GL's resolve). So a strand behind the head
// is hidden, and the strands the image shows are the ones GL would show; the difference is
// at the edges of what GL drew (a GL pixel's samples are taken as its resolved colour and
// one depth).
//
// Rows go in bands of kBandRows, in parallel; each band draws its segments in curve order,
// so the image does not depend on the thread count. No allocation once the scratch has
// grown.
#include <tbb/enumerable_thread_specific.h>

#include <cstdint>
#include <vector>

namespace hairlod::render {

/// A strand point as the rasteriser reads it: window coordinates (pixels, rows bottom-up as
/// GL has them), window depth z in [0, 1], and its shaded colour (gamma-encoded, 0..1).
/// w ≤ 0: behind the camera (its segments are not drawn). Eight floats: the layout the
/// capture shader writes.
struct RasterPoint {
  float x = 0, y = 0, z = 0, w = 1;
  float r = 0, g = 0, b = 0, unused = 0;
};

/// One curve: points [first, first + count) of the point array.
struct RasterCurve {
  int first = 0, count = 0;
  float alpha = 1.0f;       // < 1: coverage-masked (the GL path's alpha × strand coverage)
  bool fading_out = false;  // the old level of a cross-fade (fills its samples from the top)
  std::uint32_t salt = 0;   // the mask's per-curve salt (curve & 63)
};

class StrandRasterizer {
 public:
  static constexpr int kBandRows = 32;

  /// Draws `curves` into `rgba` (width × height pixels, RGBA8, rows bottom-up) whose
  /// per-pixel window depth is `depth` (the same layout, one float a pixel), with `samples`
  /// (1, 2 or 4) samples a pixel and lines `line_width` pixels wide (at least 1: thinner
  /// strands come as alpha). Segments join consecutive points of a curve.
  void draw(const RasterPoint* points, const std::vector<RasterCurve>& curves, int width,
            int height, int samples, float line_width, std::uint8_t* rgba, const float* depth);

  /// Segments drawn by the last draw (those with both ends in front of the camera).
  int segments() const { return segments_; }

 private:
  std::vector<int> seg_point_;  // per segment: its first point
  std::vector<int> seg_curve_;  // per segment: its curve
  // a segment as the bands read it
  struct Record {
    struct End {
      float x, y, z, r, g, b;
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
