// A model of a frame's time against the number of nodes (docs/scaling.md):
//
//   frame(N nodes x r ranks) = render + composite
//   render    = render1 / (N r) x imbalance        (a frame's rays shared out; the busiest rank sets the pace)
//   composite = within(r) + between(N)              (auto's two levels)
//   within(r) = (F (1 + 1/r) / copy + pixels x over) x max(1, r / cores)
//               each rank reads its tile of the r partials and writes it to the frame, laying r layers
//               over each other: a frame's bytes F read, F / r written, and every pixel composited once
//               per rank, on min(r, cores) cores at once, and no faster than the node's memory moves the r
//               partials and the frame (F (r + 1) bytes; a real node's memory bandwidth, where given)
//   between(N) = the cost model (worker/compositing/cost_model.h) of the message strategy auto picks for
//               N nodes, walked round by round with the link's latency and bandwidth and the same "over":
//               a round costs its busiest rank's messages, bytes and pixels; where the links share the
//               cores (the simulated nodes of one machine: every transfer is copied by the same two cores)
//               a round's bytes are all its ranks' bytes at the rate of its pairs, each at one flow's rate
//               (a ping-pong's: a two-rank round of the compositor gets no more, its pieces alternate with
//               compositing), at most what a ring of those ranks exchanging at once gets together (the
//               cores they share); the gather's bytes, which all go to one rank, at one flow's rate.
//               Where a node's link is slower than the cores copy (a tbf limit), the link sets the pace:
//               a round costs its busiest node's bytes in or out (the two directions are separate)
//
// All inputs are measured (the link by a ping-pong of its own, "over" and
// copy rates on one core) or, for a real interconnect, taken from published
// figures (latency cannot be added on the simulated links).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "worker/compositing/compositor.h"
#include "worker/compositing/cost_model.h"
#include "worker/compositing/strategies.h"
#include "worker/compositing/wire_format.h"

