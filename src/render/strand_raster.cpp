#include "render/strand_raster.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "render/bands.h"
#include "render/vec8.h"

namespace hairlod::render {

namespace {

// GL's standard sample positions within a pixel (those llvmpipe uses)
struct SamplePattern {
  int n;
  float x[4], y[4];
};
const SamplePattern& pattern(int samples) {
  static const SamplePattern one{1, {0.5f, 0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 0.5f, 0.5f}};
  static const SamplePattern two{2, {0.75f, 0.25f, 0.5f, 0.5f}, {0.75f, 0.25f, 0.5f, 0.5f}};
  static const SamplePattern four{
      4, {0.375f, 0.875f, 0.125f, 0.625f}, {0.125f, 0.375f, 0.625f, 0.875f}};
  return samples >= 4 ? four : samples == 2 ? two : one;
}

float fract(float v) {
  return v - std::floor(v);
}

// common.glsl's pixelHash and coverageMask, at pixel centre (px, py)
float pixelHash(float px, float py, float salt) {
  return fract(52.9829189f * fract((px + salt) * 0.06711056f + (py + salt) * 0.00583715f));
}
unsigned coverageMask(float alpha, bool fading_out, float salt, float px, float py, int S) {
  const float h = pixelHash(px, py, salt);
  if (S <= 1) return (fading_out ? (1.0f - h) < alpha : h < alpha) ? 1u : 0u;
  const int n = std::clamp(static_cast<int>(std::floor(alpha * static_cast<float>(S) + h)), 0, S);
  const int rot = static_cast<int>(pixelHash(py, px, 7.0f) * static_cast<float>(S)) % S;
  const unsigned all = (1u << S) - 1u;
  unsigned m = (1u << n) - 1u;
  if (fading_out) m <<= S - n;
  return ((m << rot) | (m >> (S - rot))) & all;
}

// channel k (0 red, 1 green, 2 blue) of a packed colour, 0..255
float channel(std::uint32_t color, int k) {
  return static_cast<float>(color >> (8 * k) & 0xFFu);
}
// red, green, blue in 0..255 packed, opaque
std::uint32_t pack255(float r, float g, float b) {
  const auto c = [](float v) {
    return static_cast<std::uint32_t>(std::clamp(v, 0.0f, 255.0f) + 0.5f);
  };
  return c(r) | (c(g) << 8) | (c(b) << 16) | (255u << 24);
}
// packed colours a and b mixed by t (0: a), in double
std::uint32_t mixColor(std::uint32_t a, std::uint32_t b, double t) {
  const auto mix = [&](int k) {
    return static_cast<float>(channel(a, k) +
                              t * (static_cast<double>(channel(b, k)) - channel(a, k)));
  };
  return pack255(mix(0), mix(1), mix(2));
}

// eight lanes: two pixels' four sample slots
using lanes::F8;
using lanes::I8;
typedef float v4f __attribute__((vector_size(16)));
typedef std::uint32_t v4u __attribute__((vector_size(16)));

// px, the margin by which the rows and columns visited exceed the rectangle's reach as
// computed in float: they bound the visits only; each sample's own test decides
constexpr float kReach = 1e-2f;
constexpr float kHuge = 3.0e38f;

// ⌈v⌉ and ⌊v⌋ clamped to [lo, hi], clamped as floats first: near a side parallel to the
// rows or columns the bounds are far off the image and must not overflow the int
int ceilWithin(float v, int lo, int hi) {
  return static_cast<int>(std::ceil(std::clamp(v, static_cast<float>(lo), static_cast<float>(hi))));
}
int floorWithin(float v, int lo, int hi) {
  return static_cast<int>(
      std::floor(std::clamp(v, static_cast<float>(lo), static_cast<float>(hi))));
}

// Clips segment a → b to the box [lo, hi] (Liang–Barsky, in double), its depth and colour
// interpolated to the new ends: an end far off the image (near the camera plane) would
// otherwise leave float too few digits at the pixels. Returns false when nothing is left.
template <class End>
bool clipToBox(End& a, End& b, double xlo, double xhi, double ylo, double yhi) {
  const double dx = static_cast<double>(b.x) - a.x, dy = static_cast<double>(b.y) - a.y;
  double t0 = 0.0, t1 = 1.0;
  const auto edge = [&](double p, double q) {  // p·t ≤ q
    if (p == 0.0) return q >= 0.0;
    const double t = q / p;
    if (p < 0.0) {
      if (t > t1) return false;
      t0 = std::max(t0, t);
    } else {
      if (t < t0) return false;
      t1 = std::min(t1, t);
    }
    return true;
  };
  if (!edge(-dx, a.x - xlo) || !edge(dx, xhi - a.x) || !edge(-dy, a.y - ylo) ||
      !edge(dy, yhi - a.y))
    return false;
  const End a0 = a, b0 = b;
  const auto at = [&](double t, End& out) {
    const auto mix = [t](float u, float v) {
      return static_cast<float>(static_cast<double>(u) + t * (static_cast<double>(v) - u));
    };
    out.x = mix(a0.x, b0.x);
    out.y = mix(a0.y, b0.y);
    out.z = mix(a0.z, b0.z);
    out.q = mix(a0.q, b0.q);
    // the colour perspective-correct, as GL interpolates it
    const double den = a0.q + t * (static_cast<double>(b0.q) - a0.q);
    const double tc = den > 0.0 ? t * b0.q / den : t;
    out.color = mixColor(a0.color, b0.color, tc);
  };
  if (t0 > 0.0) at(t0, a);
  if (t1 < 1.0) at(t1, b);
  return true;
}

// Where the segment from `front` (window coordinates, w > 0) to `behind` (clip coordinates,
// w ≤ 0) crosses GL's near plane (clip z = −w), in window coordinates of a viewport whose
// half size is hx × hy, with the colour there (interpolated in clip space, as GL's clipper
// does), in double. False when the front end is not in front of the near plane either.
bool clipAtNearPlane(const RasterPoint& front, std::uint32_t front_color, const RasterPoint& behind,
                     std::uint32_t behind_color, float hx, float hy, RasterPoint& out,
                     std::uint32_t& out_color) {
  const double w0 = front.w;
  const double x0 = (front.x / static_cast<double>(hx) - 1.0) * w0;
  const double y0 = (front.y / static_cast<double>(hy) - 1.0) * w0;
  const double z0 = (2.0 * front.z - 1.0) * w0;
  // signed distances to the near plane, in front > 0
  const double d0 = z0 + w0, d1 = static_cast<double>(behind.z) + behind.w;
  if (!(d0 > 0.0) || !(d1 < d0)) return false;
  const double t = d0 / (d0 - d1);
  const double x = x0 + t * (behind.x - x0), y = y0 + t * (behind.y - y0);
  const double w = w0 + t * (behind.w - w0);
  if (!(w > 0.0)) return false;
  out = {static_cast<float>((x / w + 1.0) * hx), static_cast<float>((y / w + 1.0) * hy), 0.0f,
         static_cast<float>(w)};
  out_color = mixColor(front_color, behind_color, t);
  return std::isfinite(out.x) && std::isfinite(out.y);
}

}  // namespace

void projectToWindow(const Eigen::Matrix4f& m, const float* x, const float* y, const float* z,
                     std::size_t count, int width, int height, std::vector<RasterPoint>& out) {
  out.resize(count);
  const float hx = 0.5f * static_cast<float>(width), hy = 0.5f * static_cast<float>(height);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8192), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector4f c = m * Eigen::Vector4f(x[i], y[i], z[i], 1.0f);
      if (!(c.w() > 0.0f)) {  // behind the camera: clip coordinates, for clipping its segments
        out[i] = {c.x(), c.y(), c.z(), c.w()};
        continue;
      }
      const float inv_w = 1.0f / c.w();
      out[i] = {(c.x() * inv_w + 1.0f) * hx, (c.y() * inv_w + 1.0f) * hy,
                c.z() * inv_w * 0.5f + 0.5f, c.w()};
    }
  });
}

