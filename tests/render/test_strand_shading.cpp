// The CPU's strand point shading against strandPointColor (render/shaders/common.glsl)
// written out again here in double, line by line, on random frames, opacity maps and points;
// and thread-count independence. Pure CPU: no GL context needed.

#include "render/strand_shading.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace hairlod::render {
namespace {

using V = Eigen::Vector3d;

struct Scene {
  FrameBlock f{};
  int size = 16, layers = 16, start_size = 8;
  std::vector<std::uint16_t> maps;  // halves, slice-major, one spare value
  std::vector<float> start;
  std::vector<float> px, py, pz, tx, ty, tz;
  std::vector<std::uint32_t> point_curve;
  std::vector<ShadingCurve> curves;

  OpacityMapsView view() const { return {size, layers, maps.data(), start_size, start.data()}; }
};

std::uint16_t toHalf(float v) {
  const _Float16 h = static_cast<_Float16>(v);
  std::uint16_t bits;
  std::memcpy(&bits, &h, sizeof bits);
  return bits;
}
double fromHalf(std::uint16_t bits) {
  _Float16 h;
  std::memcpy(&h, &bits, sizeof h);
  return static_cast<double>(h);
}

Scene randomScene(std::mt19937& rng, int points, bool shadows, bool overlay) {
  std::uniform_real_distribution<float> u01(0.0f, 1.0f), sym(-1.0f, 1.0f);
  Scene s;
  FrameBlock& f = s.f;
  const auto unit = [&](float* out) {
    Eigen::Vector3f v(sym(rng), sym(rng), sym(rng));
    if (v.norm() < 1e-2f) v = Eigen::Vector3f(0, 1, 0);
    v.normalize();
    out[0] = v.x();
    out[1] = v.y();
    out[2] = v.z();
  };
  const auto colour = [&](float* out, float scale) {
    for (int a = 0; a < 3; ++a) out[a] = u01(rng) * scale;
  };
  // the camera a few units off the points' box
  f.camera_pos[0] = 3.0f * sym(rng);
  f.camera_pos[1] = 3.0f * sym(rng);
  f.camera_pos[2] = 4.0f + u01(rng);
  unit(f.key_dir);
  unit(f.fill_dir);
  colour(f.key_color, 1.5f);
  colour(f.fill_color, 0.6f);
  colour(f.root_color, 0.6f);
  colour(f.tip_color, 0.8f);
  f.root_color[3] = 0.05f + 0.2f * u01(rng);  // ambient
  f.spec[0] = 0.5f * u01(rng);
  f.spec[1] = 0.5f * u01(rng);
  f.spec[2] = 5.0f + 200.0f * u01(rng);
  f.spec[3] = 2.0f + 50.0f * u01(rng);
  f.params[0] = 0.2f * sym(rng);  // highlight shift
  f.params[2] = shadows ? 1.0f : 0.0f;
  f.shadow[0] = static_cast<float>(s.layers);
  f.shadow[2] = 0.5f;
  f.misc[0] = overlay ? 1.0f : 0.0f;
  // light clip: a random affine map taking the box [-1, 1]³ to about [-1.3, 1.3]³ (some
  // points off the maps)
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) f.light_view_proj[4 * c + r] = 0.6f * sym(rng);
  for (int r = 0; r < 3; ++r) f.light_view_proj[12 + r] = 0.2f * sym(rng);
  f.light_view_proj[15] = 1.0f;
  // maps of random opacities up to 3, starts up to 0.6 of the depth
  const int slices = (s.layers + 3) / 4;
  s.maps.resize(static_cast<std::size_t>(s.size) * s.size * slices * 4 + 1);
  for (auto& h : s.maps) h = toHalf(3.0f * u01(rng));
  s.start.resize(static_cast<std::size_t>(s.start_size) * s.start_size);
  for (float& v : s.start) v = 0.6f * u01(rng);
  // curves of 2-40 points
  while (static_cast<int>(s.px.size()) < points) {
    ShadingCurve c;
    c.first = static_cast<int>(s.px.size());
    c.count = std::min(2 + static_cast<int>(u01(rng) * 39.0f), points - c.first);
    c.brightness = 0.7f + 0.6f * u01(rng);
    c.flags = static_cast<std::uint32_t>(u01(rng) * 3.0f) | (u01(rng) < 0.2f ? 4u : 0u);
    for (int k = 0; k < c.count; ++k) {
      s.px.push_back(sym(rng));
      s.py.push_back(sym(rng));
      s.pz.push_back(sym(rng));
      s.tx.push_back(sym(rng));
      s.ty.push_back(sym(rng));
      s.tz.push_back(sym(rng) + 0.1f);
      s.point_curve.push_back(static_cast<std::uint32_t>(s.curves.size()));
    }
    s.curves.push_back(c);
  }
  return s;
}

