#include "render/strand_raster.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "render/bands.h"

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

std::uint32_t pack(float r, float g, float b) {
  const auto c = [](float v) {
    return static_cast<std::uint32_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
  };
  return c(r) | (c(g) << 8) | (c(b) << 16) | (255u << 24);
}

// four lanes: a pixel's samples (GCC/Clang vector extensions: one SSE register each)
typedef float v4f __attribute__((vector_size(16)));
typedef int v4i __attribute__((vector_size(16)));

inline v4f abs4(v4f v) {
  v4i bits;
  std::memcpy(&bits, &v, sizeof v);
  bits &= 0x7FFFFFFF;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
// whether any lane of a comparison's mask is set
inline bool any4(v4i m) {
#if defined(__SSE2__)
  __m128i r;
  std::memcpy(&r, &m, sizeof r);
  return _mm_movemask_epi8(r) != 0;
#else
  return (m[0] | m[1] | m[2] | m[3]) != 0;
#endif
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
    out.r = mix(a0.r, b0.r);
    out.g = mix(a0.g, b0.g);
    out.b = mix(a0.b, b0.b);
  };
  if (t0 > 0.0) at(t0, a);
  if (t1 < 1.0) at(t1, b);
  return true;
}

}  // namespace

void StrandRasterizer::draw(const RasterPoint* pts, const std::vector<RasterCurve>& curves,
                            int width, int height, int samples, float line_width,
                            std::uint8_t* rgba, const float* depth) {
  const SamplePattern& sp = pattern(samples);
  const int S = sp.n;
  const float hw = 0.5f * std::max(line_width, 1.0f);
  // the segments, curve by curve
  seg_point_.clear();
  seg_curve_.clear();
  for (int c = 0; c < static_cast<int>(curves.size()); ++c) {
    const RasterCurve& cv = curves[c];
    if (!(cv.alpha > 0.0f)) continue;
    for (int k = cv.first; k + 1 < cv.first + cv.count; ++k) {
      if (!(pts[k].w > 0.0f) || !(pts[k + 1].w > 0.0f)) continue;
      seg_point_.push_back(k);
      seg_curve_.push_back(c);
    }
  }
  segments_ = static_cast<int>(seg_point_.size());
  const int bands = (height + kBandRows - 1) / kBandRows;
  const float fh = static_cast<float>(height), fw = static_cast<float>(width);
  const auto rows = [&](int i, int& lo, int& hi) {
    const RasterPoint& a = pts[seg_point_[i]];
    const RasterPoint& b = pts[seg_point_[i] + 1];
    const float y0 = std::min(a.y, b.y) - hw - 1.0f, y1 = std::max(a.y, b.y) + hw + 1.0f;
    const float x0 = std::min(a.x, b.x) - hw - 1.0f, x1 = std::max(a.x, b.x) + hw + 1.0f;
    if (!std::isfinite(x0 + x1 + y0 + y1) || y1 < 0.0f || y0 >= fh || x1 < 0.0f || x0 >= fw)
      return false;
    lo = static_cast<int>(std::max(y0, 0.0f));
    hi = static_cast<int>(std::min(y1, fh - 1.0f));
    return true;
  };
  // each band's segments as records in its own run, gathered walking the points in order
  // (the bands read them in order; reading the points themselves from each band missed the
  // cache on every segment)
  binByBands(
      segments_, bands, kBandRows, rows, band_first_,
      [&](int n) { band_records_.resize(static_cast<std::size_t>(n)); },
      [&](int i, int place) {
        const RasterPoint& a = pts[seg_point_[i]];
        const RasterPoint& b = pts[seg_point_[i] + 1];
        const RasterCurve& cv = curves[seg_curve_[i]];
        Record& rec = band_records_[place];
        rec = {{a.x, a.y, a.z, a.r, a.g, a.b},
               {b.x, b.y, b.z, b.r, b.g, b.b},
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
    // drawn into but never resolved)
    const std::size_t n = static_cast<std::size_t>(r1 - r0) * width * 4;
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
        const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
        for (int s = 0; s < 4; ++s) {
          bs.color[q + s] = c;
          bs.depth[q + s] = depth[p];
        }
      }
    const v4f sx = {sp.x[0], sp.x[1], sp.x[2], sp.x[3]};
    const v4f sy = {sp.y[0], sp.y[1], sp.y[2], sp.y[3]};
    const unsigned all = (1u << S) - 1u;
    for (int i = band_first_[band]; i < band_first_[band + 1]; ++i) {
      const Record& rec = band_records_[i];
      const Record::End& a = rec.a;
      const Record::End& b = rec.b;
      const float dx = b.x - a.x, dy = b.y - a.y;
      const float len = std::sqrt(dx * dx + dy * dy);
      if (!(len > 1e-6f)) continue;  // no rectangle: GL draws nothing either
      const float ux = dx / len, uy = dy / len, inv_len = 1.0f / len, dz = b.z - a.z;
      const float tx = ux * inv_len, ty = uy * inv_len;
      // both ends within the depth range: so is every sample between (no per-sample clip)
      const bool z_inside = a.z >= 0.0f && a.z <= 1.0f && b.z >= 0.0f && b.z <= 1.0f;
      const bool masked = rec.alpha < 1.0f;
      const float salt = static_cast<float>(rec.salt);
      // one pixel: the samples inside the rectangle (t along it in (0, 1), within hw
      // across), in front of the depth there, and in the pixel's mask take the segment
      const auto pixel = [&](int x, int y) {
        const unsigned mask =
            masked ? coverageMask(rec.alpha, rec.fading_out != 0, salt,
                                  static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f, S)
                   : all;
        if (!mask) return;
        const v4f rx = sx + (static_cast<float>(x) - a.x);
        const v4f ry = sy + (static_cast<float>(y) - a.y);
        // t along the segment, centred: inside for t ∈ (0, 1), i.e. |t − ½| < ½
        const v4f tm = rx * tx + ry * ty - 0.5f;
        const v4f across = ry * ux - rx * uy;
        const v4f z = (a.z + 0.5f * dz) + tm * dz;
        const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
        v4f d;
        std::memcpy(&d, &bs.depth[q], sizeof d);
        v4i in = (abs4(tm) < 0.5f) & (abs4(across) <= hw) & (z < d);
        if (!z_inside) in &= (z >= 0.0f) & (z <= 1.0f);
        if (masked) in &= (v4i{1, 2, 4, 8} & static_cast<int>(mask)) != 0;
        if (!any4(in)) return;
        // the colour at the pixel centre, once (GL shades a fragment once per pixel)
        const float cx = static_cast<float>(x) + 0.5f - a.x,
                    cy = static_cast<float>(y) + 0.5f - a.y;
        const float tc = std::clamp((cx * ux + cy * uy) * inv_len, 0.0f, 1.0f);
        const std::uint32_t color =
            pack(a.r + tc * (b.r - a.r), a.g + tc * (b.g - a.g), a.b + tc * (b.b - a.b));
        const v4f nd = in ? z : d;
        std::memcpy(&bs.depth[q], &nd, sizeof nd);
        v4i c;
        std::memcpy(&c, &bs.color[q], sizeof c);
        const v4i nc = in ? v4i{} + static_cast<int>(color) : c;
        std::memcpy(&bs.color[q], &nc, sizeof nc);
      };
      // step the major axis; across it, the rows (columns) the rectangle reaches over the
      // pixel's span: the centre line there (clamped to the segment) ± the rectangle's half
      // width measured along the minor axis
      const bool xmajor = std::abs(dx) >= std::abs(dy);
      const float ma = xmajor ? a.x : a.y, mb = xmajor ? b.x : b.y;
      const float na = xmajor ? a.y : a.x, nb = xmajor ? b.y : b.x;
      const float slope = (nb - na) / (mb - ma);
      const float ext = hw * len / std::abs(mb - ma);
      const float mlo = std::min(ma, mb), mhi = std::max(ma, mb);
      const int m_lim = xmajor ? width : height;
      const int n_lo = xmajor ? r0 : 0, n_hi = xmajor ? r1 - 1 : width - 1;
      // the rectangle's ends are square to it: they reach past the ends' major coordinate
      // by the half width times the direction's minor part
      const float reach = hw * (xmajor ? std::abs(uy) : std::abs(ux));
      int m0 = static_cast<int>(std::floor(std::max(mlo - reach, 0.0f)));
      int m1 = static_cast<int>(std::floor(std::min(mhi + reach, static_cast<float>(m_lim - 1))));
      if (!xmajor) {
        m0 = std::max(m0, r0);
        m1 = std::min(m1, r1 - 1);
      }
      for (int m = m0; m <= m1; ++m) {
        const float e0 = std::clamp(static_cast<float>(m), mlo, mhi);
        const float e1 = std::clamp(static_cast<float>(m + 1), mlo, mhi);
        const float c0 = na + slope * (e0 - ma), c1 = na + slope * (e1 - ma);
        // clamped as floats first: an end far off the image must not overflow the int
        const int q0 = static_cast<int>(std::floor(std::clamp(
            std::min(c0, c1) - ext, static_cast<float>(n_lo), static_cast<float>(n_hi + 1))));
        const int q1 = static_cast<int>(std::floor(std::clamp(
            std::max(c0, c1) + ext, static_cast<float>(n_lo - 1), static_cast<float>(n_hi))));
        for (int q = q0; q <= q1; ++q) {
          if (xmajor)
            pixel(m, q);
          else
            pixel(q, m);
        }
      }
    }
    // each pixel: the mean of its samples (GL's resolve)
    for (int y = r0; y < r1; ++y)
      for (int x = 0; x < width; ++x) {
        const std::size_t q = (static_cast<std::size_t>(y - r0) * width + x) * 4;
        unsigned sum[4] = {0, 0, 0, 0};
        for (int s = 0; s < S; ++s)
          for (int ch = 0; ch < 4; ++ch) sum[ch] += bs.color[q + s] >> (8 * ch) & 0xFFu;
        std::uint8_t* px = rgba + 4 * (static_cast<std::size_t>(y) * width + x);
        for (int ch = 0; ch < 4; ++ch)
          px[ch] = static_cast<std::uint8_t>((sum[ch] + static_cast<unsigned>(S / 2)) /
                                             static_cast<unsigned>(S));
      }
  });
}

}  // namespace hairlod::render
