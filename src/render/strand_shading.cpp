#include "render/strand_shading.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#if defined(__AVX2__) && defined(__F16C__)
#include <immintrin.h>
#endif

#include "render/vec8.h"

namespace hairlod::render {

namespace {

// eight points at a time (GCC/Clang vector extensions: one AVX register each)
constexpr int kW = 8;
using namespace lanes;
using namespace vec8;

// 2^x (Cephes' exp2f: relative error below 2e-7); 0 below 2^-126
inline F8 vexp2(F8 x) {
  const I8 under = x < -126.0f;
  x = vclamp(x, -126.0f, 126.0f);
  const F8 n = vfloor(x + 0.5f);
  const F8 f = x - n;
  F8 p = splat(1.535336188319500e-4f);
  p = p * f + 1.339887440266574e-3f;
  p = p * f + 9.618437357674640e-3f;
  p = p * f + 5.550332471162809e-2f;
  p = p * f + 2.402264791363012e-1f;
  p = p * f + 6.931472028550421e-1f;
  p = p * f + 1.0f;
  const F8 r = p * fromBits((toInt(n) + 127) << 23);
  return under ? F8{} : r;
}
// log2(x) for normal x > 0 (Cephes' logf: ln(1 + t) = t − t²/2 + t³·P(t) for the mantissa
// 1 + t in [√½, √2))
inline F8 vlog2(F8 x) {
  const I8 bits = bitsOf(x);
  I8 e = ((bits >> 23) & 0xFF) - 127;
  F8 m = fromBits((bits & 0x7FFFFF) | 0x3F800000);
  const I8 big = m > 1.41421356f;
  m = big ? m * 0.5f : m;
  e = big ? e + 1 : e;
  const F8 t = m - 1.0f, z = t * t;
  F8 y = splat(7.0376836292e-2f);
  y = y * t - 1.1514610310e-1f;
  y = y * t + 1.1676998740e-1f;
  y = y * t - 1.2420140846e-1f;
  y = y * t + 1.4249322787e-1f;
  y = y * t - 1.6668057665e-1f;
  y = y * t + 2.0000714765e-1f;
  y = y * t - 2.4999993993e-1f;
  y = y * t + 3.3333331174e-1f;
  const F8 ln = t + (y * t * z - 0.5f * z);
  return toFloat(e) + ln * 1.44269504088896341f;
}
// x^e for x ≥ 0 and e > 0 (0 at x = 0, as GLSL's pow gives on GPUs)
inline F8 vpow(F8 x, float e) {
  const F8 r = vexp2(e * vlog2(vmax(x, splat(FLT_MIN))));
  return x > 0.0f ? r : F8{};
}

// 8 halves h[idx] as floats (h read as 32-bit words: one spare half at the end)
inline F8 gatherHalf(const std::uint16_t* h, I8 idx) {
#if defined(__AVX2__) && defined(__F16C__)
  __m256i g = _mm256_i32gather_epi32(reinterpret_cast<const int*>(h), (__m256i)idx, 2);
  g = _mm256_and_si256(g, _mm256_set1_epi32(0xFFFF));
  const __m128i packed =
      _mm_packus_epi32(_mm256_castsi256_si128(g), _mm256_extracti128_si256(g, 1));
  return (F8)_mm256_cvtph_ps(packed);
#else
  F8 r;
  for (int l = 0; l < kW; ++l) {
    _Float16 v;
    std::memcpy(&v, &h[idx[l]], sizeof v);
    r[l] = static_cast<float>(v);
  }
  return r;
#endif
}

// bilinear filtering of an n × n map at texture coordinates (u, v) in [0, 1], clamped to
// the edge (GL_LINEAR, GL_CLAMP_TO_EDGE): the four texels' indices and the weights
struct Bilinear {
  I8 i00, i10, i01, i11;
  F8 fx, fy;
  F8 mix(F8 a00, F8 a10, F8 a01, F8 a11) const {
    return (1.0f - fy) * ((1.0f - fx) * a00 + fx * a10) + fy * ((1.0f - fx) * a01 + fx * a11);
  }
};
Bilinear bilinearAt(F8 u, F8 v, int n) {
  const float fn = static_cast<float>(n);
  const F8 su = u * fn - 0.5f, sv = v * fn - 0.5f;
  const F8 x0 = vfloor(su), y0 = vfloor(sv);
  const I8 xi = toInt(x0), yi = toInt(y0);
  const I8 xa = vclamp(xi, 0, n - 1), xb = vclamp(xi + 1, 0, n - 1);
  const I8 ya = vclamp(yi, 0, n - 1) * n, yb = vclamp(yi + 1, 0, n - 1) * n;
  return {ya + xa, ya + xb, yb + xa, yb + xb, su - x0, sv - y0};
}

struct V3 {
  F8 x, y, z;
};
inline F8 dot(const V3& a, const V3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline F8 dot(const V3& a, const float* b) {
  return a.x * b[0] + a.y * b[1] + a.z * b[2];
}
inline V3 normalized(const V3& a) {
  const F8 inv = vrsqrt(dot(a, a));
  return {a.x * inv, a.y * inv, a.z * inv};
}

// common.glsl's shadowOpacity: the opacity in front of world points w along the key light
F8 shadowOpacity(const FrameBlock& f, const OpacityMapsView& maps, const V3& w) {
  const float* m = f.light_view_proj;  // column-major
  const auto row = [&](int r) { return w.x * m[r] + w.y * m[4 + r] + w.z * m[8 + r] + m[12 + r]; };
  const F8 lu = row(0) * 0.5f + 0.5f, lv = row(1) * 0.5f + 0.5f;
  const F8 lz = clamp01(row(2) * 0.5f + 0.5f);
  const I8 inside = (lu >= 0.0f) & (lu <= 1.0f) & (lv >= 0.0f) & (lv <= 1.0f);
  // where the layers start (layerCoordinate)
  const Bilinear s = bilinearAt(lu, lv, maps.start_size);
  const F8 start = s.mix(gather(maps.start, s.i00), gather(maps.start, s.i10),
                         gather(maps.start, s.i01), gather(maps.start, s.i11));
  const int layers = static_cast<int>(f.shadow[0]);
  const F8 z = vsqrt(vmax(lz - start, splat(0.0f))) * f.shadow[0] - f.shadow[2];
  const F8 zi = vmin(vfloor(z), splat(static_cast<float>(layers)));
  const I8 i = toInt(vmax(zi, splat(0.0f)));
  const F8 frac = z - zi;
  // layer k of the maps at the four texels (slice k / 4, channel k % 4)
  const Bilinear b = bilinearAt(lu, lv, maps.size);
  const int texels = maps.size * maps.size;
  const auto layer = [&](I8 k) {
    const I8 base = (k >> 2) * texels;
    const I8 ch = k & 3;
    const auto at = [&](I8 t) { return gatherHalf(maps.maps, (base + t) * 4 + ch); };
    return b.mix(at(b.i00), at(b.i10), at(b.i01), at(b.i11));
  };
  const F8 o0 = i > 0 ? layer(vclamp(i - 1, 0, layers - 1)) : F8{};
  const F8 o1 = layer(vclamp(i, 0, layers - 1));
  const F8 mixed = o0 + (o1 - o0) * (i >= layers ? F8{} : frac);
  return inside & (z > 0.0f) ? mixed : F8{};
}

// common.glsl's kajiyaKay for light direction L and colour `light`: t1 and t2 the tangent
// shifted toward and away from the normal (the same for every light)
[[gnu::always_inline]] inline V3 kajiyaKay(const FrameBlock& f, const V3& T, const V3& V,
                                           const V3& N, const V3& t1, const V3& t2, const float* L,
                                           const float* light, const V3& base) {
  const F8 tl = dot(T, L);
  const F8 diffuse = vsqrt(vmax(1.0f - tl * tl, splat(0.0f)));
  const V3 H = normalized({V.x + L[0], V.y + L[1], V.z + L[2]});
  const F8 th1 = dot(t1, H), th2 = dot(t2, H);
  // pow(sqrt(1 − th²), shininess) = (1 − th²)^(shininess / 2)
  const F8 s1 = vpow(vmax(1.0f - th1 * th1, splat(0.0f)), 0.5f * f.spec[2]);
  const F8 s2 = vpow(vmax(1.0f - th2 * th2, splat(0.0f)), 0.5f * f.spec[3]);
  const F8 nl = dot(N, L);
  // smoothstep(−0.1, 0.2, nl + 0.3)
  const F8 st = clamp01((nl + 0.4f) * (1.0f / 0.3f));
  const F8 facing = st * st * (3.0f - 2.0f * st);
  const F8 volume = 0.35f + 0.65f * clamp01(nl * 0.5f + 0.5f);
  const F8 k_diffuse = diffuse * volume + 2.0f * f.spec[1] * s2 * facing;
  const F8 k_white = f.spec[0] * s1 * facing;
  return {light[0] * (base.x * k_diffuse + k_white), light[1] * (base.y * k_diffuse + k_white),
          light[2] * (base.z * k_diffuse + k_white)};
}

// the GLSL overlayColor of a level
void overlayColor(std::uint32_t level, float* rgb) {
  static const float colors[3][3] = {
      {0.9f, 0.15f, 0.1f}, {0.15f, 0.8f, 0.15f}, {0.15f, 0.35f, 0.95f}};
  const float* c = colors[std::min(level, 2u)];
  rgb[0] = c[0];
  rgb[1] = c[1];
  rgb[2] = c[2];
}

}  // namespace

void shadeStrandPoints(const FrameBlock& f, const OpacityMapsView& maps, const float* px,
                       const float* py, const float* pz, const float* tx, const float* ty,
                       const float* tz, const std::vector<ShadingCurve>& curves, int count,
                       std::vector<std::uint32_t>& out) {
  out.resize(static_cast<std::size_t>(std::max(count, 0)));
  if (count <= 0) return;
  const bool shadows = f.params[2] > 0.5f && maps.maps && maps.start && maps.size > 0 &&
                       maps.start_size > 0 && f.shadow[0] >= 1.0f;
  const bool overlay = f.misc[0] > 0.5f;
  const float shift = f.params[0];
  const F8 lane = {0, 1, 2, 3, 4, 5, 6, 7};
  // curve by curve, eight points at a time (a curve's last block repeats its last point)
  tbb::parallel_for(
      tbb::blocked_range<int>(0, static_cast<int>(curves.size()), 16), [&](const auto& range) {
        for (int ci = range.begin(); ci != range.end(); ++ci) {
          const ShadingCurve& c = curves[ci];
          const int end = std::min(c.first + c.count, count);
          // root to tip colour, the strand's brightness, the overlay
          float root[3], tip[3];
          for (int a = 0; a < 3; ++a) {
            root[a] = f.root_color[a] * c.brightness;
            tip[a] = f.tip_color[a] * c.brightness;
          }
          float tint[3];
          overlayColor(c.flags & 3u, tint);
          const float inv_span = 1.0f / static_cast<float>(std::max(c.count, 2) - 1);
          for (int i0 = c.first; i0 < end; i0 += kW) {
            alignas(32) float in[6][kW];
            const float* src[6] = {px, py, pz, tx, ty, tz};
            if (i0 + kW <= end) {
              for (int a = 0; a < 6; ++a) std::memcpy(in[a], src[a] + i0, sizeof in[a]);
            } else {
              for (int l = 0; l < kW; ++l)
                for (int a = 0; a < 6; ++a) in[a][l] = src[a][std::min(i0 + l, end - 1)];
            }
            const auto load = [](const float* v) {
              F8 r;
              std::memcpy(&r, v, sizeof r);
              return r;
            };
            const V3 P{load(in[0]), load(in[1]), load(in[2])};
            const F8 u = (lane + static_cast<float>(i0 - c.first)) * inv_span;
            V3 B{root[0] + (tip[0] - root[0]) * u, root[1] + (tip[1] - root[1]) * u,
                 root[2] + (tip[2] - root[2]) * u};
            if (overlay) {
              B.x += (tint[0] - B.x) * 0.75f;
              B.y += (tint[1] - B.y) * 0.75f;
              B.z += (tint[2] - B.z) * 0.75f;
            }
            const V3 T = normalized({load(in[3]), load(in[4]), load(in[5])});
            const V3 V =
                normalized({f.camera_pos[0] - P.x, f.camera_pos[1] - P.y, f.camera_pos[2] - P.z});
            const F8 vt = dot(V, T);
            const V3 N = normalized(
                {V.x - vt * T.x + 1e-6f, V.y - vt * T.y + 1e-6f, V.z - vt * T.z + 1e-6f});
            const V3 t1 = normalized({T.x + shift * N.x, T.y + shift * N.y, T.z + shift * N.z});
            const V3 t2 = normalized(
                {T.x - 2.0f * shift * N.x, T.y - 2.0f * shift * N.y, T.z - 2.0f * shift * N.z});
            const F8 transmittance =
                shadows ? vexp2(shadowOpacity(f, maps, P) * -1.44269504088896341f) : splat(1.0f);
            const V3 key = kajiyaKay(f, T, V, N, t1, t2, f.key_dir, f.key_color, B);
            const V3 fill = kajiyaKay(f, T, V, N, t1, t2, f.fill_dir, f.fill_color, B);
            const float ambient = f.root_color[3];
            // gamma-encoded, packed as packUnorm4x8 (alpha 1)
            const auto channel = [&](F8 b, F8 k, F8 fl) {
              const F8 e = vpow(clamp01(b * ambient + transmittance * k + fl), 1.0f / 2.2f);
              return toInt(e * 255.0f + 0.5f);
            };
            const I8 red = channel(B.x, key.x, fill.x), green = channel(B.y, key.y, fill.y),
                     blue = channel(B.z, key.z, fill.z);
            const I8 packed = red | (green << 8) | (blue << 16) | static_cast<int>(0xFF000000u);
            const int n = std::min(kW, end - i0);
            for (int l = 0; l < n; ++l)
              out[static_cast<std::size_t>(i0 + l)] = static_cast<std::uint32_t>(packed[l]);
          }
        }
      });
}

}  // namespace hairlod::render
