#include "worker/compositing/cost_model.h"

#include <algorithm>
#include <vector>

#include "worker/compositing/wire_format.h"

namespace worker {

StrategyCost costOf(const CompositePlan& plan, bool float16, const NetworkModel& model, bool allPositions) {
  const PixelEncoding encoding = float16 ? PixelEncoding::Float16 : PixelEncoding::Float32;
  const int P = plan.ranks();
  const int walked = allPositions ? P : 1;
  StrategyCost cost;
  cost.strategy = plan.name();
  cost.ranks = P;
  cost.width = plan.width();
  cost.height = plan.height();
  cost.rounds = plan.rounds() + 1;
  std::vector<uint64_t> messages(size_t(walked), 0), bytes(size_t(walked), 0);
  std::vector<double> roundSeconds(size_t(plan.rounds()), 0.0);
  for (int pos = 0; pos < walked; ++pos) {
    for (int r = 0; r < plan.rounds(); ++r) {
      const PlanRound round = plan.round(pos, r);
      uint64_t sent = 0;
      for (const Transfer& t : round.sends) sent += maxPieceBytes(t.region, encoding);
      uint64_t composited = 0;
      for (const Transfer& t : round.receives) composited += uint64_t(t.region.area());
      if (!round.receives.empty()) composited += uint64_t(round.keep.area());
      messages[size_t(pos)] += round.sends.size();
      bytes[size_t(pos)] += sent;
      const double seconds = double(round.sends.size() + round.receives.size()) * model.latencySeconds +
                             double(sent) / model.bytesPerSecond +
                             double(composited) * model.compositeSecondsPerPixel;
      roundSeconds[size_t(r)] = std::max(roundSeconds[size_t(r)], seconds);
    }
  }
  // Gather to the root (taken as position 0): one message per other holder.
  uint64_t gatherBytes = 0;
  for (int pos = 0; pos < P; ++pos) {
    const Rect2i region = plan.finalRegion(pos);
    if (region.empty() || pos == 0) continue;
    ++cost.rootMessagesReceived;
    gatherBytes += maxPieceBytes(region, encoding);
    if (pos < walked) {
      ++messages[size_t(pos)];
      bytes[size_t(pos)] += maxPieceBytes(region, encoding);
    }
  }
  for (int pos = 0; pos < walked; ++pos) {
    cost.maxMessagesPerRank = std::max(cost.maxMessagesPerRank, messages[size_t(pos)]);
    cost.maxBytesPerRank = std::max(cost.maxBytesPerRank, bytes[size_t(pos)]);
    cost.meanMessagesPerRank += double(messages[size_t(pos)]) / walked;
    cost.meanBytesPerRank += double(bytes[size_t(pos)]) / walked;
  }
  for (double s : roundSeconds) cost.estimatedSeconds += s;
  cost.estimatedSeconds +=
      double(cost.rootMessagesReceived) * model.latencySeconds + double(gatherBytes) / model.bytesPerSecond;
  return cost;
}

}  // namespace worker
