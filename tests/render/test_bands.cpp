// binByBands: the counting sort that hands the CPU rasterisers' bands their items, against
// a plain pass over the items, on enough items for many chunks, with one and two threads.

#include "render/bands.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>
#include <vector>

namespace hairlod::render {
namespace {

TEST(BinByBands, PlacesEveryItemInEachBandItReachesInItemOrder) {
  constexpr int kItems = 100000, kBands = 23, kRows = 8;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> row(0, kBands * kRows - 1), span(0, 20), keep(0, 9);
  std::vector<int> lo(kItems), hi(kItems);
  std::vector<bool> in(kItems);
  for (int i = 0; i < kItems; ++i) {
    lo[i] = row(rng);
    hi[i] = std::min(lo[i] + span(rng), kBands * kRows - 1);
    in[i] = keep(rng) != 0;  // a tenth left out
  }
  const auto rows = [&](int i, int& l, int& h) {
    l = lo[i];
    h = hi[i];
    return static_cast<bool>(in[i]);
  };
  // the reference: band by band, the items in order
  std::vector<int> want_first{0}, want;
  for (int b = 0; b < kBands; ++b) {
    for (int i = 0; i < kItems; ++i)
      if (in[i] && lo[i] / kRows <= b && b <= hi[i] / kRows) want.push_back(i);
    want_first.push_back(static_cast<int>(want.size()));
  }
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    std::vector<int> first, counts, got;
    binByBands(kItems, kBands, kRows, rows, first, counts, got);
    EXPECT_EQ(first, want_first) << threads << " threads";
    EXPECT_EQ(got, want) << threads << " threads";
  }
}

}  // namespace
}  // namespace hairlod::render
