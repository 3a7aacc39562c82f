#pragma once
// The procedural texture that gives strips and clusters the look of strands (paper §6: a
// colour texture and an alpha texture, here one RGBA texture): x runs across the strands
// (the surface's v, repeated), y along them (u, root → tip).
//  - alpha: `strands` thin strands across the tile, each with a soft (Gaussian) profile a
//    little over a texel wide, ending at its own length near the tip so the edge is ragged;
//  - colour: each strand's brightness varied around 1 (as the model varies strands),
//    stored as rgb = brightness / 2 so that brightness up to 2 fits.

#include <cstdint>
#include <vector>

namespace hairlod::render {

struct StrandTexture {
  int width = 0, height = 0;       // texels: across × along
  int strands = 0;                 // strands across one tile
  std::vector<std::uint8_t> rgba;  // (width·height·4), row y = along
  float mean_alpha = 0.0f;         // mean coverage (the shadow weight divides it out)
};

StrandTexture makeStrandTexture(int width = 256, int height = 256, int strands = 32,
                                unsigned seed = 7);

}  // namespace hairlod::render