namespace bench {

struct ScalingInputs {
  double latencySeconds = 1.5e-6;     // one message across the link
  double linkBytesPerSecond = 12.5e9; // the link's bandwidth (100 Gbit/s)
  double exchangeBytesPerSecond = 0;  // linksShareCores: a round's bytes together, all its ranks at once
  double overSecondsPerPixel = 2e-9;  // one "over" of an RGBA float pixel, one core
  double copyBytesPerSecond = 5e9;    // memory a core reads and writes
  int coresPerNode = 2;
  double nodeMemoryBytesPerSecond = 0;  // what a node's cores read and write together (0: copy x cores)
  bool linksShareCores = false;       // the simulated cluster: the round's transfers share the cores
  bool linkLimited = false;           // ... and each node's link is slower than the cores copy (tbf): the link,
                                      // each direction on its own, sets a round's pace
};

inline worker::NetworkModel linkModel(const ScalingInputs& in) {
  worker::NetworkModel m;
  m.latencySeconds = in.latencySeconds;
  m.bytesPerSecond = in.linkBytesPerSecond;
  m.compositeSecondsPerPixel = in.overSecondsPerPixel;
  return m;
}

// Within a node of r ranks, through shared memory.
inline double withinNodeSeconds(int r, int width, int height, const ScalingInputs& in) {
  if (r <= 1) return 0;
  const double pixels = double(width) * height, bytes = pixels * 16;
  const double cores = (bytes * (1 + 1.0 / r) / in.copyBytesPerSecond + pixels * in.overSecondsPerPixel) *
                       std::max(1.0, double(r) / in.coresPerNode);
  const double memory = in.nodeMemoryBytesPerSecond > 0 ? bytes * (r + 1) / in.nodeMemoryBytesPerSecond : 0;
  return std::max(cores, memory);
}

// A message strategy over `ranks` ranks of one link ("auto": the cost model's
// pick). With `nodeOf` (the node of each position of the visibility order, and
// the root's node) transfers within a node go at memory speed (read and
// written once), not over the link.
struct PositionNodes {
  std::vector<int> nodeOf;  // of each position
  int rootPosition = 0;     // where rank 0, which gathers the frame, is
};
inline double messagesSeconds(const std::string& strategy, int ranks, int width, int height, bool float16,
                              const ScalingInputs& in, int radixK = 4, const PositionNodes* nodes = nullptr) {
  if (ranks <= 1) return 0;
  worker::CompositeOptions o;
  o.radixK = radixK;
  o.float16 = float16;
  const worker::CompositePlan plan = worker::planFor(farm::compositingByName().at(strategy), ranks, width, height, o);
  if (!in.linksShareCores) return worker::costOf(plan, float16, linkModel(in), false).estimatedSeconds;
  // Every position's transfers in a round, one after the other (a few ranks: the simulated cluster).
  const worker::PixelEncoding e = float16 ? worker::PixelEncoding::Float16 : worker::PixelEncoding::Float32;
  const auto nodeOf = [&](int pos) { return nodes ? nodes->nodeOf[size_t(pos)] : pos; };
  const auto local = [&](int a, int b) { return nodeOf(a) == nodeOf(b); };
  double seconds = 0;
  for (int r = 0; r < plan.rounds(); ++r) {
    double bytes = 0, localBytes = 0, messages = 0, pixels = 0;
    std::vector<double> out(size_t(ranks), 0), in_(size_t(ranks), 0);  // a node's bytes over its link
    for (int pos = 0; pos < ranks; ++pos) {
      const worker::PlanRound round = plan.round(pos, r);
      double mine = 0;
      for (const worker::Transfer& t : round.sends) {
        const double b = double(worker::maxPieceBytes(t.region, e));
        (local(pos, t.peer) ? localBytes : bytes) += b;
        if (!local(pos, t.peer)) out[size_t(nodeOf(pos))] += b, in_[size_t(nodeOf(t.peer))] += b;
      }
      for (const worker::Transfer& t : round.receives) mine += double(t.region.area());
      if (!round.receives.empty()) mine += double(round.keep.area());
      messages = std::max(messages, double(round.sends.size() + round.receives.size()));
      pixels = std::max(pixels, mine);
    }
    const double rate = in.exchangeBytesPerSecond > 0 ? in.exchangeBytesPerSecond : in.linkBytesPerSecond;
    const double busiestLink = std::max(*std::max_element(out.begin(), out.end()), *std::max_element(in_.begin(), in_.end()));
    const double wire = in.linkLimited ? busiestLink / in.linkBytesPerSecond : bytes / rate;
    seconds += messages * in.latencySeconds + wire + localBytes * 2 / in.copyBytesPerSecond +
               pixels * in.overSecondsPerPixel;
  }
  double gather = 0, localGather = 0, pieces = 0;
  const int root = nodes ? nodes->rootPosition : 0;
  for (int pos = 0; pos < ranks; ++pos) {
    if (pos == root || plan.finalRegion(pos).empty()) continue;
    const bool near = local(pos, root);
    (near ? localGather : gather) += double(worker::maxPieceBytes(plan.finalRegion(pos), e));
    ++pieces;
  }
  return seconds + pieces * in.latencySeconds + gather / in.linkBytesPerSecond + localGather * 2 / in.copyBytesPerSecond;
}

// auto on N nodes of r ranks: two levels where a node has several ranks.
inline double compositeSeconds(int nodes, int r, int width, int height, bool float16, const ScalingInputs& in) {
  return withinNodeSeconds(r, width, height, in) + messagesSeconds("auto", nodes, width, height, float16, in);
}

inline double frameSeconds(double render1, double imbalance, int nodes, int r, int width, int height,
                           const ScalingInputs& in) {
  return render1 / (double(nodes) * r) * imbalance + compositeSeconds(nodes, r, width, height, false, in);
}

}  // namespace bench
