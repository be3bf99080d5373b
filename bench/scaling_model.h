// A model of a frame's time against the number of nodes (docs/scaling.md):
//
//   frame(N nodes x r ranks) = render + composite
//   render    = render1 / (N r) x imbalance        (a frame's rays shared out; the busiest rank sets the pace)
//   composite = within(r) + between(N)              (auto's two levels)
//   within(r) = (F (c + 1 + 1/r) / copy + pixels x over) x max(1, r / cores)  [+ 2 F (r - 1) / r / copy]
//               each rank reads its tile of the r partials and writes it to the frame, laying r layers
//               over each other: a frame's bytes F read, F / r written, and every pixel composited once
//               per rank, on min(r, cores) cores at once, and no faster than the node's memory moves the r
//               partials and the frame (F (r + 1 + c r) bytes; a real node's memory bandwidth, where given; on
//               the simulated nodes its share of what the machine copies with every rank at once, measured).
//               c = 2 where each rank first copies its partial into the shared window (F read, F written: a
//               partial rendered elsewhere, the bench's), 0 where it was rendered there (farm-render's); the
//               bracket where rank 0 copies the other tiles out into a frame of its own (the bench's
//               shared-memory row), alone at the end
//   between(N) = the cost model (worker/compositing/cost_model.h) of the message strategy auto picks for
//               N nodes, walked round by round with the link's latency and bandwidth and the same "over":
//               a round costs its busiest rank's messages, bytes and pixels. That is the model of a real
//               cluster (the projection). The simulated nodes of one machine share its cores, so the check
//               against them takes the cores as an input: a round's wire time is the tightest of three
//               limits, the busiest rank's bytes at one flow's rate (its ping-pong; a rank that sends
//               and receives across links in the same round, as the compositor does with both posted at
//               once, at the rate each way of a two-way ping-pong of its bytes, measured: on a real
//               full-duplex link that is one flow's rate, on the shared cores between half and all of it), a tbf-limited link's
//               busiest node's bytes in or out at the limit (the two directions are separate), and all of
//               the round's bytes at what the ranks reach exchanging at once (a ring, measured beside the
//               row's frames with its round's bytes); and the
//               ranks composite in turns where there are more of them than cores. The shared cores also
//               hold each rank to its share of the ring (2 x ring / its ranks) for its bytes in plus out:
//               the same as the ring's limit where every rank moves alike, the binding one in the gather,
//               whose bytes all go into the root (one flow's rate, or the limit's, where that is slower).
//               Transfers between two ranks of one node
//               (a message strategy over all ranks) go at the rates measured within a node in the
//               same run, where measured: the busiest rank's at one flow's (a ping-pong within
//               node1), all of the round's at what every node's ranks reach exchanging at once (a
//               ring within each node); else a memcpy's
//
// All inputs are measured (the link by ping-pongs of its own, one way and
// two ways at once, and one core's "over" and copy rates, each beside the
// row's own frames) or, for a real interconnect, taken from published figures
// (latency cannot be added on the simulated links).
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
  double duplexBytesPerSecond = 0;    // each way, where a rank sends and receives across links at once
                                      // (0: the link's bandwidth: a full-duplex link; on the simulated
                                      // nodes both directions' copies share the cores: measured)
  double exchangeBytesPerSecond = 0;  // linksShareCores: a round's bytes together, all its ranks at once
  double localFlowBytesPerSecond = 0;      // one flow between two ranks of a node (0: a memcpy's rate)
  double localExchangeBytesPerSecond = 0;  // all nodes' ranks exchanging within their nodes at once, together
  double overSecondsPerPixel = 2e-9;  // one "over" of an RGBA float pixel, one core
  double copyBytesPerSecond = 5e9;    // memory a core reads and writes
  int coresPerNode = 2;
  int sharedCores = 0;                // the simulated cluster: the machine's cores, which all nodes' ranks share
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

// Where a node's level finds its images: a partial rendered outside the
// shared window (the bench's; farm-render renders into the window) is first
// copied in by its own rank, and a root frame outside the window gets the
// other ranks' tiles copied into it at the end (the bench's shared-memory row;
// auto's leader keeps the node's image in the window).
struct WindowCopies {
  bool partialsIn = false;  // every rank copies its partial into the window first
  bool frameOut = false;    // rank 0 copies the other ranks' tiles out of the window last
};