// common.glsl in double
struct Reference {
  const Scene& s;
  const FrameBlock& f = s.f;

  static V vec(const float* v) { return {v[0], v[1], v[2]}; }
  // GL_LINEAR with GL_CLAMP_TO_EDGE on an n × n map, value(x, y)
  template <class Value>
  static double bilinear(int n, double u, double v, const Value& value) {
    const double su = u * n - 0.5, sv = v * n - 0.5;
    const double x0 = std::floor(su), y0 = std::floor(sv);
    const double fx = su - x0, fy = sv - y0;
    const auto cl = [n](double i) { return std::clamp(static_cast<int>(i), 0, n - 1); };
    const int xa = cl(x0), xb = cl(x0 + 1), ya = cl(y0), yb = cl(y0 + 1);
    return (1 - fy) * ((1 - fx) * value(xa, ya) + fx * value(xb, ya)) +
           fy * ((1 - fx) * value(xa, yb) + fx * value(xb, yb));
  }
  double shadowOpacity(const V& w) const {
    if (f.params[2] < 0.5f) return 0.0;
    const float* m = f.light_view_proj;
    double l[3];
    for (int r = 0; r < 3; ++r)
      l[r] = (m[r] * w.x() + m[4 + r] * w.y() + m[8 + r] * w.z() + m[12 + r]) * 0.5 + 0.5;
    if (l[0] < 0 || l[1] < 0 || l[0] > 1 || l[1] > 1) return 0.0;
    const int layers = static_cast<int>(f.shadow[0]);
    const double start = bilinear(s.start_size, l[0], l[1], [&](int x, int y) {
      return static_cast<double>(s.start[static_cast<std::size_t>(y) * s.start_size + x]);
    });
    const double z =
        std::sqrt(std::max(std::clamp(l[2], 0.0, 1.0) - start, 0.0)) * f.shadow[0] - f.shadow[2];
    if (z <= 0.0) return 0.0;
    const int i = std::min(static_cast<int>(std::floor(z)), layers);
    const double frac = z - i;
    const auto tex = [&](int k) {
      return bilinear(s.size, l[0], l[1], [&](int x, int y) {
        const std::size_t t = static_cast<std::size_t>(k / 4) * s.size * s.size +
                              static_cast<std::size_t>(y) * s.size + x;
        return fromHalf(s.maps[t * 4 + k % 4]);
      });
    };
    const double o0 = i > 0 ? tex(i - 1) : 0.0;
    const double o1 = tex(std::min(i, layers - 1));
    return o0 + (o1 - o0) * (i >= layers ? 0.0 : frac);
  }
  V kajiyaKay(const V& T, const V& Vw, const V& N, const V& L, const V& light,
              const V& base) const {
    const double tl = T.dot(L);
    const double diffuse = std::sqrt(std::max(1 - tl * tl, 0.0));
    const V H = (L + Vw).normalized();
    const V t1 = (T + f.params[0] * N).normalized();
    const V t2 = (T - 2.0 * f.params[0] * N).normalized();
    const double th1 = t1.dot(H), th2 = t2.dot(H);
    const double s1 = std::pow(std::sqrt(std::max(1 - th1 * th1, 0.0)), f.spec[2]);
    const double s2 = std::pow(std::sqrt(std::max(1 - th2 * th2, 0.0)), f.spec[3]);
    const double st = std::clamp((L.dot(N) + 0.3 + 0.1) / 0.3, 0.0, 1.0);
    const double facing = st * st * (3 - 2 * st);
    const double volume = 0.35 + 0.65 * std::clamp(N.dot(L) * 0.5 + 0.5, 0.0, 1.0);
    const double kx = diffuse, ky = f.spec[0] * s1 * facing, kz = 2 * f.spec[1] * s2 * facing;
    return light.cwiseProduct(base * (kx * volume + kz) + V::Constant(ky));
  }
  // strandPointColor, encoded and packed to 0..255 per channel
  Eigen::Vector3i color(int k) const {
    const ShadingCurve& c = s.curves[s.point_curve[k]];
    const double u = static_cast<double>(k - c.first) / (std::max(c.count, 2) - 1);
    V base = (vec(f.root_color) + (vec(f.tip_color) - vec(f.root_color)) * u) * c.brightness;
    if (f.misc[0] > 0.5f) {
      const std::uint32_t level = c.flags & 3u;
      const V tint = level == 0   ? V(0.9, 0.15, 0.1)
                     : level == 1 ? V(0.15, 0.8, 0.15)
                                  : V(0.15, 0.35, 0.95);
      base += (tint - base) * 0.75;
    }
    const V p(s.px[k], s.py[k], s.pz[k]);
    const V T = V(s.tx[k], s.ty[k], s.tz[k]).normalized();
    const V Vw = (vec(f.camera_pos) - p).normalized();
    const V N = (Vw - Vw.dot(T) * T + V::Constant(1e-6)).normalized();
    const double transmittance = std::exp(-shadowOpacity(p));
    V col = base * f.root_color[3];
    col += transmittance * kajiyaKay(T, Vw, N, vec(f.key_dir), vec(f.key_color), base);
    col += kajiyaKay(T, Vw, N, vec(f.fill_dir), vec(f.fill_color), base);
    Eigen::Vector3i out;
    for (int a = 0; a < 3; ++a)
      out[a] = static_cast<int>(std::pow(std::clamp(col[a], 0.0, 1.0), 1.0 / 2.2) * 255.0 + 0.5);
    return out;
  }
};

