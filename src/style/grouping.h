#pragma once
// Grouping strands into clusters and clusters into strips (sections).
//
// Strips are laid in rows across the scalp: rows are bands of equal strand count in the
// angle s from the parting point, each row is cut by azimuth into strips of equal strand
// count (rows with a longer circumference get more strips), and each strip is cut across
// its width (by azimuth) into k clusters side by side. Every strand belongs to the
// cluster whose patch of scalp it lies in. Counts are exact and every cluster non-empty.

#include <vector>

#include "style/scalp.h"

namespace hairlod::style {

struct Grouping {
  std::vector<int> strand_root;    // (nstrand) index into the roots; strands sorted by cluster
  std::vector<int> cluster_begin;  // (ncluster+1) first strand of each cluster
  std::vector<int> strip_begin;    // (nstrip+1) first cluster of each strip
  std::vector<int> strip_ring;     // (nstrip) row the strip lies in

  int stripCount() const { return static_cast<int>(strip_ring.size()); }
  int clusterCount() const { return static_cast<int>(cluster_begin.size()) - 1; }
};

/// Requires strips ≥ 1, k ≥ 1 and roots.size() ≥ strips·k (throws std::invalid_argument).
Grouping groupStrands(const std::vector<ScalpPoint>& roots, int strips, int k);

}  // namespace hairlod::style
