#pragma once
// Items sorted into bands of rows for rasterising in parallel (a counting sort): band b's
// items take places first[b] .. first[b + 1] − 1, in item order, an item in every band its
// rows reach. Shared by the CPU rasterisers (opacity maps, strands).
//
// The items go in a fixed number of chunks (by the item count alone), counted and placed in
// parallel: chunk k's items in band b take the places after chunk k − 1's, so the places
// are those of one pass over the items in order, whatever the thread count.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <vector>

namespace hairlod::render {

/// rows(i, lo, hi) gives item i's rows [lo, hi] (within [0, bands × band_rows)), or false
/// to leave it out; places(n) is told how many places there are, then emit(i, place) is
/// called for every place (from several threads, each item once per band it reaches).
/// `counts` is scratch.
template <class Rows, class Places, class Emit>
void binByBands(int items, int bands, int band_rows, const Rows& rows, std::vector<int>& first,
                std::vector<int>& counts, const Places& places, const Emit& emit) {
  constexpr int kChunkItems = 16384;
  const int chunks = std::clamp((items + kChunkItems - 1) / kChunkItems, 1, 64);
  const std::size_t stride = static_cast<std::size_t>(bands);
  counts.assign(static_cast<std::size_t>(chunks) * stride, 0);
  // at(i, b, chunk's counts) for every item of chunk k and every band b it reaches, in order
  const auto walkChunk = [&](int k, const auto& at) {
    const int begin = static_cast<int>(static_cast<long long>(items) * k / chunks);
    const int end = static_cast<int>(static_cast<long long>(items) * (k + 1) / chunks);
    int* chunk = counts.data() + static_cast<std::size_t>(k) * stride;
    for (int i = begin; i < end; ++i) {
      int lo, hi;
      if (rows(i, lo, hi))
        for (int b = lo / band_rows; b <= hi / band_rows; ++b) at(i, b, chunk);
    }
  };
  tbb::parallel_for(0, chunks,
                    [&](int k) { walkChunk(k, [](int, int b, int* count) { ++count[b]; }); });
  // each chunk's first place in each band: band by band, chunk by chunk
  first.assign(stride + 1, 0);
  int place = 0;
  for (int b = 0; b < bands; ++b) {
    first[static_cast<std::size_t>(b)] = place;
    for (int k = 0; k < chunks; ++k) {
      int& c = counts[static_cast<std::size_t>(k) * stride + b];
      const int n = c;
      c = place;
      place += n;
    }
  }
  first[stride] = place;
  places(place);
  tbb::parallel_for(0, chunks, [&](int k) {
    walkChunk(k, [&](int i, int b, int* next) { emit(i, next[b]++); });
  });
}

/// The same with the items' indices as what is placed.
template <class Rows>
void binByBands(int items, int bands, int band_rows, const Rows& rows, std::vector<int>& first,
                std::vector<int>& counts, std::vector<int>& out) {
  binByBands(
      items, bands, band_rows, rows, first, counts,
      [&](int n) { out.resize(static_cast<std::size_t>(n)); },
      [&](int i, int place) { out[place] = i; });
}

}  // namespace hairlod::render