std::vector<std::uint32_t> shade(const Scene& s) {
  std::vector<std::uint32_t> out;
  shadeStrandPoints(s.f, s.view(), s.px.data(), s.py.data(), s.pz.data(), s.tx.data(), s.ty.data(),
                    s.tz.data(), s.curves, static_cast<int>(s.px.size()), out);
  return out;
}

TEST(StrandShading, MatchesTheShaderWrittenOutInDouble) {
  // float against double: a channel may round to the neighbouring step where the exact
  // value lies within float error of a half step, rarely; anything more is a defect (a
  // 1e-3 error in pow or exp would show in several percent of the channels)
  std::mt19937 rng(20261218);
  long channels = 0, off_by_one = 0, shadowed = 0;
  for (int round = 0; round < 12; ++round) {
    const Scene s = randomScene(rng, 2003, round % 4 != 3, round % 3 == 1);
    const std::vector<std::uint32_t> got = shade(s);
    ASSERT_EQ(got.size(), s.px.size());
    const Reference ref{s};
    for (int k = 0; k < static_cast<int>(got.size()); ++k) {
      const Eigen::Vector3i want = ref.color(k);
      if (ref.shadowOpacity(V(s.px[k], s.py[k], s.pz[k])) > 0.0) ++shadowed;
      EXPECT_EQ(got[k] >> 24, 255u);
      for (int a = 0; a < 3; ++a) {
        const int have = static_cast<int>(got[k] >> (8 * a) & 0xFFu);
        ++channels;
        if (have != want[a]) ++off_by_one;
        ASSERT_LE(std::abs(have - want[a]), 1)
            << "round " << round << " point " << k << " channel " << a;
      }
    }
  }
  EXPECT_LT(static_cast<double>(off_by_one) / static_cast<double>(channels), 2e-3)
      << off_by_one << " of " << channels << " channels one step off";
  // the random light map puts most points in shadow, some off the maps
  EXPECT_GT(shadowed, 10000);
}

TEST(StrandShading, DoesNotDependOnTheThreadCount) {
  std::mt19937 rng(7);
  const Scene s = randomScene(rng, 30000, true, false);
  std::vector<std::uint32_t> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = shade(s);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = shade(s);
  }
  EXPECT_EQ(one, two);
}

}  // namespace
}  // namespace hairlod::render
