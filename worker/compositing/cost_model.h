// Counting model of the compositing strategies: messages, bytes and rounds per
// rank as a function of P and the frame size, counted by walking the same
// CompositePlan the MPI execution runs. Bytes assume every piece is fully
// occupied (dense partials): an upper bound; sparse partials send less.
#pragma once

#include <cstdint>
#include <string>

#include "worker/compositing/composite_plan.h"

namespace worker {

// alpha-beta-gamma model; defaults are an interconnect-like guess, the bench
// measures this machine's.
struct NetworkModel {
  double latencySeconds = 5e-6;
  double bytesPerSecond = 5e9;
  double compositeSecondsPerPixel = 2e-9;  // one "over" of an RGBA float pixel
};

struct StrategyCost {
  std::string strategy;
  int ranks = 0, width = 0, height = 0;
  int rounds = 0;                  // exchange rounds + the gather
  uint64_t maxMessagesPerRank = 0; // sent, gather included
  uint64_t maxBytesPerRank = 0;
  double meanMessagesPerRank = 0;
  double meanBytesPerRank = 0;
  uint64_t rootMessagesReceived = 0;  // in the gather
  double estimatedSeconds = 0;     // sum over rounds of the slowest rank's round, plus the gather
};

// Counts every position (16 M transfers for a 4096-rank direct send: fine for a
// table). With `allPositions` false only position 0 is walked: the O(P) estimate
// "auto" uses (per-rank counts are then those of position 0).
StrategyCost costOf(const CompositePlan& plan, bool float16, const NetworkModel& model = {},
                    bool allPositions = true);

}  // namespace worker
