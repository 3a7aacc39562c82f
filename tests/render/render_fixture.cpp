#include "render_fixture.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sim/step.h"
#include "style/model_builder.h"

namespace hairlod::render {
namespace {

struct ContextHolder {
  std::unique_ptr<GlContext> context;
  std::string error;
  ContextHolder() {
    try {
      context = GlContext::create();
    } catch (const RenderError& e) {
      error = e.what();
    }
  }
};

ContextHolder& holder() {
  static ContextHolder h;
  return h;
}

}  // namespace

GlContext* testContext() {
  return holder().context.get();
}
const std::string& testContextError() {
  return holder().error;
}

SceneDesc tinySceneDesc(int size) {
  SceneDesc s;
  s.name = "tiny";
  s.hair.strands = 600;
  s.hair.strips = 20;
  s.wind.speed = 0.0f;
  s.wind.gust_strength = 0.0f;
  s.camera.width = size;
  s.camera.height = size;
  s.camera.keyframes.clear();
  // behind and a little above the head, the key light from the upper right
  s.camera.position = Vec3(0.0f, 0.05f, -0.75f);
  s.camera.target = Vec3(0.0f, -0.08f, 0.0f);
  s.camera.fov_deg = 40.0f;
  s.render.msaa = 4;
  return s;
}

void prepare(TinyScene& t, const SceneDesc& desc, LodMode mode, int frames) {
  t.model = style::buildModel(desc);
  Controls controls = Controls::fromScene(t.model.scene);
  controls.lod_mode = mode;
  t.state = sim::makeState(t.model, controls);
  for (int f = 0; f < frames; ++f) sim::step(t.model, t.state, controls, 1.0 / 30.0);
  t.tables.build(t.model);
}

void renderTiny(TinyScene& t, Image& out) {
  const lod::CameraView camera = lod::evaluateCamera(t.model.scene.camera, t.state.time);
  lod::buildGeometry(t.model, t.state, camera, t.tables, t.geometry);
  buildDrawList(t.model, t.state, t.geometry, camera, t.list);
  GlRenderer r(*testContext(), t.model.scene.render, t.model.scene.camera.width,
               t.model.scene.camera.height);
  r.render(t.list, out);
}

double meanLuminance(const Image& im, int x0, int y0, int x1, int y1) {
  double sum = 0.0;
  long n = 0;
  for (int y = std::max(y0, 0); y < std::min(y1, im.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x1, im.width); ++x) {
      const std::uint8_t* p = im.pixel(x, y);
      sum += (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 255.0;
      ++n;
    }
  return n ? sum / static_cast<double>(n) : 0.0;
}

double ssim(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.width < 11 || a.height < 11) return 0.0;
  const int w = a.width, h = a.height;
  const auto lum = [&](const Image& im) {
    std::vector<double> l(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint8_t* p = im.pixel(x, y);
        l[static_cast<std::size_t>(y) * w + x] = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      }
    return l;
  };
  const std::vector<double> la = lum(a), lb = lum(b);
  // separable Gaussian window, 11 taps, σ = 1.5
  double g[11], gs = 0.0;
  for (int i = 0; i < 11; ++i) gs += g[i] = std::exp(-0.5 * (i - 5) * (i - 5) / (1.5 * 1.5));
  for (double& v : g) v /= gs;
  const auto blur = [&](const std::vector<double>& in) {
    std::vector<double> tmp(in.size()), out(in.size());
    for (int y = 0; y < h; ++y)
      for (int x = 5; x < w - 5; ++x) {
        double s = 0.0;
        for (int i = 0; i < 11; ++i) s += g[i] * in[static_cast<std::size_t>(y) * w + x + i - 5];
        tmp[static_cast<std::size_t>(y) * w + x] = s;
      }
    for (int y = 5; y < h - 5; ++y)
      for (int x = 5; x < w - 5; ++x) {
        double s = 0.0;
        for (int i = 0; i < 11; ++i) s += g[i] * tmp[static_cast<std::size_t>(y + i - 5) * w + x];
        out[static_cast<std::size_t>(y) * w + x] = s;
      }
    return out;
  };
  std::vector<double> aa(la.size()), bb(la.size()), ab(la.size());
  for (std::size_t i = 0; i < la.size(); ++i) {
    aa[i] = la[i] * la[i];
    bb[i] = lb[i] * lb[i];
    ab[i] = la[i] * lb[i];
  }
  const std::vector<double> ma = blur(la), mb = blur(lb), saa = blur(aa), sbb = blur(bb),
                            sab = blur(ab);
  const double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
  double sum = 0.0;
  long n = 0;
  for (int y = 5; y < h - 5; ++y)
    for (int x = 5; x < w - 5; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const double va = saa[i] - ma[i] * ma[i], vb = sbb[i] - mb[i] * mb[i];
      const double cov = sab[i] - ma[i] * mb[i];
      sum += ((2 * ma[i] * mb[i] + c1) * (2 * cov + c2)) /
             ((ma[i] * ma[i] + mb[i] * mb[i] + c1) * (va + vb + c2));
      ++n;
    }
  return sum / static_cast<double>(n);
}

}  // namespace hairlod::render