void StrandRasterizer::draw(const RasterPoint* pts, const std::uint32_t* colors,
                            const std::vector<RasterCurve>& curves, int width, int height,
                            int samples, float line_width, std::uint8_t* rgba, const float* depth) {
  const SamplePattern& sp = pattern(samples);
  const int S = sp.n;
  const float sx_min = *std::min_element(sp.x, sp.x + S),
              sx_max = *std::max_element(sp.x, sp.x + S);
  const float sy_min = *std::min_element(sp.y, sp.y + S),
              sy_max = *std::max_element(sp.y, sp.y + S);
  const float hw = 0.5f * std::max(line_width, 1.0f);
  // the segments, curve by curve
  seg_point_.clear();
  seg_curve_.clear();
  seg_near_.clear();
  near_ends_.clear();
  const float hx = 0.5f * static_cast<float>(width), hy = 0.5f * static_cast<float>(height);
  for (int c = 0; c < static_cast<int>(curves.size()); ++c) {
    const RasterCurve& cv = curves[c];
    if (!(cv.alpha > 0.0f)) continue;
    for (int k = cv.first; k + 1 < cv.first + cv.count; ++k) {
      const bool front_a = pts[k].w > 0.0f, front_b = pts[k + 1].w > 0.0f;
      if (!front_a && !front_b) continue;  // wholly behind the camera
      int near = -1;
      if (front_a != front_b) {  // one end behind: clipped at the near plane
        NearEnd e{{}, 0, front_a};
        const int f = front_a ? k : k + 1, b = front_a ? k + 1 : k;
        if (!clipAtNearPlane(pts[f], colors[f], pts[b], colors[b], hx, hy, e.p, e.color)) continue;
        near = static_cast<int>(near_ends_.size());
        near_ends_.push_back(e);
      }
      seg_point_.push_back(k);
      seg_curve_.push_back(c);
      seg_near_.push_back(near);
    }
  }
  segments_ = static_cast<int>(seg_point_.size());
  const int bands = (height + kBandRows - 1) / kBandRows;
  const float fh = static_cast<float>(height), fw = static_cast<float>(width);
  // segment i's ends and their colours (an end behind the camera replaced)
  const auto ends = [&](int i, RasterPoint& a, RasterPoint& b, std::uint32_t& ca,
                        std::uint32_t& cb) {
    const int k = seg_point_[i];
    a = pts[k];
    b = pts[k + 1];
    ca = colors[k];
    cb = colors[k + 1];
    if (const int e = seg_near_[i]; e >= 0) {
      const NearEnd& n = near_ends_[e];
      (n.at_b ? b : a) = n.p;
      (n.at_b ? cb : ca) = n.color;
    }
  };
  const auto rows = [&](int i, int& lo, int& hi) {
    RasterPoint a, b;
    std::uint32_t ca, cb;
    ends(i, a, b, ca, cb);
    const float y0 = std::min(a.y, b.y) - hw - 1.0f, y1 = std::max(a.y, b.y) + hw + 1.0f;
    const float x0 = std::min(a.x, b.x) - hw - 1.0f, x1 = std::max(a.x, b.x) + hw + 1.0f;
    if (!std::isfinite(x0 + x1 + y0 + y1) || y1 < 0.0f || y0 >= fh || x1 < 0.0f || x0 >= fw)
      return false;
    lo = static_cast<int>(std::max(y0, 0.0f));
    hi = static_cast<int>(std::min(y1, fh - 1.0f));
    return true;
  };
  // each band's segments as records in its own run, in segment order, gathered in chunks of
  // segments walking the points in order (the bands read the records in order; reading the
  // points themselves from each band missed the cache on every segment)
  binByBands(
      segments_, bands, kBandRows, rows, band_first_, band_counts_,
      [&](int n) { band_records_.resize(static_cast<std::size_t>(n)); },
      [&](int i, int place) {
        RasterPoint a, b;
        std::uint32_t ca, cb;
        ends(i, a, b, ca, cb);
        const RasterCurve& cv = curves[seg_curve_[i]];
        Record& rec = band_records_[place];
        rec = {{a.x, a.y, a.z, ca, 1.0f / a.w},
               {b.x, b.y, b.z, cb, 1.0f / b.w},
               cv.alpha,
               cv.fading_out ? 1u : 0u,
               cv.salt};
        const float m = hw + 2.0f;
        const auto off = [&](const Record::End& e) {
          return !(e.x >= -m && e.x <= fw + m && e.y >= -m && e.y <= fh + m);
        };
        if ((off(rec.a) || off(rec.b)) && !clipToBox(rec.a, rec.b, -m, fw + m, -m, fh + m))
          rec.b = rec.a;  // nothing on the image: a zero-length segment, skipped
      });

  tbb::parallel_for(0, bands, [&](int band) {
    const int r0 = band * kBandRows, r1 = std::min(r0 + kBandRows, height);
    BandSamples& bs = band_samples_.local();
    // four sample slots a pixel whatever the count (with fewer samples the spare slots are
    // drawn into but never resolved), and one pixel more: a pair at the last column reads
    // and writes back (unchanged) the slots after it
    const std::size_t n = (static_cast<std::size_t>(r1 - r0) * width + 1) * 4;
    if (bs.color.size() < n) {
      bs.color.resize(n);
      bs.depth.resize(n);
    }
    // every sample starts as its pixel
    for (int y = r0; y < r1; ++y)
      for (int x = 0; x < width; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * width + x;
        std::uint32_t c;
        std::memcpy(&c, rgba + 4 * p, 4);
        const v4u slots = v4u{} + c;
        const v4f depths = v4f{} + depth[p];
        const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
        std::memcpy(&bs.color[q], &slots, sizeof slots);
        std::memcpy(&bs.depth[q], &depths, sizeof depths);
      }
    // two pixels side by side, four sample slots each: lane 4k + s is pixel k's sample s
    const F8 sx = {sp.x[0],     sp.x[1],     sp.x[2],     sp.x[3],
                   sp.x[0] + 1, sp.x[1] + 1, sp.x[2] + 1, sp.x[3] + 1};
    const F8 sy = {sp.y[0], sp.y[1], sp.y[2], sp.y[3], sp.y[0], sp.y[1], sp.y[2], sp.y[3]};
    const I8 lane_bit = {1, 2, 4, 8, 1, 2, 4, 8};
    const I8 upper = {0, 0, 0, 0, -1, -1, -1, -1};
    const F8 row_offset = {0, 1, 2, 3, 4, 5, 6, 7};
    const F8 pixel_lane = {0, 0, 0, 0, 1, 1, 1, 1};
    for (int i = band_first_[band]; i < band_first_[band + 1]; ++i) {
      const Record& rec = band_records_[i];
      const Record::End& a = rec.a;
      const Record::End& b = rec.b;
      const float dx = b.x - a.x, dy = b.y - a.y;
      const float len = std::sqrt(dx * dx + dy * dy);
      if (!(len > 1e-6f)) continue;  // no rectangle: GL draws nothing either
      const float inv_len = 1.0f / len, ux = dx * inv_len, uy = dy * inv_len, dz = b.z - a.z;
      const float tx = ux * inv_len, ty = uy * inv_len;
      // both ends within the depth range: so is every sample between (no per-sample clip)
      const bool z_inside = a.z >= 0.0f && a.z <= 1.0f && b.z >= 0.0f && b.z <= 1.0f;
      const bool masked = rec.alpha < 1.0f;
      // the colour perspective-correct, as GL interpolates it, where the ends' depths differ
      // enough for it to show (elsewhere the linear parameter is the same to 8 bits)
      const bool perspective = std::abs(b.q - a.q) > 1e-2f * std::max(a.q, b.q);
      const float salt = static_cast<float>(rec.salt);
      const float ar = channel(a.color, 0), ag = channel(a.color, 1), ab = channel(a.color, 2);
      const float dr = channel(b.color, 0) - ar, dg = channel(b.color, 1) - ag,
                  db = channel(b.color, 2) - ab;
      // the rows whose samples the rectangle can reach (within the band): its corners'
      const float ylo = std::min(a.y, b.y) - hw * std::abs(ux);
      const float yhi = std::max(a.y, b.y) + hw * std::abs(ux);
      const int y0 = ceilWithin(ylo - sy_max - kReach, r0, r1);
      const int y1 = floorWithin(yhi - sy_min + kReach, r0 - 1, r1 - 1);
      // across a row (height a.y + s): the sides bound x to a.x + s·ux/uy ± hw/|uy|, the
      // ends to a.x − s·uy/ux + [0, len]/ux (ordered); a side or end parallel to the rows
      // bounds the heights instead
      const bool side_x = std::abs(uy) > 1e-6f, end_x = std::abs(ux) > 1e-6f;
      const float inv_uy = side_x ? 1.0f / uy : 0.0f, inv_ux = end_x ? 1.0f / ux : 0.0f;
      const float side_slope = ux * inv_uy, side_half = hw * std::abs(inv_uy);
      const float hw_y = hw + kReach;
      const float end_slope = uy * inv_ux;
      const float end_lo = std::min(0.0f, len * inv_ux), end_hi = std::max(0.0f, len * inv_ux);
      const float end_ylo = std::min(0.0f, dy) - kReach, end_yhi = std::max(0.0f, dy) + kReach;
      // the columns, for eight rows at a time: within the bounds that each pair of the
      // rectangle's sides sets at the row's lowest and highest samples (both linear in the
      // height, so the slice of the strip lies between their extremes there)
      for (int yb = y0; yb <= y1; yb += 8) {
        const F8 s0 = row_offset + (static_cast<float>(yb) + sy_min - kReach - a.y);
        const F8 s1 = row_offset + (static_cast<float>(yb) + sy_max + kReach - a.y);
        F8 xlo = F8{} - kHuge, xhi = F8{} + kHuge;
        I8 skip = {};
        if (side_x) {  // |across| ≤ hw: x within hw / |uy| of the centre line
          const F8 c0 = a.x + s0 * side_slope, c1 = a.x + s1 * side_slope;
          xlo = lanes::vmin(c0, c1) - side_half;
          xhi = lanes::vmax(c0, c1) + side_half;
        } else {
          skip |= (s0 > hw_y) | (s1 < -hw_y);
        }
        if (end_x) {  // 0 < t < 1: x between the ends' lines
          const F8 e0 = a.x - s0 * end_slope, e1 = a.x - s1 * end_slope;
          xlo = lanes::vmax(xlo, lanes::vmin(e0, e1) + end_lo);
          xhi = lanes::vmin(xhi, lanes::vmax(e0, e1) + end_hi);
        } else {
          skip |= (s1 < end_ylo) | (s0 > end_yhi);
        }
        skip |= ~(xlo <= xhi);
        // clamped as floats first: near a side parallel to the rows or columns the bounds
        // are far off the image and must not overflow the int
        const I8 cx0 = vec8::toInt(vec8::vceil(lanes::vclamp(xlo - sx_max - kReach, 0.0f, fw)));
        const I8 cx1 =
            vec8::toInt(vec8::vfloor(lanes::vclamp(xhi - sx_min + kReach, -1.0f, fw - 1.0f)));
        const int block_rows = std::min(8, y1 - yb + 1);
        for (int k = 0; k < block_rows; ++k) {
          if (skip[k]) continue;
          const int y = yb + k, x0 = cx0[k], x1 = cx1[k];
          const F8 ry = sy + (static_cast<float>(y) - a.y);
          const F8 ry_t = ry * ty - 0.5f, ry_u = ry * ux;
          // the colour is taken at each pixel's centre (GL shades a fragment once per
          // pixel): its parameter along the segment, for pixel x0's lanes and x0 + 1's
          F8 tc = pixel_lane * tx + ((static_cast<float>(x0) + 0.5f - a.x) * ux +
                                     (static_cast<float>(y) + 0.5f - a.y) * uy) *
                                        inv_len;
          // branch-free: whether a pair draws is unpredictable, so every pair visited
          // computes its colours and writes back its slots (unchanged where none is covered)
          for (int x = x0; x <= x1; x += 2, tc += 2.0f * tx) {
            // pixels x and x + 1 (the second's lanes masked off past the image's edge)
            const F8 rx = sx + (static_cast<float>(x) - a.x);
            // t along the segment, centred: inside for t ∈ (0, 1), i.e. |t − ½| < ½
            const F8 tm = rx * tx + ry_t;
            const F8 across = ry_u - rx * uy;
            const F8 z = (a.z + 0.5f * dz) + tm * dz;
            const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
            F8 d;
            std::memcpy(&d, &bs.depth[q], sizeof d);
            I8 in = (lanes::vabs(tm) < 0.5f) & (lanes::vabs(across) <= hw) & (z < d);
            if (x + 1 >= width) in &= ~upper;
            if (!z_inside) in &= (z >= 0.0f) & (z <= 1.0f);
            if (masked) {
              const auto maskAt = [&](int px) {
                return static_cast<int>(coverageMask(rec.alpha, rec.fading_out != 0, salt,
                                                     static_cast<float>(px) + 0.5f,
                                                     static_cast<float>(y) + 0.5f, S));
              };
              const int m0 = maskAt(x), m1 = x + 1 < width ? maskAt(x + 1) : 0;
              in &= (lane_bit & (upper ? I8{} + m1 : I8{} + m0)) != 0;
            }
            // the colours as pack255 packs them (the ends' colours and t in [0, 1] keep
            // every channel within 0..255)
            F8 t = lanes::vclamp(tc, 0.0f, 1.0f);
            if (perspective) t = t * b.q / (a.q + t * (b.q - a.q));
            const I8 red = vec8::toInt(ar + t * dr + 0.5f), green = vec8::toInt(ag + t * dg + 0.5f),
                     blue = vec8::toInt(ab + t * db + 0.5f);
            const I8 col = red | (green << 8) | (blue << 16) | static_cast<int>(0xFF000000u);
            const F8 nd = in ? z : d;
            std::memcpy(&bs.depth[q], &nd, sizeof nd);
            I8 c;
            std::memcpy(&c, &bs.color[q], sizeof c);
            const I8 nc = in ? col : c;
            std::memcpy(&bs.color[q], &nc, sizeof nc);
          }
        }
      }
    }
    // each pixel: the mean of its samples (GL's resolve); most pixels hold one colour in
    // every sample (nothing drawn there, or covered whole), which is their mean
    const unsigned shift = S == 4 ? 2u : S == 2 ? 1u : 0u;
    for (int y = r0; y < r1; ++y)
      for (int x = 0; x < width; ++x) {
        const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
        v4u slots;
        std::memcpy(&slots, &bs.color[q], sizeof slots);
        std::uint32_t mean = slots[0];
        if (S > 1 && (slots[1] != mean || (S > 2 && (slots[2] != mean || slots[3] != mean)))) {
          mean = 0;
          for (unsigned ch = 0; ch < 32; ch += 8) {
            unsigned sum = 0;
            for (int k = 0; k < S; ++k) sum += slots[k] >> ch & 0xFFu;
            mean |= ((sum + (1u << shift >> 1)) >> shift) << ch;
          }
        }
        std::memcpy(rgba + 4 * (static_cast<std::size_t>(y) * width + x), &mean, 4);
      }
  });
}

}  // namespace hairlod::render
