// Compositing benchmark: time per frame of every strategy at 1024x1024 and
// 1920x1080 on the ranks of this mpirun, next to the bandwidth bound of the
// busiest rank's bytes (an MPI ping-pong of the same bytes between ranks 0 and
// 1, measured right after each frame, so both see the same machine load), and
// the cost-model table for P = 2..4096 from the same plans.
//
// With more ranks than cores on a node the ranks' copies share the cores: the
// third bound (pp cores) is a ping-pong of the busiest node's received bytes
// divided by min(its ranks, its cores), at least the busiest receiver's.
//
// Where every rank is on one node, two rows more: "shared-memory", which
// sends no bytes, from partials copied into the shared window first and into
// a frame of the caller's own, and "shared in place", from partials rendered
// there into a frame there (what farm-render does). Their bounds are those of
// the bytes "auto" would send as messages.
//
// Across nodes (the simulated cluster, bench/compositing_on_nodes.sh) the
// ping-pongs cross the link (rank 0 and the first rank of another node), the
// visibility order keeps each node's ranks together (as FrameRenderer's split
// does) and "auto" composites in two levels. Every row also shows what the
// scaling model (bench/scaling_model.h) predicts from the link's measured
// latency and bandwidth and this machine's "over" and copy rates.
//
//   mpirun --oversubscribe -np 4 build/.../bench/bench_compositing [--repeat 10]
//   build/.../bench/bench_compositing --cost-model-only        (one rank is enough)
//   build/.../bench/bench_compositing --project --svg docs/scaling.svg   (one rank: 16-1024 nodes on paper)
//   bench/compositing_on_nodes.sh (root: the simulated nodes, bare and tbf-limited links; each row the
//       median of --rounds 5, every row once a round in turn, each round's fastest of --repeat 4 frames)
//   build/.../bench/bench_compositing --remodel docs/benchmarks/compositing_on_nodes_3.txt
//       (the model again on a recorded sitting's rows, from the inputs it printed)
#include <CLI/CLI.hpp>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_report.h"
#include "bench/compositing_scene.h"
#include "bench/remodel_sitting.h"
#include "bench/scaling_model.h"
#include "bench/svg_plot.h"
#include "farm/core/huge_page_memory.h"
#include "worker/compositing/composite_plan.h"
#include "worker/compositing/compositor.h"
#include "worker/compositing/cost_model.h"
#include "worker/compositing/mpi_waiting.h"
#include "worker/compositing/node_layout.h"
#include "worker/compositing/pixel_rows.h"
#include "worker/compositing/shared_images.h"
#include "worker/compositing/strategies.h"

using namespace worker;
using farm::PartialImage;

