#pragma once
// HairGrid: the hair–hair broad phase of paper §5, a uniform 3D grid around the hair.
//
// Each active segment goes into every cell its bounds overlap (a counting sort by cell:
// one array of segment indices, cells in order, segments in order inside a cell, so the
// result does not depend on threads). Only segments that share a cell are tested, and a
// pair that shares several cells is tested in one of them only: the cell holding the lower
// corner of the intersection of their bounds (both bounds cover that cell, so exactly one
// cell owns each pair). A pair is then tested by its bounds, then by the distance of its
// swept-sphere volumes: in float lanes, eight pairs of a kind at a time (two lines, two
// strips, a strip and a line), where float decides it; exact in double near the decision.
//
// Pairs that are never tested: two segments of one skeleton (a chain's neighbours always
// touch; a hair does not collide with itself here), and two levels of one section (a
// fading section's old and new level are the same hair).
#include <cstdint>
#include <utility>
#include <vector>

#include "collide/hair_segments.h"

namespace hairlod::collide {

/// An overlapping pair of segments a < b: their volumes are `distance` apart (negative:
/// overlapping), on_a/on_b the closest points of the cores, normal from a's core to b's;
/// at_a/at_b where on_a and on_b lie along the cores, from start (0) to end (1) (a strip's
/// point projected on its centre line).
struct HairContact {
  int a = 0, b = 0;
  float distance = 0.0f;
  Vec3 on_a{0, 0, 0}, on_b{0, 0, 0};
  Vec3 normal{0, 0, 1};
  float at_a = 0.0f, at_b = 0.0f;
};

struct GridStats {
  int cells = 0;                // cells of the grid
  int entries = 0;              // (segment, cell) entries
  std::int64_t candidates = 0;  // pairs the sweeps look at: sharing a cell, overlapping along
                                //   x, one of them starting in the cell along x (per cell)
  std::int64_t tested = 0;      // pairs tested by exact distance (each pair at most once)
  int contacts = 0;
  float cell_size = 0.0f;
};

class HairGrid {
 public:
  /// Cell size: `cell_size` if positive, else the segments' mean core length; grown where
  /// the hair's bounds would need more than kMaxCells cells.
  static constexpr int kMaxCells = 1 << 22;

  /// Bins the segments and finds every pair whose volumes overlap (a < b in each), in an
  /// order fixed by the grid. Reuses storage. Pairs are tested in parallel; the result and
  /// its order do not depend on threads.
  void findContacts(const HairSegments& segs, float cell_size, std::vector<HairContact>& out,
                    GridStats& stats);
  /// The same, each contact handed to `sink` as it is found, by the thread that found it:
  /// the grid's work comes in chunks, and chunk 0's contacts, then chunk 1's … is the order
  /// findContacts gives (for callers that respond to contacts where they are found rather
  /// than store them).
  class ContactSink {
   public:
    /// Before the parallel pass: the chunks there will be.
    virtual void chunks(int count) = 0;
    /// The next n contacts of chunk k, in order, at most eight at a time (each chunk is one
    /// thread's at a time).
    virtual void contacts(int k, const HairContact* c, int n) = 0;

   protected:
    ~ContactSink() = default;
  };
  void findContacts(const HairSegments& segs, float cell_size, ContactSink& sink, GridStats& stats);

 private:
  std::vector<int> cell_start_;    // (ncell+1)
  std::vector<int> cell_entries_;  // segment indices, by cell
  std::vector<int> busy_cells_;    // cells with two or more entries
  std::vector<int> cursor_;
  struct SegmentCells {
    int lo[3], hi[3];  // the cells of a segment's bounds' lower and upper corners
  };
  std::vector<SegmentCells> seg_cells_;
  std::vector<std::pair<float, int>> by_lox_;  // (lower x, segment), sorted
  struct Entry {
    float lox, hix, loy, hiy, loz, hiz;
    int seg;
    int cx, cy, cz;  // the cell of its bounds' lower corner
    // what the eligibility and the test of two lines read, beside the bounds in the cell
    Vec3 a, b;
    float r;
    int skeleton, section;
    std::uint8_t level;
    bool strip;
  };
  std::vector<Entry> packed_;  // (segments)
  struct CellBounds;
  struct Chunk {
    std::int64_t candidates = 0, tested = 0, contacts = 0;
  };
  std::vector<Chunk> chunks_;
  std::vector<std::vector<HairContact>> found_;  // findContacts's, by chunk
};

/// Whether the grid would test the pair at all (different skeletons, not two levels of
/// one section).
inline bool pairEligible(const HairSegments& s, int a, int b) {
  if (s.level[a] == s.level[b]) return s.skeleton[a] != s.skeleton[b];
  return s.section[a] != s.section[b];
}

/// The test of one pair, as the grid tests it (in float lanes where float decides it, exact
/// in double near the decision): true (and `c` filled) when their volumes overlap.
bool overlapPair(const HairSegments& s, int a, int b, HairContact& c);

/// Every overlapping eligible pair by testing all pairs, sorted by (a, b) (the reference).
void bruteForceContacts(const HairSegments& segs, std::vector<HairContact>& out);

}  // namespace hairlod::collide
