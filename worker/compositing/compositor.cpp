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
  if (sharedMemoryApplies(options)) return compositeSharedMemory(comm, local, order, options, frame, stats);
  if (twoLevelsApply(options)) return compositeAcrossNodes(comm, local, order, options, frame, stats);
  cheapestMessageStrategy(ranks, local.width(), local.height(), options)
      .function(comm, local, order, options, frame, stats);
}

CompositePlan autoPlan(int ranks, int width, int height, const CompositeOptions& options) {
  return cheapestMessageStrategy(ranks, width, height, options).plan(ranks, width, height, options);
}
CompositePlan binarySwap(int ranks, int width, int height, const CompositeOptions&) {
  return binarySwapPlan(ranks, width, height);
}
CompositePlan radixK(int ranks, int width, int height, const CompositeOptions& options) {
  return radixKPlan(ranks, width, height, options.radixK);
}
CompositePlan directSend(int ranks, int width, int height, const CompositeOptions&) {
  return directSendPlan(ranks, width, height);
}

}  // namespace

const std::vector<CompositeStrategy>& compositeStrategies() {
  using farm::Compositing;
  static const std::vector<CompositeStrategy> table = {
      {Compositing::Auto, true, compositeAuto, autoPlan,
       "shared memory on one node; across nodes two levels (shared memory within each, messages between); else "
       "the cheapest message strategy in the cost model for P and the frame size"},
      {Compositing::BinarySwap, true, compositeBinarySwap, binarySwap,
       "log2 rounds of pairwise half exchanges; fold-in for non-powers of two"},
      {Compositing::RadixK, true, compositeRadixK, radixK,
       "rounds of groups of <= k ranks (P factored); --radix-k sets k"},
      {Compositing::DirectSend, true, compositeDirectSend, directSend,
       "one round: each rank owns a tile and receives it from all"},
      {Compositing::SharedMemory, true, compositeSharedMemory, nullptr,
       "ranks on one node: partials read in place from memory they share, a tile of rows each; no messages"},
  };
  return table;
}

const CompositeStrategy& compositeStrategy(farm::Compositing id) {
  for (const CompositeStrategy& s : compositeStrategies())
    if (s.id == id) return s;
  throw std::logic_error("compositing strategy " + std::to_string(int(id)) + " has no row in the table");
}

const CompositeStrategy& cheapestMessageStrategy(int ranks, int width, int height, const CompositeOptions& options) {
  const CompositeStrategy* best = nullptr;
  double bestSeconds = 0;
  for (const CompositeStrategy& s : compositeStrategies()) {
    if (s.id == farm::Compositing::Auto || !s.plan) continue;
    const StrategyCost c = costOf(s.plan(ranks, width, height, options), options.float16, {}, /*allPositions=*/false);
    if (!best || c.estimatedSeconds < bestSeconds * (1 - 1e-9)) {
      best = &s;
      bestSeconds = c.estimatedSeconds;
    }
  }
  return *best;
}

std::string_view chooseCompositeStrategy(int ranks, int width, int height, const CompositeOptions& options) {
  if (sharedMemoryApplies(options)) return compositeStrategy(farm::Compositing::SharedMemory).name();
  if (twoLevelsApply(options)) return "two-level";
  return cheapestMessageStrategy(ranks, width, height, options).name();
}

CompositePlan planFor(farm::Compositing strategy, int ranks, int width, int height, const CompositeOptions& options) {
  const CompositeStrategy& s = compositeStrategy(strategy);
  if (!s.plan)
    throw std::invalid_argument("compositing strategy '" + std::string(s.name()) + "' sends no messages: it has no plan");
  return s.plan(ranks, width, height, options);
}

void compositeInto(MPI_Comm comm, const PartialImage& local, const std::vector<int>& order,
                   const CompositeOptions& options, PartialImage& frame, CompositeStats* stats) {
  CompositeStats localStats;
  compositeStrategy(options.strategy).function(comm, local, order, options, frame, stats ? *stats : localStats);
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