namespace {

using Size = bench::FrameSize;
using bench::loadAverage;
using bench::median;
using bench::parseSizes;
using bench::parseBitRate;
using bench::benchOrder;
using bench::syntheticPartial;

// Memory that grows, advised to huge pages from 2 MiB up.
struct HugeBuffer {
  char* data = nullptr;
  size_t capacity = 0;
  void reserve(size_t bytes) {
    if (bytes <= capacity && data) return;
    std::free(data);
    data = nullptr;
    const farm::HugePageBlock b = farm::allocateHugePageMemory(std::max(bytes, farm::kHugePageBytes));
    data = static_cast<char*>(b.data);
    capacity = b.bytes;
    std::memset(data, 0, capacity);
  }
  ~HugeBuffer() { std::free(data); }
};

// The slowest rank's `t`, and `t` of rank 0 (`fromRoot`), on every rank:
// ranks that took no part in a measurement wait for it asleep (a sleeping
// probe), so that on the shared cores they do not spin beside the ranks
// being timed (4 x 1: with two ranks spinning in MPI_Bcast beside it, the
// ping-pongs of the same bytes in two rows came out up to 1.44x apart,
// docs/scaling.md).
double agreeAsleep(double t, bool fromRoot) {
  double out = t;
  std::vector<MPI_Request> request(1, MPI_REQUEST_NULL);
  if (fromRoot)
    MPI_Ibcast(&out, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD, &request[0]);
  else
    MPI_Iallreduce(&t, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD, &request[0]);
  worker::waitAllRequests(true, request, MPI_STATUSES_IGNORE);
  return out;
}

// The rank that ping-pongs with rank 0: across the link to another node
// where there are nodes, else rank 1.
int& pingPongPeer() {
  static int peer = 1;
  return peer;
}

// One-way time of a `bytes` message between rank 0 and its peer (round trip
// / 2), through a buffer kept from call to call, in huge pages as the
// compositing buffers are (a ping-pong between 4 KiB pages is up to 1.5x
// slower here).
double pingPongSeconds(size_t bytes, int peer = pingPongPeer()) {
  static HugeBuffer buffer;
  buffer.reserve(std::max<size_t>(bytes, 1));
  int me = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  if (me == 0) {
    MPI_Send(buffer.data, int(bytes), MPI_BYTE, peer, 9, MPI_COMM_WORLD);
    MPI_Recv(buffer.data, int(bytes), MPI_BYTE, peer, 9, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  } else if (me == peer) {
    MPI_Recv(buffer.data, int(bytes), MPI_BYTE, 0, 9, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    MPI_Send(buffer.data, int(bytes), MPI_BYTE, 0, 9, MPI_COMM_WORLD);
  }
  return agreeAsleep((MPI_Wtime() - t0) / 2, true);
}

// Both ways at once: rank 0 and its peer each send `bytes` to the other and
// receive as many, as a round of the compositor does (its receives and sends
// posted together); the slower end's time. The same on every rank.
// In `pieces` messages (a row's round: its busiest rank's messages across
// links), receives posted first.
double twoWaySeconds(size_t bytes, int peer = pingPongPeer(), int pieces = 1) {
  static HugeBuffer out, in;
  out.reserve(std::max<size_t>(bytes, 1));
  in.reserve(std::max<size_t>(bytes, 1));
  int me = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Barrier(MPI_COMM_WORLD);
  const double t0 = MPI_Wtime();
  if (me == 0 || me == peer) {
    std::vector<MPI_Request> requests;
    const size_t piece = bytes / size_t(pieces);
    for (int send = 0; send < 2; ++send)
      for (int p = 0; p < pieces; ++p) {
        const size_t from = size_t(p) * piece, length = p + 1 == pieces ? bytes - from : piece;
        requests.emplace_back();
        if (send)
          MPI_Isend(out.data + from, int(length), MPI_BYTE, me == 0 ? peer : 0, 10, MPI_COMM_WORLD, &requests.back());
        else
          MPI_Irecv(in.data + from, int(length), MPI_BYTE, me == 0 ? peer : 0, 10, MPI_COMM_WORLD, &requests.back());
      }
    MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
  }
  return agreeAsleep(MPI_Wtime() - t0, false);
}

// One core's "over" (seconds a pixel, one 1024^2 row of RGBA float) and copy
// rate (bytes read and written a second) now: rank 0 times them while the
// other ranks wait asleep, so the core is its own unless something outside
// the bench takes it. Measured beside each frame, as the ping-pongs are, so
// a row's model carries the load of its own moment. The same on every rank.
struct CoreRates {
  double over = 0, copy = 0;
};
CoreRates coreRatesNow() {
  const size_t n = size_t(1) << 20;
  static std::vector<farm::RGBA> front(n, farm::RGBA{0.2f, 0.3f, 0.1f, 0.5f}), back(n, farm::RGBA{0.1f, 0.1f, 0.4f, 0.6f});
  int me = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Barrier(MPI_COMM_WORLD);
  double rates[2] = {0, 0};
  if (me == 0) {
    double t0 = MPI_Wtime();
    worker::overRow(front.data(), back.data(), n);
    rates[0] = (MPI_Wtime() - t0) / double(n);
    t0 = MPI_Wtime();
    std::memcpy(back.data(), front.data(), n * sizeof(farm::RGBA));
    rates[1] = 2.0 * double(n * sizeof(farm::RGBA)) / (MPI_Wtime() - t0);
    std::fill(back.begin(), back.end(), farm::RGBA{0.1f, 0.1f, 0.4f, 0.6f});
  }
  std::vector<MPI_Request> request(1, MPI_REQUEST_NULL);
  MPI_Ibcast(rates, 2, MPI_DOUBLE, 0, MPI_COMM_WORLD, &request[0]);
  worker::waitAllRequests(true, request, MPI_STATUSES_IGNORE);
  return {rates[0], rates[1]};
}

// Bytes that bound the transfers when ranks share cores: per node, the bytes
// its ranks receive over min(ranks, cores) (the receiver copies on shared
// memory), the most of any node, and at least `maxIn`. The same on every rank.
unsigned long long coreBoundBytes(unsigned long long received, unsigned long long maxIn) {
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int nodeRanks = 1;
  MPI_Comm_size(node, &nodeRanks);
  unsigned long long nodeBytes = 0;
  MPI_Allreduce(&received, &nodeBytes, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, node);
  MPI_Comm_free(&node);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  unsigned long long share = nodeBytes / std::min<unsigned long long>(unsigned(nodeRanks), cores), most = 0;
  MPI_Allreduce(&share, &most, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
  return std::max(most, maxIn);
}

// The bytes a second that the ranks of `rings` reach together when each sends
// `bytes` (8 MB at a run's start; beside a row's frames, the most one rank
// sends across a link in one of its rounds) to the next of its ring and
// receives as many from the one before, all rings at once: where the nodes
// share one machine's cores, what a round of simultaneous transfers gets (one
// ring of every rank: across the links; a ring within each node: within the
// nodes), in `pieces` messages (a row's round: its busiest rank's messages
// across links). The fastest of `times` (the first of several only warms the
// connections); ranks in no ring wait asleep. The same on every rank.
double exchangeBytesPerSecond(const std::vector<std::vector<int>>& rings, size_t bytes = size_t(8) << 20,
                              int times = 7, int pieces = 1) {
  int me = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  static HugeBuffer out, in;
  out.reserve(bytes);
  in.reserve(bytes);
  int next = -1, previous = -1;
  size_t exchanging = 0;
  for (const std::vector<int>& ring : rings) {
    const int n = int(ring.size());
    if (n < 2) continue;
    exchanging += size_t(n);
    const auto at = std::find(ring.begin(), ring.end(), me);
    if (at == ring.end()) continue;
    const int pos = int(at - ring.begin());
    next = ring[size_t((pos + 1) % n)], previous = ring[size_t((pos + n - 1) % n)];
  }
  double best = 1e30;
  for (int i = 0; i < times; ++i) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    if (next >= 0) {
      // Receives posted first, then the sends, as a round of the compositor posts them.
      std::vector<MPI_Request> requests;
      const size_t piece = bytes / size_t(pieces);
      for (int p = 0; p < pieces; ++p) {
        const size_t from = size_t(p) * piece, length = p + 1 == pieces ? bytes - from : piece;
        requests.emplace_back();
        MPI_Irecv(in.data + from, int(length), MPI_BYTE, previous, 11, MPI_COMM_WORLD, &requests.back());
      }
      for (int p = 0; p < pieces; ++p) {
        const size_t from = size_t(p) * piece, length = p + 1 == pieces ? bytes - from : piece;
        requests.emplace_back();
        MPI_Isend(out.data + from, int(length), MPI_BYTE, next, 11, MPI_COMM_WORLD, &requests.back());
      }
      MPI_Waitall(int(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    }
    const double slowest = agreeAsleep(MPI_Wtime() - t0, false);
    if (i > 0 || times == 1) best = std::min(best, slowest);  // the first of several warms the connections
  }
  return exchanging ? double(bytes) * double(exchanging) / best : 0;
}

// What every rank copying 32 MB at once reaches together (read and written),
// bytes a second: where the nodes share one machine's memory and cores, what
// all nodes' shared-memory levels get at once. The fastest of several; the
// same on every rank.
double everyRankCopyBytesPerSecond(int times = 6) {
  const size_t bytes = size_t(32) << 20;
  static HugeBuffer from, to;
  from.reserve(bytes);
  to.reserve(bytes);
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  double best = 1e30;
  for (int i = 0; i < times; ++i) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    std::memcpy(to.data, from.data, bytes);
    double t = MPI_Wtime() - t0, slowest = 0;
    MPI_Allreduce(&t, &slowest, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    best = std::min(best, slowest);
  }
  return 2.0 * double(bytes) * ranks / best;
}

// One flow within a node (rank 0 and the next rank of its node) and every
// node's ranks exchanging within their nodes at once, bytes a second: what a
// transfer between two ranks of one node gets from Open MPI's shared-memory
// transport while the nodes share the cores. Zero where no node has two ranks.
struct WithinNodeRates {
  double flow = 0, exchange = 0;
};
// `times` 1: one of each, beside a row's frames (warm already).
WithinNodeRates withinNodeRates(const NodeLayout& layout, int times = 6) {
  if (layout.ranksOn(0).size() < 2) return {};
  const int peer = layout.ranksOn(0)[1];
  const size_t bytes = size_t(8) << 20;
  if (times > 1) pingPongSeconds(bytes, peer);
  std::vector<double> pps;
  for (int i = 0; i < times; ++i) pps.push_back(pingPongSeconds(bytes, peer));
  std::vector<std::vector<int>> rings;
  for (int n = 0; n < layout.nodes(); ++n) rings.push_back(layout.ranksOn(n));
  return {double(bytes) / *std::min_element(pps.begin(), pps.end()),
          exchangeBytesPerSecond(rings, bytes, times > 1 ? 7 : 1)};
}

// The scaling model's inputs as this run measures them: the link's latency
// and bandwidth (ping-pongs of 64 bytes and 8 MB between rank 0 and its peer,
// the fastest of several), and one core's "over" and copy rates (the same
// rows the compositor runs). The same on every rank.
bench::ScalingInputs measureInputs(int coresPerNode) {
  bench::ScalingInputs in;
  in.coresPerNode = std::max(1, coresPerNode);
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (ranks > 1) {  // one rank (--project) has no link to measure
    std::vector<double> small, big;
    pingPongSeconds(64);
    for (int i = 0; i < 40; ++i) small.push_back(pingPongSeconds(64));
    const size_t bytes = size_t(8) << 20;
    pingPongSeconds(bytes);
    for (int i = 0; i < 6; ++i) big.push_back(pingPongSeconds(bytes));
    in.latencySeconds = *std::min_element(small.begin(), small.end());
    in.linkBytesPerSecond = double(bytes) / std::max(1e-9, *std::min_element(big.begin(), big.end()) - in.latencySeconds);
  }
  for (int i = 0; i < 6; ++i) {  // the fastest of several
    const CoreRates core = coreRatesNow();
    in.overSecondsPerPixel = i ? std::min(in.overSecondsPerPixel, core.over) : core.over;
    in.copyBytesPerSecond = i ? std::max(in.copyBytesPerSecond, core.copy) : core.copy;
  }
  return in;
}

// Compositing and frame times on 16-1024 nodes of a real cluster, on paper:
// the scaling model with a published interconnect (100 Gbit/s, 1.5 us) and
// this machine's measured "over" and copy rates, beside published figures.
void printProjection(const bench::ScalingInputs& measured, int ranksPerNode, double render1, double imbalance,
                     const std::string& svgPath) {
  bench::ScalingInputs in = measured;
  in.latencySeconds = 1.5e-6;
  in.linkBytesPerSecond = 100e9 / 8;
  in.coresPerNode = ranksPerNode;
  in.nodeMemoryBytesPerSecond = 204.8e9;  // one socket of 8 DDR4-3200 channels (8 x 25.6 GB/s)
  struct Frame {
    const char* name;
    int w, h;
  };
  const std::vector<Frame> frames = {{"1024x1024", 1024, 1024}, {"1920x1080", 1920, 1080}, {"8192x8192 (64 Mpx)", 8192, 8192}};
  std::printf("\nProjection: N nodes of %d ranks (one a core), 100 Gbit/s links, 1.5 us a message; this machine's "
              "over %.2f ns/px and copy %.1f GB/s a core, %.1f GB/s a node's memory; render of one frame on one rank %.1f s, "
              "busiest rank's share %.2f; full-frame partials, float32 on the wire\n",
              ranksPerNode, in.overSecondsPerPixel * 1e9, in.copyBytesPerSecond / 1e9, in.nodeMemoryBytesPerSecond / 1e9,
              render1, imbalance);
  std::printf("%-20s %6s %7s  %-12s %10s %10s %10s %10s %10s\n", "frame", "nodes", "ranks", "between", "within ms",
              "between ms", "comp ms", "render ms", "frame ms");
  bench::SvgPlot plot;
  plot.title = "volfarm on paper: composite and frame time against nodes (" +
               std::to_string(ranksPerNode) + " ranks each, 100 Gbit/s, 1.5 us)";
  plot.xLabel = "nodes";
  plot.yLabel = "ms per frame (log)";
  plot.logX = true;
  plot.logY = true;
  plot.markParetoFront = false;
  for (const Frame& f : frames) {
    bench::PlotSeries comp{std::string("composite ") + f.name, {}};
    bench::PlotSeries frame{std::string("render + composite ") + f.name, {}};
    for (int nodes = 16; nodes <= 1024; nodes *= 2) {
      const double within = bench::withinNodeSeconds(ranksPerNode, f.w, f.h, in);
      const double between = bench::messagesSeconds("auto", nodes, f.w, f.h, false, in);
      const double render = render1 / (double(nodes) * ranksPerNode) * imbalance;
      worker::CompositeOptions o;
      std::printf("%-20s %6d %7d  %-12s %10.3f %10.3f %10.3f %10.3f %10.3f\n", f.name, nodes, nodes * ranksPerNode,
                  std::string(worker::chooseCompositeStrategy(nodes, f.w, f.h, o)).c_str(), within * 1e3, between * 1e3,
                  (within + between) * 1e3, render * 1e3, (within + between + render) * 1e3);
      comp.points.push_back({double(nodes), (within + between) * 1e3, ""});
      if (f.w == 1920) frame.points.push_back({double(nodes), (within + between + render) * 1e3, ""});
    }
    plot.series.push_back(comp);
    if (!frame.points.empty()) plot.series.push_back(frame);
  }
  // Published: Radix-k with bounding boxes and run-length encoding, 64 Mpx composited in 0.08 s on 32K
  // processes of a Blue Gene/P (Kendall et al. 2010), placed at 32768 ranks: 32768 / ranksPerNode nodes.
  plot.series.push_back({"Radix-k, 64 Mpx (Kendall 2010)",
                         {{32768.0 / ranksPerNode, 80, "0.08 s"}}});
  if (!svgPath.empty()) {
    plot.write(svgPath);
    std::printf("wrote %s\n", svgPath.c_str());
  }
}

void printCostModel(const std::vector<Size>& sizes, bool allP) {
  std::vector<int> ps;
  if (allP) {
    for (int p = 2; p <= 4096; ++p) ps.push_back(p);
  } else {
    ps = {2, 3, 4, 5, 6, 7, 8, 12, 16, 24, 31, 32, 64, 100, 128, 256, 500, 512, 1000, 1024, 2048, 3000, 4096};
  }
  struct Named {
    std::string label;
    std::string strategy;
    int k;
  };
  const std::vector<Named> strategies = {{"binary-swap", "binary-swap", 2}, {"radix-k k=4", "radix-k", 4},
                                         {"radix-k k=8", "radix-k", 8}, {"direct-send", "direct-send", 0}};
  for (const Size& s : sizes) {
    std::printf("\nCost model, %dx%d float32 (dense partials; per rank = busiest rank, gather included)\n", s.w, s.h);
    std::printf("%6s  %-12s %6s %10s %12s %10s %10s %12s\n", "P", "strategy", "rounds", "msgs/rank", "MB/rank",
                "MB mean", "root msgs", "model ms");
    for (int p : ps) {
      for (const Named& n : strategies) {
        CompositeOptions o;
        o.radixK = n.k;
        const StrategyCost c = costOf(planFor(farm::compositingByName().at(n.strategy), p, s.w, s.h, o), false);
        std::printf("%6d  %-12s %6d %10llu %12.2f %10.2f %10llu %12.3f\n", p, n.label.c_str(), c.rounds,
                    (unsigned long long)c.maxMessagesPerRank, c.maxBytesPerRank / 1e6, c.meanBytesPerRank / 1e6,
                    (unsigned long long)c.rootMessagesReceived, c.estimatedSeconds * 1e3);
      }
      CompositeOptions o;
      std::printf("%6d  auto -> %s\n", p, std::string(chooseCompositeStrategy(p, s.w, s.h, o)).c_str());
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int me = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &me);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);

  CLI::App app{"sort-last compositing benchmark"};
  std::string sizesText = "1024x1024,1920x1080";
  int repeat = 10;
  bool costOnly = false, noCost = false, allP = false, fullFrame = false, noFloat16 = false;
  std::string only;
  app.add_option("--sizes", sizesText, "frame sizes, WxH[,WxH...]");
  app.add_option("--repeat", repeat, "timed frames per case (median reported)");
  int benchRounds = 1;
  app.add_option("--rounds", benchRounds,
                 "rounds of every case in turn, each of --repeat frames; each column the median of its rounds "
                 "(spread: the slowest round's time over the fastest's)")
      ->check(CLI::PositiveNumber);
  bool best = false;
  app.add_flag("--best", best,
               "report the fastest frame and the fastest ping-pongs instead of medians (on a loaded machine: "
               "the cost without the other load's time slices)");
  app.add_flag("--cost-model-only", costOnly, "print the cost-model table only");
  app.add_flag("--no-cost-model", noCost, "skip the cost-model table");
  app.add_flag("--all-p", allP, "cost model for every P in 2..4096");
  app.add_flag("--full-frame", fullFrame, "every partial covers the whole frame (worst case)");
  app.add_flag("--no-float16", noFloat16, "float32 on the wire only");
  app.add_option("--strategy", only, "one strategy label only (e.g. auto, binary-swap, \"radix-k k=4\")");
  std::string linkRate;
  app.add_option("--link-rate", linkRate, "the tbf rate the links are limited to (e.g. 1gbit), for the model");
  bool project = false;
  std::string svg;
  int projectRanks = 32;
  double render1 = 16.0, imbalance = 1.5;  // docs/scaling.md: a 1080p frame of a 2048^3 volume, busiest share at P = 4
  app.add_flag("--project", project, "the scaling model on 16-1024 nodes at 100 Gbit/s, 1.5 us (no compositing runs)");
  app.add_option("--svg", svg, "with --project: write the plot here");
  app.add_option("--project-ranks", projectRanks, "with --project: ranks per node");
  app.add_option("--render-seconds", render1, "with --project: one frame's render on one rank, seconds");
  app.add_option("--imbalance", imbalance, "with --project: the busiest rank's render over an even share");
  std::vector<std::string> remodel;
  app.add_option("--remodel", remodel,
                 "the scaling model again on raw outputs of bench/compositing_on_nodes.sh (no compositing runs)");
  bool markdown = false;
  app.add_flag("--markdown", markdown, "with --remodel: the rows as docs/scaling.md's table");
  bool twoWayUnderLimit = false;
  app.add_flag("--two-way-under-limit", twoWayUnderLimit,
               "with --remodel: under a binding tbf limit too, a rank's two directions at its row's two-way "
               "ping-pong's rate (default: each at the limit)");
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  if (!remodel.empty()) {
    if (me == 0)
      for (const std::string& f : remodel) bench::remodelSitting(f, markdown, twoWayUnderLimit);
    MPI_Finalize();
    return 0;
  }
  const std::vector<Size> sizes = parseSizes(sizesText);
  if (project) {
    const bench::ScalingInputs in = measureInputs(1);
    if (me == 0) printProjection(in, projectRanks, render1, imbalance, svg);
    MPI_Finalize();
    return 0;
  }

  if (!costOnly && ranks >= 2) {
    const NodeLayout layout(MPI_COMM_WORLD);
    if (layout.spansNodes()) pingPongPeer() = layout.ranksOn(1).front();
    // The simulated nodes share this machine's cores.
    const int cores = std::max(1, int(std::thread::hardware_concurrency()) / layout.nodes());
    bench::ScalingInputs startInputs = measureInputs(cores);
    startInputs.linksShareCores = layout.spansNodes();  // simulated nodes: one machine's cores copy every transfer
    if (layout.spansNodes()) startInputs.sharedCores = int(std::max(1u, std::thread::hardware_concurrency()));
    // All ranks at once (a one-level strategy's round), and the node leaders alone (auto's level between nodes).
    std::vector<int> everyRank, leaders;  // every rank, the nodes in turn: each step of the ring crosses a link
    for (size_t i = 0; int(everyRank.size()) < ranks; ++i)
      for (int n = 0; n < layout.nodes(); ++n)
        if (i < layout.ranksOn(n).size()) everyRank.push_back(layout.ranksOn(n)[i]);
    for (int n = 0; n < layout.nodes(); ++n) leaders.push_back(layout.ranksOn(n).front());
    const double exchangeAll = layout.spansNodes() ? exchangeBytesPerSecond({everyRank}) : 0;
    const double exchangeLeaders = layout.spansNodes() ? exchangeBytesPerSecond({leaders}) : 0;
    if (layout.spansNodes()) {
      const WithinNodeRates near = withinNodeRates(layout);
      startInputs.localFlowBytesPerSecond = near.flow;
      startInputs.localExchangeBytesPerSecond = near.exchange;
      // Each node's shared-memory level gets its share of what the machine copies with every rank at once.
      startInputs.nodeMemoryBytesPerSecond = everyRankCopyBytesPerSecond() / layout.nodes();
    }
    // Links limited below what the cores copy: the measured bandwidth is near the limit, not below it.
    const double linkLimit = linkRate.empty() ? 0 : parseBitRate(linkRate) / 8;
    startInputs.linkLimited = linkLimit > 0 && startInputs.linkBytesPerSecond > 0.7 * linkLimit;
    const bench::ScalingInputs& inputs = startInputs;
    bench::SimulatedRun run{startInputs, linkLimit, exchangeAll, exchangeLeaders, bench::ranksOnNodes(layout), {}};
    if (me == 0) {
      std::printf("Compositing time per frame, P = %d, %s partials; each frame is followed by ping-pongs\n"
                  "between ranks 0 and 1 of the busiest sender's bytes (pp out: the bound) and of the busiest\n"
                  "receiver's (pp in: the root receives most of the frame in the gather), and of the busiest\n"
                  "node's received bytes over min(ranks, cores) (pp cores: ranks that share a core share its\n"
                  "copies; %u cores here); %s of %d frames; %d round(s) of every row in turn, each column the\n"
                  "median of the rounds' (spread: the slowest round's time over the fastest's);\n"
                  "load average %s\n",
                  ranks, fullFrame ? "full-frame" : "overlapping column-band", std::max(1u, std::thread::hardware_concurrency()),
                  best ? "the fastest (ratios of the fastest)" : "medians", repeat, benchRounds, loadAverage().c_str());
      if (layout.spansNodes()) {
        std::printf("on %d nodes (", layout.nodes());
        for (int n = 0; n < layout.nodes(); ++n)
          std::printf("%s%s %zu", n ? ", " : "", layout.nodeName(n).c_str(), layout.ranksOn(n).size());
        std::printf("); the ping-pongs cross the link (rank 0 and rank %d on %s)\n", pingPongPeer(),
                    layout.nodeName(1).c_str());
      }
      std::printf("model inputs: latency %.1f us, bandwidth %.2f GB/s (%s; each row's model takes the bandwidth of "
                  "its own pp out), over %.2f ns/px, copy %.1f GB/s a core, %d core(s) a node%s\n",
                  inputs.latencySeconds * 1e6, inputs.linkBytesPerSecond / 1e9,
                  layout.spansNodes() ? "the link" : "between ranks 0 and 1", inputs.overSecondsPerPixel * 1e9,
                  inputs.copyBytesPerSecond / 1e9, inputs.coresPerNode,
                  inputs.linksShareCores ? ", the nodes share the cores" : "");
      if (!linkRate.empty())
        std::printf("links limited to %s: %s\n", linkRate.c_str(),
                    inputs.linkLimited ? "the link sets the pace (a round: its busiest node's bytes in or out), "
                                         "unless the shared cores are slower"
                                       : "the cores copy slower than that, the limit does not bind");
      if (layout.spansNodes())
        std::printf("a ring of all ranks exchanging at once reaches %.2f GB/s together, of the node leaders %.2f: "
                    "a round's bytes together go no faster (the shared cores; on bare links at most the pairs' pp "
                    "both rates; each row's model takes the ring measured beside its frames, the ring column), a "
                    "rank's no faster than its pp out; %d ranks composite on %d cores\n",
                    exchangeAll / 1e9, exchangeLeaders / 1e9, ranks, inputs.sharedCores);
      if (layout.spansNodes())
        std::printf("every rank copying at once: %.1f GB/s together, a node's share %.1f GB/s: a node's shared-memory "
                    "level moves its partials and frame no faster\n",
                    inputs.nodeMemoryBytesPerSecond * layout.nodes() / 1e9, inputs.nodeMemoryBytesPerSecond / 1e9);
      if (inputs.localFlowBytesPerSecond > 0)
        std::printf("within a node: one flow %.2f GB/s (8 MB between rank 0 and rank %d on %s), every node's ranks "
                    "exchanging within their nodes at once %.2f GB/s together: a transfer between two ranks of one "
                    "node goes no faster (Open MPI's shared-memory transport, on the shared cores)\n",
                    inputs.localFlowBytesPerSecond / 1e9, layout.ranksOn(0)[1], layout.nodeName(0).c_str(),
                    inputs.localExchangeBytesPerSecond / 1e9);
      std::printf("beside each frame also: a two-way ping-pong (pp both: the most one rank sends across the link in\n"
                  "one round, MB both, sent and received at once by rank 0 and its peer, as a round of the compositor\n"
                  "does), and one core's over (ns/px) and copy (GB/s) on rank 0 while the others wait asleep; each\n"
                  "row's model takes these of its own frames; and, in GB/s together, the ring of the row's ranks\n"
                  "(ring: every rank, or auto's node leaders, each sending MB both to the next at once; of two\n"
                  "ranks, the pp both), and within the nodes one flow, the nodes' rings and a node's share of every\n"
                  "rank copying at once (near, near ring, node copy; 0: no node of two ranks); the transfers across\n"
                  "the links last, so that every frame starts with the tbf buckets drained\n");
      std::printf("%-10s %3s  %-30s %-7s %9s %9s %6s %8s %9s %6s %9s %6s %9s %6s %5s %6s %6s %8s %9s %6s %6s %6s %6s %6s %6s   %s\n", "size", "P", "strategy",
                  "wire", "ms/frame", "pp out", "ratio", "MB out", "pp in", "ratio", "pp cores", "ratio", "model ms",
                  "/meas", "msgs", "rounds", "spread", "MB both", "pp both", "over", "copy", "ring", "near", "nring",
                  "ncopy", "slowest rank: pack / wait / transfer / composite / rest ms, gather ms");
    }
    struct Variant {
      std::string label, strategy;
      int k;
      bool f16;
      bool inPlace = false;  // the partial lies in the shared window
    };
    SharedImages space(MPI_COMM_WORLD);
    std::vector<Variant> variants;
    for (bool f16 : {false, true}) {
      if (f16 && noFloat16) continue;
      for (const Variant& v : {Variant{"binary-swap", "binary-swap", 2, f16}, Variant{"radix-k k=2", "radix-k", 2, f16},
                               Variant{"radix-k k=4", "radix-k", 4, f16}, Variant{"direct-send", "direct-send", 0, f16},
                               Variant{"auto", "auto", 4, f16}})
        if (only.empty() || only == v.label) variants.push_back(v);
    }
    if (space.usable())
      for (const Variant& v : {Variant{"shared-memory", "shared-memory", 0, false, false},
                               Variant{"shared in place", "shared-memory", 0, false, true}})
        if (only.empty() || only == v.label) variants.push_back(v);
    for (const Size& s : sizes) {
      const PartialImage local = syntheticPartial(s.w, s.h, me, ranks, fullFrame);
      PartialImage inPlace;  // the same pixels, as if rendered into the shared window
      if (space.usable()) {
        inPlace = PartialImage(s.w, s.h, local.rect(), space.partialMemory(s.w, s.h));
        std::copy(local.pixels().begin(), local.pixels().end(), inPlace.pixels().begin());
      }
      const std::vector<int> order = benchOrder(layout, ranks);
      run.order = order;
      // One round of a row: a warm-up frame, then `repeat` timed frames, each
      // followed by its ping-pongs; the round's value of each column is the
      // fastest (--best) or the median of its frames.
      struct RowRound {
        double time = 0, pp = 0, ppIn = 0, ppCore = 0, ratio = 0, ratioIn = 0, ratioCore = 0;
        double ppBoth = 0, over = 0, copy = 0;  // beside the frames: two ways at once; one core's rates
        double exchangeBytes = 0;               // what the two-way ping-pong moved each way
        // Beside the frames too, bytes a second: the ring of the row's ranks across the links (every rank;
        // auto's leaders), and within the nodes one flow, the nodes' rings and every rank copying at once.
        double ring = 0, nearFlow = 0, nearRing = 0, nodeCopy = 0;
        double split[6] = {};  // pack, wait, transfer, composite, rest, gather
        unsigned long long maxBytes = 0, maxMsgs = 0;
        int rounds = 0;
        std::string label;
      };
      const auto runRound = [&](const Variant& v) {
        CompositeOptions opt;
        opt.strategy = farm::compositingByName().at(v.strategy);
        opt.radixK = v.k;
        opt.float16 = v.f16;
        CompositeStats stats;
        PartialImage frame;  // kept from frame to frame, as a caller of compositeInto keeps it
        // Warm-up frame: buffers grow to their size; its bytes size the ping-pong
        // (for shared memory, the bytes of auto's messages).
        const bool shared = v.strategy == "shared-memory";
        if (shared) compositeInto(MPI_COMM_WORLD, local, order, CompositeOptions{}, frame, &stats);
        const CompositeStats messages = stats;
        opt.shared = shared ? &space : nullptr;
        if (v.strategy == "auto" && layout.spansNodes()) opt.nodes = &layout;  // two levels, as FrameRenderer does
        const PartialImage& partial = v.inPlace ? inPlace : local;
        if (v.inPlace && me == 0) frame = PartialImage::borrowing(s.w, s.h, {0, 0, s.w, s.h}, space.frameMemory(s.w, s.h));
        compositeInto(MPI_COMM_WORLD, partial, order, opt, frame, &stats);
        if (shared) {
          stats.bytesSent = messages.bytesSent;
          stats.bytesReceived = messages.bytesReceived;
        }
        unsigned long long bytes = stats.bytesSent, maxBytes = 0, msgs = stats.messagesSent, maxMsgs = 0;
        unsigned long long in = stats.bytesReceived, maxIn = 0;
        MPI_Allreduce(&bytes, &maxBytes, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
        MPI_Allreduce(&in, &maxIn, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
        MPI_Allreduce(&msgs, &maxMsgs, 1, MPI_UNSIGNED_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
        const unsigned long long coreBytes = coreBoundBytes(in, maxIn);
        pingPongSeconds(size_t(std::max({maxBytes, maxIn, coreBytes})));
        // The most one rank sends across the link in one round: what the two-way ping-pong moves each way.
        const bench::BusiestRound busiest =
            layout.spansNodes() ? bench::busiestLinkRound(run, {v.strategy, v.k, v.f16, s.w, s.h}) : bench::BusiestRound{};
        const size_t exchangeBytes = size_t(busiest.bytes);
        const int pieces = std::max(1, busiest.messages);
        // The ranks whose round the cores term of the row's model prices: auto across nodes composites
        // between the node leaders, a strategy by name over every rank (each step of the ring crosses a
        // link). A ring of two is rank 0 and its peer: the two-way ping-pong, both directions together.
        const std::vector<int>& ringRanks = v.strategy == "auto" && layout.spansNodes() ? leaders : everyRank;
        const bool ringIsTwoWay = ringRanks.size() == 2 && std::count(ringRanks.begin(), ringRanks.end(), 0) &&
                                  std::count(ringRanks.begin(), ringRanks.end(), pingPongPeer());
        const bool measureRing = exchangeBytes && !ringIsTwoWay;
        const bool nearRates = layout.spansNodes() && layout.ranksOn(0).size() > 1;
        if (exchangeBytes) twoWaySeconds(exchangeBytes, pingPongPeer(), pieces);
        if (measureRing) exchangeBytesPerSecond({ringRanks}, exchangeBytes, 1, pieces);
        std::vector<double> boths, overs, copies, rings, nearFlows, nearRings, nodeCopies;  // rates negated: least is fastest
        std::vector<double> times, pps, ratios, ppIns, ratioIns, ppCores, ratioCores, pack, wait, transfer, comp, rest, gather;
        for (int i = 0; i < repeat; ++i) {
          MPI_Barrier(MPI_COMM_WORLD);
          const double t0 = MPI_Wtime();
          compositeInto(MPI_COMM_WORLD, partial, order, opt, frame, &stats);
          const double t = MPI_Wtime() - t0;
          // The slowest rank's time and its split.
          struct {
            double t;
            int rank;
          } mine{t, me}, slowest{};
          // Ranks done first wait for the slowest asleep: spinning here, they took the shared cores from
          // the ranks still compositing (auto's node leaders, while the other ranks of their nodes are
          // done; the root in the gather), which on a cluster run on cores of their own.
          std::vector<MPI_Request> reduction(1, MPI_REQUEST_NULL);
          MPI_Iallreduce(&mine, &slowest, 1, MPI_DOUBLE_INT, MPI_MAXLOC, MPI_COMM_WORLD, &reduction[0]);
          worker::waitAllRequests(true, reduction, MPI_STATUSES_IGNORE);
          double split[5] = {stats.packSeconds, stats.waitSeconds, stats.transferSeconds, stats.compositeSeconds,
                             stats.gatherSeconds};
          MPI_Bcast(split, 5, MPI_DOUBLE, slowest.rank, MPI_COMM_WORLD);
          // Then what the row's model takes, measured now: the cores first, the transfers across the links
          // last, so that the next frame starts, as the one before it did, with the tbf buckets of every
          // node's link drained (tbf's 4 MB burst; frames of a real link get none), and the ring, which
          // moves bytes from every node, last of all.
          const CoreRates core = coreRatesNow();
          overs.push_back(core.over);
          copies.push_back(-core.copy);  // the fastest copy is the least of these
          if (nearRates) {
            const WithinNodeRates near = withinNodeRates(layout, 1);
            nearFlows.push_back(-near.flow);
            nearRings.push_back(-near.exchange);
            nodeCopies.push_back(-everyRankCopyBytesPerSecond(1) / layout.nodes());
          }
          const double pp = pingPongSeconds(size_t(maxBytes));
          const double ppIn = maxIn == maxBytes ? pp : pingPongSeconds(size_t(maxIn));  // the same bytes: the same flow
          const double ppCore = coreBytes == maxIn ? ppIn : pingPongSeconds(size_t(coreBytes));
          if (exchangeBytes) boths.push_back(twoWaySeconds(exchangeBytes, pingPongPeer(), pieces));
          if (measureRing) rings.push_back(-exchangeBytesPerSecond({ringRanks}, exchangeBytes, 1, pieces));
          if (ringIsTwoWay && exchangeBytes) rings.push_back(-2.0 * double(exchangeBytes) / boths.back());
          times.push_back(slowest.t);
          pps.push_back(pp);
          ratios.push_back(pp > 0 ? slowest.t / pp : 0);
          ppIns.push_back(ppIn);
          ratioIns.push_back(ppIn > 0 ? slowest.t / ppIn : 0);
          ppCores.push_back(ppCore);
          ratioCores.push_back(ppCore > 0 ? slowest.t / ppCore : 0);
          pack.push_back(split[0]);
          wait.push_back(split[1]);
          transfer.push_back(split[2]);
          comp.push_back(split[3]);
          rest.push_back(slowest.t - split[0] - split[1] - split[2] - split[3]);
          gather.push_back(split[4]);
        }
        // Medians, or (--best) the fastest frame with its split, ratios of the fastest.
        const size_t fastest = size_t(std::min_element(times.begin(), times.end()) - times.begin());
        const auto pick = [&](const std::vector<double>& x) { return best ? x[fastest] : median(x); };
        const auto least = [](const std::vector<double>& x) { return *std::min_element(x.begin(), x.end()); };
        const auto bound = [&](const std::vector<double>& x) { return best ? least(x) : median(x); };
        const auto ratio = [&](const std::vector<double>& pp, const std::vector<double>& r) {
          return best ? (least(pp) > 0 ? least(times) / least(pp) : 0) : median(r);
        };
        RowRound r;
        r.time = pick(times), r.pp = bound(pps), r.ppIn = bound(ppIns), r.ppCore = bound(ppCores);
        r.ratio = ratio(pps, ratios), r.ratioIn = ratio(ppIns, ratioIns), r.ratioCore = ratio(ppCores, ratioCores);
        const double split[6] = {pick(pack), pick(wait), pick(transfer), pick(comp), pick(rest), pick(gather)};
        std::copy(split, split + 6, r.split);
        r.ppBoth = boths.empty() ? 0 : bound(boths);
        r.over = bound(overs), r.copy = -bound(copies);
        const auto rate = [&](const std::vector<double>& negated) { return negated.empty() ? 0 : -bound(negated); };
        r.ring = rate(rings), r.nearFlow = rate(nearFlows), r.nearRing = rate(nearRings), r.nodeCopy = rate(nodeCopies);
        r.exchangeBytes = double(exchangeBytes);
        r.maxBytes = maxBytes, r.maxMsgs = maxMsgs, r.rounds = stats.rounds;
        r.label = v.label;
        if (v.label == "auto")
          r.label = "auto->" + (stats.strategy == "two-level" ? stats.withinNode + "+" + stats.betweenNodes : stats.strategy);
        return r;
      };
      // The rounds: every row once a round, in turn (every other round in the
      // reverse order), so that a change of the machine's load between rounds
      // meets every row alike.
      std::vector<std::vector<RowRound>> rowRounds(variants.size());
      for (int round = 0; round < benchRounds; ++round)
        for (size_t i = 0; i < variants.size(); ++i) {
          const size_t row = round % 2 ? variants.size() - 1 - i : i;
          rowRounds[row].push_back(runRound(variants[row]));
        }
      for (size_t row = 0; row < variants.size(); ++row) {
        const std::vector<RowRound>& rr = rowRounds[row];
        // Each column the median of its rounds; the split that of the round of the median time.
        const auto of = [&](double RowRound::*field) {
          std::vector<double> x;
          for (const RowRound& r : rr) x.push_back(r.*field);
          return median(x);
        };
        std::vector<size_t> byTime(rr.size());
        for (size_t i = 0; i < rr.size(); ++i) byTime[i] = i;
        std::sort(byTime.begin(), byTime.end(), [&](size_t a, size_t b) { return rr[a].time < rr[b].time; });
        const RowRound& mid = rr[byTime[byTime.size() / 2]];
        const double time = of(&RowRound::time), pp = of(&RowRound::pp);
        const double spread = rr[byTime.front()].time > 0 ? rr[byTime.back()].time / rr[byTime.front()].time : 0;
        const Variant& v = variants[row];
        // What the scaling model says of this row, with the link's bandwidth of this row's ping-pongs
        // (measured beside its frames: the same machine load).
        const double ppBoth = of(&RowRound::ppBoth), over = of(&RowRound::over), copy = of(&RowRound::copy);
        const double ring = of(&RowRound::ring), nearFlow = of(&RowRound::nearFlow), nearRing = of(&RowRound::nearRing),
                     nodeCopy = of(&RowRound::nodeCopy);
        const double model = bench::simulatedRowSeconds(
            run, {v.strategy, v.k, v.f16, s.w, s.h, double(mid.maxBytes), mid.maxBytes > 0 ? pp : 0, mid.exchangeBytes,
                  ppBoth, over, copy, ring, nearFlow, nearRing, nodeCopy, v.inPlace});
        if (me == 0)
          std::printf("%4dx%-5d %3d  %-30s %-7s %9.2f %9.2f %6.2f %8.2f %9.2f %6.2f %9.2f %6.2f %9.2f %6.2f %5llu %6d %6.2f %8.2f %9.2f %6.2f %6.1f %6.2f %6.2f %6.2f %6.1f   %.2f / %.2f / %.2f / %.2f / %.2f, %.2f\n",
                      s.w, s.h, ranks, mid.label.c_str(), v.f16 ? "float16" : "float32", time * 1e3, pp * 1e3,
                      of(&RowRound::ratio), mid.maxBytes / 1e6, of(&RowRound::ppIn) * 1e3, of(&RowRound::ratioIn),
                      of(&RowRound::ppCore) * 1e3, of(&RowRound::ratioCore), model * 1e3, model / time, mid.maxMsgs,
                      mid.rounds, spread, mid.exchangeBytes / 1e6, ppBoth * 1e3, over * 1e9, copy / 1e9, ring / 1e9,
                      nearFlow / 1e9, nearRing / 1e9, nodeCopy / 1e9, mid.split[0] * 1e3, mid.split[1] * 1e3, mid.split[2] * 1e3,
                      mid.split[3] * 1e3, mid.split[4] * 1e3, mid.split[5] * 1e3);
      }
    }
    if (me == 0) std::printf("load average after: %s\n", loadAverage().c_str());
  }
  if (me == 0 && !noCost) printCostModel(sizes, allP);
  MPI_Finalize();
  return 0;
}
