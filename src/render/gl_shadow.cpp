#include "render/gl_shadow.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#if defined(__F16C__)
#include <immintrin.h>
#endif

#include "render/bands.h"
#include "render/gl_context.h"

namespace hairlod::render {

void OpacityShadowMap::create(int size, int layers) {
  destroy();
  size_ = size;
  layers_ = std::clamp(layers, 4, 32);
  slices_ = slicesFor(layers_);
  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &texture_);
  glTextureStorage3D(texture_, 1, GL_RGBA16F, size_, size_, slices_);
  glTextureParameteri(texture_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(texture_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(texture_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  start_size_ = std::max(size_ / 2, 8);
  glCreateTextures(GL_TEXTURE_2D, 1, &start_);
  glTextureStorage2D(start_, 1, GL_R32F, start_size_, start_size_);
  glTextureParameteri(start_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(start_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(start_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(start_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glCreateFramebuffers(1, &fbo_);
  std::array<GLenum, 8> buffers{};
  for (int s = 0; s < slices_; ++s) {
    glNamedFramebufferTextureLayer(fbo_, GL_COLOR_ATTACHMENT0 + s, texture_, 0, s);
    buffers[s] = GL_COLOR_ATTACHMENT0 + s;
  }
  glNamedFramebufferDrawBuffers(fbo_, slices_, buffers.data());
  if (glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw RenderError("opacity shadow maps: incomplete framebuffer (" + std::to_string(layers_) +
                      " layers of " + std::to_string(size_) + " texels)");
}

int OpacityShadowMap::slicesFor(int layers) {
  return (std::clamp(layers, 4, 32) + 3) / 4;
}

void OpacityShadowMap::destroy() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (texture_) glDeleteTextures(1, &texture_);
  if (start_) glDeleteTextures(1, &start_);
  fbo_ = texture_ = start_ = 0;
}

Eigen::Matrix4f OpacityShadowMap::fit(const DrawList& list) {
  // light frame: z toward the light, x and y across
  const Vec3 l = list.key.direction.normalized();
  const Vec3 helper = std::abs(l.y()) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  const Vec3 x = helper.cross(l).normalized();
  const Vec3 y = l.cross(x);
  // across: hair and head; depth (distance from the light, −z): the hair
  float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f, d0 = 1e30f, d1 = -1e30f;
  const auto grow = [&](const Vec3& lo, const Vec3& hi, bool depth) {
    for (int c = 0; c < 8; ++c) {
      const Vec3 p((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z());
      x0 = std::min(x0, x.dot(p));
      x1 = std::max(x1, x.dot(p));
      y0 = std::min(y0, y.dot(p));
      y1 = std::max(y1, y.dot(p));
      if (depth) {
        d0 = std::min(d0, -l.dot(p));
        d1 = std::max(d1, -l.dot(p));
      }
    }
  };
  grow(list.hair_lo, list.hair_hi, true);
  if (list.head) grow(list.head_lo, list.head_hi, false);
  // square texels, a small margin so nothing sits on the edge
  const float cx = 0.5f * (x0 + x1), cy = 0.5f * (y0 + y1);
  const float half = 0.5f * std::max({x1 - x0, y1 - y0, 1e-3f}) * 1.02f;
  const float dm = std::max(d1 - d0, 1e-3f);
  texel_m_ = 2.0f * half / static_cast<float>(size_);
  depth_m_ = dm;
  Eigen::Matrix4f m = Eigen::Matrix4f::Zero();
  m.row(0).head<3>() = x.transpose() / half;
  m(0, 3) = -cx / half;
  m.row(1).head<3>() = y.transpose() / half;
  m(1, 3) = -cy / half;
  // depth d ∈ [d0, d0 + dm] → clip z ∈ [−1, 1]
  m.row(2).head<3>() = -l.transpose() * (2.0f / dm);
  m(2, 3) = -2.0f * d0 / dm - 1.0f;
  m(3, 3) = 1.0f;
  return m;
}

void OpacityShadowMap::project(const Eigen::Matrix4f& m, const float* x, const float* y,
                               const float* z, std::size_t count) {
  pu_.resize(count);
  pv_.resize(count);
  pd_.resize(count);
  const float h = 0.5f * static_cast<float>(size_);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 8192), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      pu_[i] = (m(0, 0) * x[i] + m(0, 1) * y[i] + m(0, 2) * z[i] + m(0, 3) + 1.0f) * h;
      pv_[i] = (m(1, 0) * x[i] + m(1, 1) * y[i] + m(1, 2) * z[i] + m(1, 3) + 1.0f) * h;
      const float d = 0.5f * (m(2, 0) * x[i] + m(2, 1) * y[i] + m(2, 2) * z[i] + m(2, 3) + 1.0f);
      pd_[i] = std::clamp(d, 0.0f, 1.0f);
    }
  });
}

void OpacityShadowMap::buildStart(const lod::HairGeometry& g, const Eigen::Matrix4f& light) {
  const int n = start_size_;
  const std::size_t texels = static_cast<std::size_t>(n) * n;
  nearest_.assign(texels, 1.0f);
  // light clip → map texel coordinates and depth, as the shaders see them; a start texel
  // covers size / start_size of them
  const float to_start = static_cast<float>(n) / static_cast<float>(size_);
  const auto add = [&](std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      const int iu = std::clamp(static_cast<int>(pu_[i] * to_start), 0, n - 1);
      const int iv = std::clamp(static_cast<int>(pv_[i] * to_start), 0, n - 1);
      float& s = nearest_[static_cast<std::size_t>(iv) * n + iu];
      s = std::min(s, pd_[i]);
    }
  };
  // the surfaces' vertices, then the strand points (whose projection addStrands keeps)
  project(light, g.sx.data(), g.sy.data(), g.sz.data(), g.sx.size());
  add(g.sx.size());
  project(light, g.px.data(), g.py.data(), g.pz.data(), g.px.size());
  add(g.px.size());
  // each texel: the least of its 3×3 neighbourhood, so that a texel's start (and, with
  // linear filtering, the start read anywhere in it) lies in front of every point drawn in
  // it, including a segment or triangle reaching in from a neighbour
  start_texels_.resize(texels);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float s = 1.0f;
      for (int b = std::max(j - 1, 0); b <= std::min(j + 1, n - 1); ++b)
        for (int a = std::max(i - 1, 0); a <= std::min(i + 1, n - 1); ++a)
          s = std::min(s, nearest_[static_cast<std::size_t>(b) * n + a]);
      start_texels_[static_cast<std::size_t>(j) * n + i] = std::max(s, 0.0f);
    }
  glTextureSubImage2D(start_, 0, 0, 0, n, n, GL_RED, GL_FLOAT, start_texels_.data());
}

namespace {

// four non-negative floats → IEEE half (round to nearest; what the RGBA16F maps hold)
void toHalf4(const float* in, std::uint16_t* out) {
#if defined(__F16C__)
  const __m128i h = _mm_cvtps_ph(_mm_loadu_ps(in), _MM_FROUND_TO_NEAREST_INT);
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), h);
#else
  for (int c = 0; c < 4; ++c) {
    const _Float16 v = static_cast<_Float16>(in[c]);
    std::memcpy(&out[c], &v, sizeof v);
  }
#endif
}

}  // namespace