// Within a node of r ranks, through shared memory. Bytes count as copy rates do: read plus written.
inline double withinNodeSeconds(int r, int width, int height, const ScalingInputs& in, WindowCopies copies = {}) {
  if (r <= 1) return 0;
  const double pixels = double(width) * height, bytes = pixels * 16;
  // A rank's bytes: its tile of the r partials read and written to the frame (F (1 + 1/r)), after its partial
  // copied into the window (F read, F written) where it lies outside; the node's: r such ranks.
  const double copyIn = copies.partialsIn ? 2.0 : 0.0;
  const double cores = (bytes * (copyIn + 1 + 1.0 / r) / in.copyBytesPerSecond + pixels * in.overSecondsPerPixel) *
                       std::max(1.0, double(r) / in.coresPerNode);
  const double memory =
      in.nodeMemoryBytesPerSecond > 0 ? bytes * (r + 1 + copyIn * r) / in.nodeMemoryBytesPerSecond : 0;
  // Rank 0 alone, after the others are done: (r - 1) / r of the frame read and written.
  const double frameOut = copies.frameOut ? 2 * bytes * (r - 1) / r / in.copyBytesPerSecond : 0;
  return std::max(cores, memory) + frameOut;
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
  // One rank's share of what the shared cores move with every rank of the ring exchanging at once.
  const double share = in.exchangeBytesPerSecond > 0 ? 2 * in.exchangeBytesPerSecond / ranks : 0;
  double seconds = 0;
  for (int r = 0; r < plan.rounds(); ++r) {
    double bytes = 0, localBytes = 0, messages = 0, pixels = 0;
    std::vector<double> out(size_t(ranks), 0), in_(size_t(ranks), 0);  // a node's bytes over its link
    std::vector<double> rankOut(size_t(ranks), 0), rankIn(size_t(ranks), 0);  // a rank's bytes across a link
    std::vector<double> localOut(size_t(ranks), 0), localIn(size_t(ranks), 0);  // ... and within its node
    for (int pos = 0; pos < ranks; ++pos) {
      const worker::PlanRound round = plan.round(pos, r);
      double mine = 0;
      for (const worker::Transfer& t : round.sends) {
        const double b = double(worker::maxPieceBytes(t.region, e));
        (local(pos, t.peer) ? localBytes : bytes) += b;
        if (!local(pos, t.peer)) {
          out[size_t(nodeOf(pos))] += b, in_[size_t(nodeOf(t.peer))] += b;
          rankOut[size_t(pos)] += b, rankIn[size_t(t.peer)] += b;
        } else {
          localOut[size_t(pos)] += b, localIn[size_t(t.peer)] += b;
        }
      }
      for (const worker::Transfer& t : round.receives) mine += double(t.region.area());
      if (!round.receives.empty()) mine += double(round.keep.area());
      messages = std::max(messages, double(round.sends.size() + round.receives.size()));
      pixels = std::max(pixels, mine);
    }
    const auto most = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    // Three limits, the tightest sets the pace: one flow's rate (two-way where it sends and receives at
    // once) for the busiest rank's bytes in or out;
    // a limited link's rate for its busiest node's; the shared cores' rate (all ranks exchanging at
    // once) for all of the round's bytes, and its share of it for the busiest rank's (below).
    // A rank that sends and receives across links in the same round (the compositor posts both at once)
    // moves its bytes at the two-way rate, each way; one that only sends or only receives at one flow's.
    double flow = 0;
    for (int pos = 0; pos < ranks; ++pos) {
      const bool both = rankOut[size_t(pos)] > 0 && rankIn[size_t(pos)] > 0 && in.duplexBytesPerSecond > 0;
      flow = std::max(flow, std::max(rankOut[size_t(pos)], rankIn[size_t(pos)]) /
                                (both ? in.duplexBytesPerSecond : in.linkBytesPerSecond));
    }
    const double link = in.linkLimited ? std::max(most(out), most(in_)) / in.linkBytesPerSecond : 0;
    // The shared cores: all of the round's bytes at the ring's rate, and the busiest rank's bytes in plus out
    // at one rank's share of it (in the ring each rank sends and receives its bytes while every rank shares
    // the cores: 2 x ring / ranks). Where every rank sends and receives alike the two are the same; the
    // second binds where one rank moves more than the others.
    double inPlusOut = 0;
    for (int pos = 0; pos < ranks; ++pos) inPlusOut = std::max(inPlusOut, rankOut[size_t(pos)] + rankIn[size_t(pos)]);
    const double cores = share > 0 ? std::max(bytes / in.exchangeBytesPerSecond, inPlusOut / share) : 0;
    const double wire = std::max({flow, link, cores});
    // Every rank composites its pieces at once: more ranks than the machine's cores take turns.
    const double turns = in.sharedCores > 0 ? std::max(1.0, double(ranks) / in.sharedCores) : 1.0;
    // Within a node: the same two limits at the rates measured there, or a memcpy's (read and written once).
    const double near = in.localFlowBytesPerSecond > 0
                            ? std::max(std::max(most(localOut), most(localIn)) / in.localFlowBytesPerSecond,
                                       in.localExchangeBytesPerSecond > 0 ? localBytes / in.localExchangeBytesPerSecond : 0)
                            : localBytes * 2 / in.copyBytesPerSecond;
    seconds += messages * in.latencySeconds + wire + near + pixels * in.overSecondsPerPixel * turns;
  }
  double gather = 0, localGather = 0, pieces = 0;
  const int root = nodes ? nodes->rootPosition : 0;
  for (int pos = 0; pos < ranks; ++pos) {
    if (pos == root || plan.finalRegion(pos).empty()) continue;
    const bool near = local(pos, root);
    (near ? localGather : gather) += double(worker::maxPieceBytes(plan.finalRegion(pos), e));
    ++pieces;
  }
  const double localGatherSeconds =
      in.localFlowBytesPerSecond > 0 ? localGather / in.localFlowBytesPerSecond : localGather * 2 / in.copyBytesPerSecond;
  // The gather is a round of its own, priced as one: its bytes, all into the root, at one flow's rate (a
  // limit's, where it binds), and on the shared cores at the root's share of the ring: its senders wait
  // beside it while it receives every piece.
  const double gatherWire = std::max(gather / in.linkBytesPerSecond, share > 0 ? gather / share : 0);
  return seconds + pieces * in.latencySeconds + gatherWire + localGatherSeconds;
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

namespace bench {

// One run of bench_compositing across the simulated nodes: what it measured
// once (the link, the cores, the rings of simultaneous exchanges) and where
// its ranks are. Enough to model any of its rows again from the raw output
// (bench_compositing --remodel).
struct SimulatedRun {
  ScalingInputs start;                    // measured at the start; linksShareCores, linkLimited set
  double linkLimit = 0;                   // a tbf limit, bytes a second (0: none)
  double exchangeAll = 0;                 // a ring of every rank exchanging at once, bytes a second together
  double exchangeLeaders = 0;             // ... of the node leaders alone
  std::vector<std::vector<int>> ranksOn;  // each node's ranks
  std::vector<int> order;                 // the visibility order (positions -> ranks)
  // Under a tbf limit that binds, a rank's two directions go each at the limit (tbf shapes each end's
  // egress apart: a full-duplex link), not at the two-way ping-pong's rate, which TCP through the two
  // shapers sometimes halves where the compositor's exchange is not (docs/scaling.md); true: the
  // ping-pong's rate there too (bench_compositing --remodel FILE --two-way-under-limit).
  bool twoWayMeasuredUnderLimit = false;
  int ranks() const {
    int n = 0;
    for (const auto& r : ranksOn) n += int(r.size());
    return n;
  }
};

// One row: the strategy and what its own ping-pong across the link measured
// beside its frames (the same machine load).
struct SimulatedRow {
  std::string strategy;  // "binary-swap", "radix-k", "direct-send", "auto", "shared-memory"
  int radixK = 4;
  bool float16 = false;
  int width = 0, height = 0;
  double maxBytes = 0;      // the busiest sender's bytes
  double ppOutSeconds = 0;  // a ping-pong of those bytes across the link, one way
  // Measured beside the row's frames too (0: not measured, the run's start values):
  double exchangeBytes = 0;       // the most one rank sends across the link in one round
  double ppBothSeconds = 0;       // those bytes both ways at once between the same two ranks
  double overSecondsPerPixel = 0; // one core's "over"
  double copyBytesPerSecond = 0;  // one core's copy (read and written)
  // ... and, from the seventh sitting, the rates of simultaneous transfers (bytes a second together; 0: the
  // run's start values, which the sittings before measured once):
  double ringBytesPerSecond = 0;       // a ring of the row's ranks (auto across nodes: the leaders), exchangeBytes each
  double localFlowBytesPerSecond = 0;  // one flow within a node
  double localExchangeBytesPerSecond = 0;  // every node's ranks exchanging within their nodes at once
  double nodeMemoryBytesPerSecond = 0;     // a node's share of every rank copying at once
  bool partialsInWindow = false;  // the partials lie in the shared window (the bench's "shared in place")
};

// The node of each position of the run's visibility order, and the root's position.
inline PositionNodes positionNodes(const SimulatedRun& run) {
  PositionNodes where;
  std::vector<int> nodeOfRank(size_t(run.ranks()), 0);
  for (size_t n = 0; n < run.ranksOn.size(); ++n)
    for (int r : run.ranksOn[n]) nodeOfRank[size_t(r)] = int(n);
  for (int rank : run.order) where.nodeOf.push_back(nodeOfRank[size_t(rank)]);
  where.rootPosition = int(std::find(run.order.begin(), run.order.end(), 0) - run.order.begin());
  return where;
}

inline double simulatedRowSeconds(const SimulatedRun& run, const SimulatedRow& row) {
  const int nodes = int(run.ranksOn.size()), ranks = run.ranks();
  int ranksPerNode = 1;
  for (const auto& r : run.ranksOn) ranksPerNode = std::max(ranksPerNode, int(r.size()));
  ScalingInputs in = run.start;
  // One flow's rate: this row's ping-pong (beside its frames, the same load).
  const double flow = row.maxBytes > 0 && row.ppOutSeconds > in.latencySeconds
                          ? row.maxBytes / (row.ppOutSeconds - in.latencySeconds)
                          : in.linkBytesPerSecond;
  // A limited link sustains its rate; a ping-pong also gets tbf's burst (4 MB), which the frames,
  // back to back, have drained.
  in.linkBytesPerSecond = in.linkLimited ? std::min(flow, run.linkLimit) : flow;
  // Two ways at once: this row's two-way ping-pong, where measured (each way); under a limit that binds,
  // the limit each way (twoWayMeasuredUnderLimit: the ping-pong's, no faster than the limit).
  const double duplex = row.exchangeBytes > 0 && row.ppBothSeconds > in.latencySeconds
                            ? row.exchangeBytes / (row.ppBothSeconds - in.latencySeconds)
                            : 0;
  in.duplexBytesPerSecond = !in.linkLimited ? duplex : run.twoWayMeasuredUnderLimit ? std::min(duplex, run.linkLimit) : 0;
  // The cores' rates of this row's moment, where measured.
  if (row.overSecondsPerPixel > 0) in.overSecondsPerPixel = row.overSecondsPerPixel;
  if (row.copyBytesPerSecond > 0) in.copyBytesPerSecond = row.copyBytesPerSecond;
  if (row.localFlowBytesPerSecond > 0) in.localFlowBytesPerSecond = row.localFlowBytesPerSecond;
  if (row.localExchangeBytesPerSecond > 0) in.localExchangeBytesPerSecond = row.localExchangeBytesPerSecond;
  if (row.nodeMemoryBytesPerSecond > 0) in.nodeMemoryBytesPerSecond = row.nodeMemoryBytesPerSecond;
  const bool spans = nodes > 1, twoLevel = row.strategy == "auto" && spans;
  if (spans) {
    // The shared cores copy every transfer, limited link or not: a round's bytes together go at most at
    // the rate of a ring of its ranks exchanging at once, and on bare links at most twice the row's
    // two-way rate per pair of ranks (where not measured, one flow's rate: the sittings before the sixth).
    // The ring is the row's own, measured beside its frames with its round's bytes; the sittings before
    // the seventh measured it once at the run's start (8 MB), and there it is scaled by the load since (the
    // row's ping-pong against the run's start one, of other sizes: docs/scaling.md names what that cost).
    // Under a tbf limit a flow is the limit's, not the cores': the ring alone measures the cores then.
    const double pairs = (twoLevel ? nodes : ranks) / 2.0;
    const double ring = row.ringBytesPerSecond > 0 ? row.ringBytesPerSecond
                                                   : (twoLevel ? run.exchangeLeaders : run.exchangeAll) *
                                                         (in.linkLimited ? 1 : flow / run.start.linkBytesPerSecond);
    // With the two-way rate measured, a pair's two directions together go at twice it.
    const double pair = in.duplexBytesPerSecond > 0 ? 2 * in.duplexBytesPerSecond : flow;
    in.exchangeBytesPerSecond = in.linkLimited ? ring : std::min(pairs * pair, ring);
  }
  // The bench's partials are its own, copied into the window by the node's level (farm-render's are
  // rendered there); its shared-memory row has a frame of its own, auto's leader keeps the node's in the window.
  const bool copiedIn = !row.partialsInWindow;
  if (row.strategy == "shared-memory")
    return withinNodeSeconds(ranks, row.width, row.height, in, {copiedIn, copiedIn});
  if (twoLevel)
    return withinNodeSeconds(ranksPerNode, row.width, row.height, in, {copiedIn, false}) +
           messagesSeconds("auto", nodes, row.width, row.height, row.float16, in);
  const PositionNodes where = positionNodes(run);  // within a node, a transfer goes at memory speed
  return messagesSeconds(row.strategy, ranks, row.width, row.height, row.float16, in, row.radixK, &where);
}

// The most bytes one rank sends across a link in one round of the row's plan
// (auto across nodes of several ranks: the leaders' level), what its two-way
// ping-pong moves each way, and in how many messages (its ring sends them as
// pieces of that size: one eager message of 12-25 MB in a ring of 4 under
// tbf went at half the rate of the round's own 4-8 MB pieces,
// docs/scaling.md). Zero for shared memory.
struct BusiestRound {
  double bytes = 0;
  int messages = 0;
};
inline BusiestRound busiestLinkRound(const SimulatedRun& run, const SimulatedRow& row) {
  if (row.strategy == "shared-memory") return {};
  int ranksPerNode = 1;
  for (const auto& r : run.ranksOn) ranksPerNode = std::max(ranksPerNode, int(r.size()));
  const bool leaders = row.strategy == "auto" && run.ranksOn.size() > 1 && ranksPerNode > 1;
  const int ranks = leaders ? int(run.ranksOn.size()) : run.ranks();
  if (ranks < 2) return {};
  worker::CompositeOptions o;
  o.radixK = row.radixK;
  o.float16 = row.float16;
  const worker::CompositePlan plan =
      worker::planFor(farm::compositingByName().at(row.strategy), ranks, row.width, row.height, o);
  const PositionNodes where = positionNodes(run);
  const auto cross = [&](int a, int b) { return leaders || where.nodeOf[size_t(a)] != where.nodeOf[size_t(b)]; };
  const worker::PixelEncoding e = row.float16 ? worker::PixelEncoding::Float16 : worker::PixelEncoding::Float32;
  BusiestRound most;
  for (int r = 0; r < plan.rounds(); ++r)
    for (int pos = 0; pos < ranks; ++pos) {
      BusiestRound mine;
      for (const worker::Transfer& t : plan.round(pos, r).sends)
        if (cross(pos, t.peer)) mine.bytes += double(worker::maxPieceBytes(t.region, e)), ++mine.messages;
      if (mine.bytes > most.bytes) most = mine;
    }
  return most;
}

}  // namespace bench
