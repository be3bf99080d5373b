#include "worker/compositing/composite_plan.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace worker {

CompositePlan::CompositePlan(std::string name, int ranks, int width, int height, std::vector<int> factors,
                             int foldedRanks)
    : name_(std::move(name)), ranks_(ranks), width_(width), height_(height), factors_(std::move(factors)),
      folded_(foldedRanks) {
  if (ranks < 1) throw std::invalid_argument("CompositePlan: ranks must be >= 1");
  if (folded_ < 0 || 2 * folded_ > ranks) throw std::invalid_argument("CompositePlan: bad fold-in count");
  long long product = 1;
  for (int f : factors_) {
    if (f < 2) throw std::invalid_argument("CompositePlan: factors must be >= 2");
    product *= f;
  }
  if (product != ranks - folded_) throw std::invalid_argument("CompositePlan: factors do not multiply to the ranks");
}

Rect2i CompositePlan::regionBefore(int survivor, int t) const {
  Rect2i region{0, 0, width_, height_};
  int stride = 1;
  for (int i = 0; i < t; ++i) {
    const int k = factors_[size_t(i)];
    region = splitRegion(region, k, (survivor / stride) % k);
    stride *= k;
  }
  return region;
}

PlanRound CompositePlan::round(int position, int roundIndex) const {
  if (position < 0 || position >= ranks_ || roundIndex < 0 || roundIndex >= rounds())
    throw std::out_of_range("CompositePlan::round");
  const Rect2i frame{0, 0, width_, height_};
  PlanRound out;
  if (folded_ > 0 && roundIndex == 0) {
    // Fold-in: the back rank of each of the first pairs hands its whole image
    // to the front one, leaving a power of two of depth-contiguous survivors.
    if (isFolded(position)) {
      out.sends.push_back({position - 1, frame});
    } else {
      if (position < 2 * folded_) out.receives.push_back({position + 1, frame});
      out.keep = frame;
    }
    return out;
  }
  if (isFolded(position)) return out;  // done after the fold-in: keeps nothing
  const int t = roundIndex - (folded_ > 0 ? 1 : 0);
  const int s = survivorIndex(position);
  int stride = 1;
  for (int i = 0; i < t; ++i) stride *= factors_[size_t(i)];
  const int k = factors_[size_t(t)];
  const int digit = (s / stride) % k;
  const int base = s - digit * stride;
  const RegionSplit split = splitRegion(regionBefore(s, t), k);
  out.keep = split.piece(digit);
  out.sends.reserve(size_t(k - 1));
  out.receives.reserve(size_t(k - 1));
  for (int j = 0; j < k; ++j) {
    if (j == digit) continue;
    const int peer = survivorPosition(base + j * stride);
    out.sends.push_back({peer, split.piece(j)});
    out.receives.push_back({peer, out.keep});
  }
  return out;
}

Rect2i CompositePlan::finalRegion(int position) const {
  if (isFolded(position)) return {};
  return regionBefore(survivorIndex(position), int(factors_.size()));
}

RegionSplit splitRegion(const Rect2i& region, int k) {
  RegionSplit split{region, 1, std::max(k, 1)};
  if (k <= 1) return split;
  // Full-width strips while they stay a few rows high: a strip of any image
  // is one block of its memory, so pieces are sent and received in place.
  if (region.height() >= k * kMinStripRows) return split;
  const int w = region.width(), h = region.height();
  double best = 1e300;
  for (int c = 1; c <= k; ++c) {
    if (k % c) continue;
    const double tileW = double(std::max(w, 1)) / c, tileH = double(std::max(h, 1)) / (k / c);
    const double skew = std::fabs(std::log(tileW / tileH));
    if (skew < best - 1e-12) {
      best = skew;
      split.cols = c;
    }
  }
  split.rows = k / split.cols;
  return split;
}

Rect2i RegionSplit::piece(int j) const {
  const int w = region.width(), h = region.height();
  const int cx = j % cols, cy = j / cols;
  return {region.x0 + int(int64_t(w) * cx / cols), region.y0 + int(int64_t(h) * cy / rows),
          region.x0 + int(int64_t(w) * (cx + 1) / cols), region.y0 + int(int64_t(h) * (cy + 1) / rows)};
}

std::vector<int> radixFactors(int ranks, int k) {
  if (ranks < 1) throw std::invalid_argument("radixFactors: ranks must be >= 1");
  k = std::max(k, 2);
  std::vector<int> primes;
  int n = ranks;
  for (int p = 2; p * p <= n; ++p)
    while (n % p == 0) {
      primes.push_back(p);
      n /= p;
    }
  if (n > 1) primes.push_back(n);
  std::sort(primes.rbegin(), primes.rend());
  // First fit decreasing: put each prime into the first factor that stays <= k.
  std::vector<int> factors;
  for (int p : primes) {
    bool placed = false;
    for (int& f : factors)
      if (int64_t(f) * p <= k) {
        f *= p;
        placed = true;
        break;
      }
    if (!placed) factors.push_back(p);
  }
  std::sort(factors.rbegin(), factors.rend());
  return factors;
}

}  // namespace worker
