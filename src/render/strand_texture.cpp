#include "render/strand_texture.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace hairlod::render {

StrandTexture makeStrandTexture(int width, int height, int strands, unsigned seed) {
  StrandTexture t;
  t.width = width;
  t.height = height;
  t.strands = strands;
  std::vector<float> alpha(static_cast<std::size_t>(width) * height, 0.0f);
  std::vector<float> bright(alpha.size(), 0.0f), weight(alpha.size(), 0.0f);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const float spacing = static_cast<float>(width) / static_cast<float>(strands);
  const float sigma = std::max(0.6f, 0.22f * spacing);
  for (int s = 0; s < strands; ++s) {
    // a jittered position across, a slow sideways drift along, its own length and shade
    const float x0 = (static_cast<float>(s) + 0.25f + 0.5f * u01(rng)) * spacing;
    const float drift = (u01(rng) - 0.5f) * spacing;
    const float end = 0.82f + 0.18f * u01(rng);
    const float shade = 0.8f + 0.4f * u01(rng);
    for (int y = 0; y < height; ++y) {
      const float v = (static_cast<float>(y) + 0.5f) / static_cast<float>(height);
      if (v > end) break;
      const float taper = std::clamp((end - v) / 0.08f, 0.0f, 1.0f);  // thins toward its end
      const float xc = x0 + drift * v;
      for (int dx = -3 * static_cast<int>(sigma) - 2; dx <= 3 * static_cast<int>(sigma) + 2; ++dx) {
        const int x = (static_cast<int>(std::floor(xc)) + dx + width) % width;
        float d = static_cast<float>(static_cast<int>(std::floor(xc)) + dx) + 0.5f - xc;
        const float a = taper * std::exp(-0.5f * d * d / (sigma * sigma));
        const std::size_t i = static_cast<std::size_t>(y) * width + x;
        alpha[i] = 1.0f - (1.0f - alpha[i]) * (1.0f - a);  // strands over each other
        bright[i] += a * shade * (0.9f + 0.2f * std::sin(v * 23.0f + static_cast<float>(s)));
        weight[i] += a;
      }
    }
  }
  t.rgba.resize(alpha.size() * 4);
  double sum = 0.0;
  for (std::size_t i = 0; i < alpha.size(); ++i) {
    const float b = weight[i] > 1e-6f ? bright[i] / weight[i] : 1.0f;
    const auto byte = [](float x) {
      return static_cast<std::uint8_t>(std::clamp(x, 0.0f, 1.0f) * 255.0f + 0.5f);
    };
    t.rgba[4 * i + 0] = t.rgba[4 * i + 1] = t.rgba[4 * i + 2] = byte(0.5f * b);
    t.rgba[4 * i + 3] = byte(alpha[i]);
    sum += alpha[i];
  }
  t.mean_alpha = static_cast<float>(sum / static_cast<double>(alpha.size()));
  return t;
}

}  // namespace hairlod::render