void OpacityShadowMap::addStrands(const lod::HairGeometry& g,
                                  const std::vector<std::uint32_t>& pairs,
                                  const std::vector<float>& opacity) {
  const int n = size_, layers = layers_;
  // every point in light texel coordinates and depth, as buildStart projected them
  const std::size_t points = std::min(g.px.size(), pu_.size());
  // the segments of each band of kRows rows (a segment in every band it reaches)
  constexpr int kRows = 8;
  const int bands = (n + kRows - 1) / kRows;
  const std::size_t segments = std::min(pairs.size() / 2, opacity.size());
  const auto rowsOf = [&](int i, int& lo_row, int& hi_row) {
    const std::size_t s = static_cast<std::size_t>(i);
    const std::uint32_t a = pairs[2 * s], b = pairs[2 * s + 1];
    if (a >= points || b >= points) return false;
    const float u0 = pu_[a], u1 = pu_[b], v0 = pv_[a], v1 = pv_[b];
    if (!std::isfinite(u0 + u1 + v0 + v1) || !(opacity[s] > 0.0f)) return false;
    const float lo = std::min(v0, v1), hi = std::max(v0, v1);
    if (hi < 0.0f || lo >= static_cast<float>(n)) return false;
    if (std::max(u0, u1) < 0.0f || std::min(u0, u1) >= static_cast<float>(n)) return false;
    lo_row = static_cast<int>(std::max(lo, 0.0f));
    hi_row = static_cast<int>(std::min(hi, static_cast<float>(n - 1)));
    return true;
  };
  // gathered walking the segments in order (read from each band, the points missed the
  // cache on every segment)
  binByBands(
      static_cast<int>(segments), bands, kRows, rowsOf, band_first_, band_counts_,
      [&](int count) { band_segments_.resize(static_cast<std::size_t>(count)); },
      [&](int i, int place) {
        const std::size_t s = static_cast<std::size_t>(i);
        const std::uint32_t a = pairs[2 * s], b = pairs[2 * s + 1];
        band_segments_[place] = {{pu_[a], pu_[b]}, {pv_[a], pv_[b]}, {pd_[a], pd_[b]}, opacity[s]};
      });
  // rows in groups of kGroup, the bands of a group in parallel, each group uploaded before
  // the next: the scratch holds one group's rows whatever the map's size
  constexpr int kGroup = 8 * kRows;
  const std::size_t group_texels = static_cast<std::size_t>(kGroup) * n;
  if (bins_.size() != group_texels * layers) bins_.assign(group_texels * layers, 0.0f);
  half_.resize(group_texels * slices_ * 4);
  start_full_.resize(group_texels);
  const int ns = start_size_;
  const float start_scale = static_cast<float>(ns) / static_cast<float>(n);
  for (int g0 = 0; g0 < n; g0 += kGroup) {
    const int g1 = std::min(g0 + kGroup, n);
    const std::size_t rows = static_cast<std::size_t>(g1 - g0);
    // a texel of the group's rows in the scratch
    const auto local = [&](int x, int y) { return static_cast<std::size_t>(y - g0) * n + x; };
    tbb::parallel_for(g0 / kRows, (g1 + kRows - 1) / kRows, [&](int band) {
      const int r0 = band * kRows, r1 = std::min(r0 + kRows, n);
      // the layers' start at texel centres of these rows, filtered as the shaders filter it
      // (bilinear, clamped to the edge)
      for (int y = r0; y < r1; ++y) {
        const float sy = (static_cast<float>(y) + 0.5f) * start_scale - 0.5f;
        const int y0 = static_cast<int>(std::floor(sy));
        const float fy = sy - static_cast<float>(y0);
        const int ya = std::clamp(y0, 0, ns - 1), yb = std::clamp(y0 + 1, 0, ns - 1);
        for (int x = 0; x < n; ++x) {
          const float sx = (static_cast<float>(x) + 0.5f) * start_scale - 0.5f;
          const int x0 = static_cast<int>(std::floor(sx));
          const float fx = sx - static_cast<float>(x0);
          const int xa = std::clamp(x0, 0, ns - 1), xb = std::clamp(x0 + 1, 0, ns - 1);
          const float* ra = &start_texels_[static_cast<std::size_t>(ya) * ns];
          const float* rb = &start_texels_[static_cast<std::size_t>(yb) * ns];
          start_full_[local(x, y)] = (1.0f - fy) * ((1.0f - fx) * ra[xa] + fx * ra[xb]) +
                                     fy * ((1.0f - fx) * rb[xa] + fx * rb[xb]);
        }
      }
      const float fl = static_cast<float>(layers);
      const auto deposit = [&](int x, int y, float d, float a) {
        const std::size_t t = local(x, y);
        const float k = std::sqrt(std::max(d - start_full_[t], 0.0f)) * fl;
        if (k < fl) bins_[t * layers + static_cast<std::size_t>(k)] += a;
      };
      const float fn = static_cast<float>(n);
      for (int i = band_first_[band]; i < band_first_[band + 1]; ++i) {
        const BandSegment& seg = band_segments_[i];
        const float alpha = seg.opacity;
        const float du = seg.u[1] - seg.u[0], dv = seg.v[1] - seg.v[0];
        // a one-pixel line as GL steps it: one texel per column (row) of its major axis,
        // the columns whose centres lie in [start, end)
        if (std::abs(du) >= std::abs(dv)) {
          if (du == 0.0f) continue;
          const int a = du < 0.0f ? 1 : 0, b = 1 - a;
          const float ua = seg.u[a], va = seg.v[a], da = seg.d[a];
          const float span = std::abs(du), slope = (seg.v[b] - va) / span,
                      dslope = (seg.d[b] - da) / span;
          const int c0 = static_cast<int>(std::max(std::ceil(ua - 0.5f), 0.0f));
          const int c1 = static_cast<int>(std::min(std::ceil(seg.u[b] - 0.5f), fn)) - 1;
          for (int c = c0; c <= c1; ++c) {
            const float t = static_cast<float>(c) + 0.5f - ua;
            const float y = std::floor(va + slope * t);
            if (y < static_cast<float>(r0) || y >= static_cast<float>(r1)) continue;
            deposit(c, static_cast<int>(y), da + dslope * t, alpha);
          }
        } else {
          const int a = dv < 0.0f ? 1 : 0, b = 1 - a;
          const float ua = seg.u[a], va = seg.v[a], da = seg.d[a];
          const float span = std::abs(dv), slope = (seg.u[b] - ua) / span,
                      dslope = (seg.d[b] - da) / span;
          const int c0 = static_cast<int>(std::max(std::ceil(va - 0.5f), static_cast<float>(r0)));
          const int c1 =
              static_cast<int>(std::min(std::ceil(seg.v[b] - 0.5f), static_cast<float>(r1))) - 1;
          for (int c = c0; c <= c1; ++c) {
            const float t = static_cast<float>(c) + 0.5f - va;
            const float x = std::floor(ua + slope * t);
            if (x < 0.0f || x >= fn) continue;
            deposit(static_cast<int>(x), c, da + dslope * t, alpha);
          }
        }
      }
      // map i: everything in front of boundary i (the layers summed up to i), as RGBA16F
      // slices of four; the bins are zeroed for the next frame on the way
      float run[32 + 4];
      for (int y = r0; y < r1; ++y)
        for (int x = 0; x < n; ++x) {
          const std::size_t t = local(x, y);
          float* bin = &bins_[t * layers];
          float sum = 0.0f;
          for (int k = 0; k < layers; ++k) {
            sum += bin[k];
            run[k] = sum;
            bin[k] = 0.0f;
          }
          for (int k = layers; k < slices_ * 4; ++k) run[k] = sum;
          for (int sl = 0; sl < slices_; ++sl)
            toHalf4(&run[4 * sl], &half_[(sl * rows * n + t) * 4]);
        }
    });
    glTextureSubImage3D(texture_, 0, 0, g0, 0, n, g1 - g0, slices_, GL_RGBA, GL_HALF_FLOAT,
                        half_.data());
  }
}

OpacityMapsView OpacityShadowMap::readBack() {
  const std::size_t values = static_cast<std::size_t>(size_) * size_ * slices_ * 4;
  readback_.resize(values + 2);  // spare values: the shading reads halves as 32-bit words
  glGetTextureImage(texture_, 0, GL_RGBA, GL_HALF_FLOAT,
                    static_cast<GLsizei>(values * sizeof(std::uint16_t)), readback_.data());
  readback_[values] = readback_[values + 1] = 0;
  return {size_, layers_, readback_.data(), start_size_, start_texels_.data()};
}

void OpacityShadowMap::beginPass(bool clear) const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, size_, size_);
  if (!clear) return;
  const float zero[4] = {0, 0, 0, 0};
  for (int s = 0; s < slices_; ++s) glClearNamedFramebufferfv(fbo_, GL_COLOR, s, zero);
}

}  // namespace hairlod::render
