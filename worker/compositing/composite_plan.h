// The communication schedule of a sort-last compositing strategy, as data.
//
// Every strategy here is image-space partitioning (Peterka et al., radix-k):
// an optional fold-in round, then rounds in which groups of k_i ranks split
// their common image region into k_i pieces and each member gathers one piece
// from the others. Binary swap is factors {2, 2, ...} after a fold-in, direct
// send is the single factor {P}, radix-k factors P into parts <= k. The same
// plan drives the MPI execution (plan_executor.h) and the cost model
// (cost_model.h), so the counted messages are the sent messages.
//
// Ranks are named by their *position* in the visibility order (0 = front).
// Groups are formed from the lowest mixed-radix digit up, so every group is a
// contiguous range of depth and its members composite in position order.
// Plans are computed per position on demand: a 4096-rank direct send has 16 M
// transfers, which we count but never store.
#pragma once

#include <string>
#include <vector>

#include "farm/core/bounds.h"

namespace worker {

using farm::Rect2i;

struct Transfer {
  int peer = 0;   // position of the other rank
  Rect2i region;  // the part of the frame the piece covers
};

// What one position does in one exchange round.
struct PlanRound {
  std::vector<Transfer> sends;
  std::vector<Transfer> receives;
  Rect2i keep;  // region this position holds after the round (empty: it is done)
};

class CompositePlan {
 public:
  // `foldedRanks` = P - 2^floor(log2 P) for binary swap (positions 2j+1, j <
  // foldedRanks, hand their image to 2j first), 0 otherwise. The product of
  // `factors` must equal P - foldedRanks.
  CompositePlan(std::string name, int ranks, int width, int height, std::vector<int> factors, int foldedRanks);

  const std::string& name() const { return name_; }
  int ranks() const { return ranks_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<int>& factors() const { return factors_; }
  int foldedRanks() const { return folded_; }
  // Exchange rounds (the final gather to the root is not one of them).
  int rounds() const { return int(factors_.size()) + (folded_ > 0 ? 1 : 0); }

  PlanRound round(int position, int roundIndex) const;
  // The region of the final image `position` holds after the last round.
  Rect2i finalRegion(int position) const;

 private:
  bool isFolded(int position) const { return position < 2 * folded_ && (position & 1); }
  int survivorIndex(int position) const { return position < 2 * folded_ ? position / 2 : position - folded_; }
  int survivorPosition(int s) const { return s < folded_ ? 2 * s : s + folded_; }
  // Region a survivor holds before radix round t.
  Rect2i regionBefore(int survivor, int t) const;

  std::string name_;
  int ranks_, width_, height_;
  std::vector<int> factors_;
  int folded_;
};

// A region cut into k pieces: k full-width strips while each keeps at least
// kMinStripRows rows (the rows of a strip are one block of memory in any
// image, so pieces need no packing), else a cols x rows grid (cols * rows = k)
// whose tiles are as square as the divisors of k allow. Pieces tile the
// region; some are empty when k exceeds its pixels.
constexpr int kMinStripRows = 8;
struct RegionSplit {
  Rect2i region;
  int cols = 1, rows = 1;
  Rect2i piece(int j) const;
};
RegionSplit splitRegion(const Rect2i& region, int k);
inline Rect2i splitRegion(const Rect2i& region, int k, int j) { return splitRegion(region, k).piece(j); }

// P factored into factors <= k (prime factors above k stay whole), largest first.
std::vector<int> radixFactors(int ranks, int k);

}  // namespace worker
