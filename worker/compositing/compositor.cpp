#include "worker/compositing/compositor.h"

#include <stdexcept>

#include "worker/compositing/cost_model.h"
#include "worker/compositing/plan_executor.h"
#include "worker/compositing/shared_images.h"
#include "worker/compositing/strategies.h"

namespace worker {

using farm::PartialImage;

namespace {

void compositeAuto(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                   const CompositeOptions& options, PartialImage& frame, CompositeStats& stats) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  // Collective: shared memory without room for this frame stops being usable on every rank.
  if (options.shared && options.shared->usable()) options.shared->reserve(local.width(), local.height());
  const std::string chosen = chooseCompositeStrategy(ranks, local.width(), local.height(), options);
  if (chosen == "two-level") return compositeAcrossNodes(comm, local, order, options, frame, stats);
  findCompositeStrategy(chosen)->function(comm, local, order, options, frame, stats);
}

}  // namespace

const std::vector<CompositeStrategy>& compositeStrategies() {
  static const std::vector<CompositeStrategy> table = {
      {"auto", true, compositeAuto,
       "shared memory on one node; across nodes two levels (shared memory within each, messages between); else "
       "the cheapest message strategy in the cost model for P and the frame size"},
      {"binary-swap", true, compositeBinarySwap, "log2 rounds of pairwise half exchanges; fold-in for non-powers of two"},
      {"radix-k", true, compositeRadixK, "rounds of groups of <= k ranks (P factored); --radix-k sets k"},
      {"direct-send", true, compositeDirectSend, "one round: each rank owns a tile and receives it from all"},
      {"shared-memory", true, compositeSharedMemory,
       "ranks on one node: partials read in place from memory they share, a tile of rows each; no messages"},
  };
  return table;
}

const CompositeStrategy* findCompositeStrategy(std::string_view name) {
  for (const CompositeStrategy& s : compositeStrategies())
    if (s.name == name) return &s;
  return nullptr;
}

std::string compositeStrategyNames() {
  std::string names;
  for (const CompositeStrategy& s : compositeStrategies()) names += (names.empty() ? "" : ", ") + std::string(s.name);
  return names;
}

std::string chooseCompositeStrategy(int ranks, int width, int height, const CompositeOptions& options) {
  if (sharedMemoryApplies(options)) return "shared-memory";
  if (twoLevelsApply(options)) return "two-level";
  std::string best;
  double bestSeconds = 0;
  for (const CompositeStrategy& s : compositeStrategies()) {
    if (s.name == "auto" || s.name == "shared-memory") continue;
    const StrategyCost c = costOf(planFor(std::string(s.name), ranks, width, height, options), options.float16, {},
                                  /*allPositions=*/false);
    if (best.empty() || c.estimatedSeconds < bestSeconds * (1 - 1e-9)) {
      best = s.name;
      bestSeconds = c.estimatedSeconds;
    }
  }
  return best;
}

CompositePlan planFor(const std::string& strategy, int ranks, int width, int height, const CompositeOptions& options) {
  if (strategy == "auto") return planFor(chooseCompositeStrategy(ranks, width, height, options), ranks, width, height, options);
  if (strategy == "binary-swap") return binarySwapPlan(ranks, width, height);
  if (strategy == "radix-k") return radixKPlan(ranks, width, height, options.radixK);
  if (strategy == "direct-send") return directSendPlan(ranks, width, height);
  if (strategy == "shared-memory")
    throw std::invalid_argument("compositing strategy 'shared-memory' sends no messages: it has no plan");
  if (strategy == "two-level")
    throw std::invalid_argument("two-level compositing has a plan per level, not one");
  throw std::invalid_argument("unknown compositing strategy '" + strategy + "' (known: " + compositeStrategyNames() + ")");
}

void compositeInto(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                   const CompositeOptions& options, PartialImage& frame, CompositeStats* stats) {
  const CompositeStrategy* s = findCompositeStrategy(options.strategy);
  if (!s)
    throw std::invalid_argument("unknown compositing strategy '" + options.strategy +
                                "' (known: " + compositeStrategyNames() + ")");
  CompositeStats localStats;
  s->function(comm, local, order, options, frame, stats ? *stats : localStats);
}

PartialImage composite(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                       const CompositeOptions& options, CompositeStats* stats) {
  PartialImage frame;
  compositeInto(comm, local, order, options, frame, stats);
  return frame;
}

PartialImage compositeSerial(const std::vector<PartialImage>& partials, const std::vector<int>& order, int width,
                             int height) {
  positionsOf(order, int(partials.size()));
  PartialImage acc = PartialImage::full(width, height);
  for (int r : order) acc.compositeOver(partials[size_t(r)]);
  return acc;
}

}  // namespace worker
