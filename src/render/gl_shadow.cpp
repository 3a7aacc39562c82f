#include "render/gl_shadow.h"

#include <algorithm>
#include <array>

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

void OpacityShadowMap::buildStart(const lod::HairGeometry& g, const Eigen::Matrix4f& light) {
  const int n = start_size_;
  const std::size_t texels = static_cast<std::size_t>(n) * n;
  nearest_.assign(texels, 1.0f);
  // light clip → [0, 1]: texel coordinates and depth, as the shaders see them
  const Eigen::Matrix4f m = light;
  const float h = 0.5f * static_cast<float>(n);
  const auto add = [&](const float* x, const float* y, const float* z, std::size_t count) {
    for (std::size_t i = 0; i < count; ++i) {
      const float u = (m(0, 0) * x[i] + m(0, 1) * y[i] + m(0, 2) * z[i] + m(0, 3) + 1.0f) * h;
      const float v = (m(1, 0) * x[i] + m(1, 1) * y[i] + m(1, 2) * z[i] + m(1, 3) + 1.0f) * h;
      const float d = 0.5f * (m(2, 0) * x[i] + m(2, 1) * y[i] + m(2, 2) * z[i] + m(2, 3) + 1.0f);
      const int iu = std::clamp(static_cast<int>(u), 0, n - 1);
      const int iv = std::clamp(static_cast<int>(v), 0, n - 1);
      float& s = nearest_[static_cast<std::size_t>(iv) * n + iu];
      s = std::min(s, d);
    }
  };
  add(g.px.data(), g.py.data(), g.pz.data(), g.px.size());
  add(g.sx.data(), g.sy.data(), g.sz.data(), g.sx.size());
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

void OpacityShadowMap::beginPass() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, size_, size_);
  const float zero[4] = {0, 0, 0, 0};
  for (int s = 0; s < slices_; ++s) glClearNamedFramebufferfv(fbo_, GL_COLOR, s, zero);
}

}  // namespace hairlod::render
