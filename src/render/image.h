#pragma once
// An 8-bit RGB image, top row first (as PNG and video frames store it).

#include <cstdint>
#include <vector>

namespace hairlod::render {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // (width·height·3)

  const std::uint8_t* pixel(int x, int y) const {
    return rgb.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  }
};

}  // namespace hairlod::render
