#pragma once
// Items sorted into bands of rows for rasterising in parallel (a counting sort): band b's
// items take places first[b] .. first[b + 1] − 1, in item order, an item in every band its
// rows reach. Shared by the CPU rasterisers (opacity maps, strands).
#include <vector>

namespace hairlod::render {

/// rows(i, lo, hi) gives item i's rows [lo, hi] (within [0, bands × band_rows)), or false
/// to leave it out; places(n) is told how many places there are, then emit(i, place) is
/// called for every place, items in order (so a caller can gather what the bands read
/// while it walks its items in order).
template <class Rows, class Places, class Emit>
void binByBands(int items, int bands, int band_rows, const Rows& rows, std::vector<int>& first,
                const Places& places, const Emit& emit) {
  first.assign(static_cast<std::size_t>(bands) + 1, 0);
  for (int i = 0; i < items; ++i) {
    int lo, hi;
    if (rows(i, lo, hi))
      for (int b = lo / band_rows; b <= hi / band_rows; ++b)
        ++first[static_cast<std::size_t>(b) + 1];
  }
  for (int b = 0; b < bands; ++b) first[b + 1] += first[b];
  places(first[bands]);
  // first[b] is advanced while filling, then restored
  for (int i = 0; i < items; ++i) {
    int lo, hi;
    if (rows(i, lo, hi))
      for (int b = lo / band_rows; b <= hi / band_rows; ++b) emit(i, first[b]++);
  }
  for (int b = bands; b > 0; --b) first[b] = first[b - 1];
  first[0] = 0;
}

/// The same with the items' indices as what is placed.
template <class Rows>
void binByBands(int items, int bands, int band_rows, const Rows& rows, std::vector<int>& first,
                std::vector<int>& out) {
  binByBands(
      items, bands, band_rows, rows, first, [&](int n) { out.resize(static_cast<std::size_t>(n)); },
      [&](int i, int place) { out[place] = i; });
}

}  // namespace hairlod::render
