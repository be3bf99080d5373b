// Every compositing strategy against the serial "over" of the gathered inputs:
// random rects (some empty, some off screen), random content, random
// visibility order; float32 within 1e-5, float16 within 1/255, shared memory
// exactly (the same "over"s in the same order).
// Only EXPECT (never ASSERT) before collectives, so no rank leaves early.
#include <gtest/gtest.h>
#include <mpi.h>

#include <random>

#include "worker/compositing/composite_plan.h"
#include "worker/compositing/compositor.h"
#include "worker/compositing/cost_model.h"
#include "worker/compositing/node_layout.h"
#include "worker/compositing/shared_images.h"
#include "worker/compositing/strategies.h"
#include "worker/compositing/wire_format.h"

#include "tests/worker/mpi_ranks.h"

using namespace worker;
using farm::PartialImage;

namespace {

using farmtest::rankOf;
using farmtest::sizeOf;

// kind: 0 random rect, 1 empty, 2 off screen, 3 whole frame
PartialImage makePartial(int w, int h, int kind, std::mt19937& rng) {
  std::uniform_int_distribution<int> cx(-w / 4, w + w / 4), cy(-h / 4, h + h / 4);
  std::uniform_real_distribution<float> u(0, 1);
  Rect2i r;
  if (kind == 0) {
    r = {cx(rng), cy(rng), cx(rng), cy(rng)};
    if (r.x0 > r.x1) std::swap(r.x0, r.x1);
    if (r.y0 > r.y1) std::swap(r.y0, r.y1);
  } else if (kind == 2) {
    r = {w + 5, -20, w + 40, h / 2};
  } else if (kind == 3) {
    r = {0, 0, w, h};
  }
  PartialImage img(w, h, r);
  for (auto& px : img.pixels()) {
    const float a = u(rng) < 0.25f ? 0.0f : u(rng);
    px = {a * u(rng), a * u(rng), a * u(rng), a};
  }
  return img;
}

// All partials at rank 0 (rect and pixels), for the serial reference.
std::vector<PartialImage> gatherPartials(const PartialImage& mine) {
  const int P = sizeOf(), me = rankOf();
  std::vector<PartialImage> all;
  const Rect2i r = mine.rect();
  const int header[4] = {r.x0, r.y0, r.x1, r.y1};
  if (me != 0) {
    MPI_Send(header, 4, MPI_INT, 0, 1, MPI_COMM_WORLD);
    MPI_Send(mine.pixels().data(), int(mine.pixels().size() * 4), MPI_FLOAT, 0, 2, MPI_COMM_WORLD);
    return all;
  }
  all.push_back(mine);
  for (int src = 1; src < P; ++src) {
    int h[4];
    MPI_Recv(h, 4, MPI_INT, src, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    PartialImage img(mine.width(), mine.height(), {h[0], h[1], h[2], h[3]});
    MPI_Recv(img.pixels().data(), int(img.pixels().size() * 4), MPI_FLOAT, src, 2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    all.push_back(std::move(img));
  }
  return all;
}

std::vector<int> randomOrder(int P, std::mt19937& rng) {
  std::vector<int> order(static_cast<size_t>(P));
  for (int i = 0; i < P; ++i) order[size_t(i)] = i;
  std::shuffle(order.begin(), order.end(), rng);
  return order;
}

struct Variant {
  std::string strategy;
  int k;
  bool float16;
};

std::vector<Variant> variants() {
  std::vector<Variant> v;
  for (bool f16 : {false, true}) {
    v.push_back({"auto", 4, f16});
    v.push_back({"binary-swap", 4, f16});
    v.push_back({"direct-send", 4, f16});
    for (int k : {2, 3, 4}) v.push_back({"radix-k", k, f16});
  }
  return v;
}

// A random case: this rank's partial, the order (the same on every rank) and,
// at rank 0, the serial reference.
struct Case {
  PartialImage mine;
  std::vector<int> order;
  PartialImage reference;
};

Case makeCase(int w, int h, const std::vector<int>& kinds, unsigned seed) {
  const int me = rankOf();
  std::mt19937 shared(seed);  // same on every rank: the order
  std::mt19937 own(seed * 7919u + unsigned(me));
  Case c;
  c.mine = makePartial(w, h, kinds[size_t(me) % kinds.size()], own);
  c.order = randomOrder(sizeOf(), shared);
  const std::vector<PartialImage> all = gatherPartials(c.mine);
  if (me == 0) c.reference = compositeSerial(all, c.order, w, h);
  return c;
}

void checkAllStrategies(int w, int h, const std::vector<int>& kinds, unsigned seed) {
  const int P = sizeOf(), me = rankOf();
  const Case c = makeCase(w, h, kinds, seed);
  const PartialImage& mine = c.mine;
  const std::vector<int>& order = c.order;
  const PartialImage& reference = c.reference;
  for (const Variant& v : variants()) {
    CompositeOptions opt;
    opt.strategy = farm::compositingByName().at(v.strategy);
    opt.radixK = v.k;
    opt.float16 = v.float16;
    CompositeStats stats;
    const PartialImage out = composite(MPI_COMM_WORLD, mine, order, opt, &stats);
    const std::string what = v.strategy + " k=" + std::to_string(v.k) + (v.float16 ? " float16" : " float32") +
                             " P=" + std::to_string(P) + " " + std::to_string(w) + "x" + std::to_string(h);
    if (me == 0) {
      EXPECT_EQ(out.width(), w);
      EXPECT_EQ(out.rect(), (Rect2i{0, 0, w, h})) << what;
      EXPECT_LE(farm::maxAbsDifference(out, reference), v.float16 ? 1.0f / 255 : 1e-5f) << what;
    } else {
      EXPECT_TRUE(out.pixels().empty()) << what;
    }
    // The execution sends exactly the messages of the plan the cost model counts.
    const CompositePlan plan = planFor(opt.strategy, P, w, h, opt);
    EXPECT_EQ(stats.strategy, plan.name()) << what;
    int pos = 0;
    while (order[size_t(pos)] != me) ++pos;
    uint64_t planned = 0, plannedMaxBytes = 0;
    for (int r = 0; r < plan.rounds(); ++r)
      for (const Transfer& t : plan.round(pos, r).sends) {
        ++planned;
        plannedMaxBytes += maxPieceBytes(t.region, opt.float16 ? PixelEncoding::Float16 : PixelEncoding::Float32);
      }
    if (me != 0 && !plan.finalRegion(pos).empty()) {
      ++planned;
      plannedMaxBytes += maxPieceBytes(plan.finalRegion(pos), opt.float16 ? PixelEncoding::Float16 : PixelEncoding::Float32);
    }
    EXPECT_EQ(stats.messagesSent, planned) << what;
    EXPECT_LE(stats.bytesSent, plannedMaxBytes) << what;
    EXPECT_EQ(stats.rounds, plan.rounds() + 1) << what;
  }
}

// The shared-memory strategy on `space` (made for MPI_COMM_WORLD): a partial
// rendered elsewhere (copied in) and one that borrows the shared memory, and
// "auto", which must take it. Exact against the serial reference.
void checkSharedMemory(SharedImages& space, int w, int h, const std::vector<int>& kinds, unsigned seed) {
  const int P = sizeOf(), me = rankOf();
  const Case c = makeCase(w, h, kinds, seed);
  const PartialImage& mine = c.mine;
  const std::vector<int>& order = c.order;
  const PartialImage& reference = c.reference;
  // Memory handed out by the space stays valid until it grows: take it after
  // the space has room for this frame.
  PartialImage inPlace(w, h, mine.rect(), space.partialMemory(w, h));
  std::copy(mine.pixels().begin(), mine.pixels().end(), inPlace.pixels().begin());
  EXPECT_EQ(inPlace.borrowsPixels(), !mine.rect().empty());
  for (const char* strategy : {"shared-memory", "auto"})
    for (const PartialImage* local : {&mine, static_cast<const PartialImage*>(&inPlace)}) {
      CompositeOptions opt;
      opt.strategy = farm::compositingByName().at(strategy);
      opt.shared = &space;
      opt.float16 = true;  // no wire: ignored
      CompositeStats stats;
      PartialImage out;
      compositeInto(MPI_COMM_WORLD, *local, order, opt, out, &stats);
      const std::string what = std::string(strategy) + (local == &mine ? " copied in" : " in place") + " P=" +
                               std::to_string(P) + " " + std::to_string(w) + "x" + std::to_string(h);
      EXPECT_EQ(stats.strategy, "shared-memory") << what;
      EXPECT_EQ(stats.bytesSent, 0u) << what;
      EXPECT_EQ(stats.messagesSent, 0u) << what;
      if (me == 0) {
        EXPECT_EQ(out.rect(), (Rect2i{0, 0, w, h})) << what;
        EXPECT_EQ(farm::maxAbsDifference(out, reference), 0.0f) << what;
      } else {
        EXPECT_TRUE(out.pixels().empty()) << what;
      }
    }
}

}  // namespace

TEST(Compositing, RandomRectsAllStrategies) {
  for (unsigned seed = 1; seed <= 4; ++seed) checkAllStrategies(61, 37, {0, 0, 0}, seed);
}

TEST(Compositing, EmptyAndOffScreenRanks) {
  checkAllStrategies(48, 48, {3, 1, 2, 0}, 21);
  checkAllStrategies(33, 20, {1, 2, 1, 2}, 22);  // nothing on screen at all (rank 0 too)
}

TEST(Compositing, LargerFrame) { checkAllStrategies(320, 200, {3, 0}, 31); }

TEST(Compositing, SharedMemoryEqualsSerialExactly) {
  SharedImages space(MPI_COMM_WORLD);
  EXPECT_EQ(space.usable(), !NodeLayout(MPI_COMM_WORLD).spansNodes());  // usable on one node only
  if (!space.usable()) return;
  for (unsigned seed = 1; seed <= 3; ++seed) checkSharedMemory(space, 61, 37, {0, 0, 0}, seed);
  checkSharedMemory(space, 48, 48, {3, 1, 2, 0}, 21);
  checkSharedMemory(space, 33, 20, {1, 2, 1, 2}, 22);  // nothing on screen at all
  // The space grows for a larger frame (a new window), and a smaller one reuses it.
  checkSharedMemory(space, 320, 200, {3, 0}, 31);
  checkSharedMemory(space, 7, 3, {3, 0, 1}, 32);  // fewer rows than some ranks' tiles need
  checkSharedMemory(space, 1, 1, {3}, 33);
}

TEST(Compositing, SharedMemoryNeedsItsSpace) {
  std::vector<int> order(static_cast<size_t>(sizeOf()));
  for (int i = 0; i < sizeOf(); ++i) order[size_t(i)] = i;
  CompositeOptions opt;
  opt.strategy = farm::Compositing::SharedMemory;
  EXPECT_THROW(composite(MPI_COMM_WORLD, PartialImage::full(4, 4), order, opt), std::invalid_argument);
  // A space made for another communicator is refused, not used.
  MPI_Comm half;
  MPI_Comm_split(MPI_COMM_WORLD, rankOf() % 2, rankOf(), &half);
  if (!NodeLayout(half).spansNodes()) {
    SharedImages space(half);
    opt.shared = &space;
    if (sizeOf() > 1) {
      EXPECT_THROW(composite(MPI_COMM_WORLD, PartialImage::full(4, 4), order, opt), std::invalid_argument);
    }
    // On its own communicator it composites.
    std::vector<int> halfOrder(static_cast<size_t>(sizeOf(half)));
    for (int i = 0; i < sizeOf(half); ++i) halfOrder[size_t(i)] = sizeOf(half) - 1 - i;
    CompositeStats stats;
    const PartialImage out = composite(half, PartialImage::full(4, 4), halfOrder, opt, &stats);
    EXPECT_EQ(stats.strategy, "shared-memory");
    EXPECT_EQ(out.pixels().empty(), rankOf(half) != 0);
  }
  MPI_Comm_free(&half);
  // "auto" without a space keeps to the message strategies.
  EXPECT_NE(chooseCompositeStrategy(sizeOf(), 64, 64, CompositeOptions{}), "shared-memory");
}

TEST(Compositing, SharedMemoryWithoutRoomSendsMessagesInstead) {
  // What a full /dev/shm looks like to SharedImages: no free bytes.
  setenv("OMPI_MCA_osc_sm_backing_directory", "/nonexistent/volfarm", 1);
  SharedImages space(MPI_COMM_WORLD);
  std::mt19937 own(7u + unsigned(rankOf()));
  const PartialImage mine = makePartial(40, 30, 3, own);
  std::vector<int> order(static_cast<size_t>(sizeOf()));
  for (int i = 0; i < sizeOf(); ++i) order[size_t(i)] = sizeOf() - 1 - i;
  const std::vector<PartialImage> all = gatherPartials(mine);
  EXPECT_EQ(space.partialMemory(40, 30).capacity, 0u);
  EXPECT_FALSE(space.usable());
  CompositeOptions opt;
  opt.shared = &space;
  CompositeStats stats;
  const PartialImage out = composite(MPI_COMM_WORLD, mine, order, opt, &stats);
  EXPECT_NE(stats.strategy, "shared-memory");
  if (rankOf() == 0) {
    EXPECT_LE(farm::maxAbsDifference(out, compositeSerial(all, order, 40, 30)), 1e-5f);
  }
  opt.strategy = farm::Compositing::SharedMemory;
  EXPECT_THROW(composite(MPI_COMM_WORLD, mine, order, opt), std::invalid_argument);
  unsetenv("OMPI_MCA_osc_sm_backing_directory");
}

// An order in which every node's ranks are consecutive (a layer of depth):
// the nodes in a random order, each node's ranks in a random order.
std::vector<int> orderByNodes(const NodeLayout& layout, std::mt19937& rng) {
  std::vector<int> nodes(size_t(layout.nodes())), order;
  for (int n = 0; n < layout.nodes(); ++n) nodes[size_t(n)] = n;
  std::shuffle(nodes.begin(), nodes.end(), rng);
  for (int n : nodes) {
    std::vector<int> ranks = layout.ranksOn(n);
    std::shuffle(ranks.begin(), ranks.end(), rng);
    order.insert(order.end(), ranks.begin(), ranks.end());
  }
  return order;
}

// Across nodes "auto" composites in two levels: each node's ranks through
// their shared memory, then the nodes by messages; the frame is the serial
// "over" of all partials. On one node (no cluster) the layout adds nothing.
TEST(Compositing, AcrossNodesInTwoLevels) {
  const NodeLayout layout(MPI_COMM_WORLD);
  const int P = sizeOf(), me = rankOf();
  bool nodeOfSeveral = false;
  for (int n = 0; n < layout.nodes(); ++n) nodeOfSeveral = nodeOfSeveral || layout.ranksOn(n).size() > 1;
  const bool twoLevels = layout.spansNodes() && nodeOfSeveral;
  EXPECT_EQ(layout.nodeOf(0), 0);
  EXPECT_EQ(layout.ranksOn(layout.myNode()).front() == me, layout.isLeader());
  for (unsigned seed = 1; seed <= 3; ++seed) {
    std::mt19937 shared(seed), own(seed * 31u + unsigned(me));
    const int w = 61 + int(seed) * 40, h = 37 + int(seed) * 20;
    const PartialImage mine = makePartial(w, h, seed == 3 ? 3 : 0, own);
    const std::vector<PartialImage> all = gatherPartials(mine);
    const std::vector<int> order = orderByNodes(layout, shared);
    for (bool f16 : {false, true}) {
      CompositeOptions opt;
      opt.nodes = &layout;
      opt.float16 = f16;
      CompositeStats stats;
      const PartialImage out = composite(MPI_COMM_WORLD, mine, order, opt, &stats);
      const std::string what = "seed " + std::to_string(seed) + (f16 ? " float16" : " float32") + " P=" +
                               std::to_string(P) + " on " + std::to_string(layout.nodes()) + " nodes";
      EXPECT_EQ(stats.strategy == "two-level", twoLevels) << what << ": " << stats.strategy;
      if (twoLevels) {
        EXPECT_EQ(stats.withinNode, layout.ranksOn(layout.myNode()).size() > 1 ? "shared-memory" : "") << what;
        EXPECT_EQ(stats.betweenNodes, chooseCompositeStrategy(layout.nodes(), w, h, CompositeOptions{})) << what;
        if (!layout.isLeader()) {
          EXPECT_EQ(stats.bytesSent, 0u) << what << ": ranks of a node send nothing";
        }
      }
      if (me == 0) {
        EXPECT_EQ(out.rect(), (Rect2i{0, 0, w, h})) << what;
        EXPECT_LE(farm::maxAbsDifference(out, compositeSerial(all, order, w, h)), f16 ? 1.0f / 255 : 1e-5f) << what;
      } else {
        EXPECT_TRUE(out.pixels().empty()) << what;
      }
    }
  }
  if (!twoLevels) return;
  // A node whose ranks are not one layer (another node's rank between them):
  // all ranks at once by messages, still the serial "over".
  std::mt19937 rng(5);
  const PartialImage mine = makePartial(50, 40, 0, rng);
  const std::vector<PartialImage> all = gatherPartials(mine);
  const int big = layout.ranksOn(0).size() > 1 ? 0 : 1;  // a node of several ranks
  const int other = layout.ranksOn(big == 0 ? 1 : 0).front();
  std::vector<int> order = {layout.ranksOn(big)[0], other, layout.ranksOn(big)[1]};
  for (int r = 0; r < P; ++r)
    if (std::find(order.begin(), order.end(), r) == order.end()) order.push_back(r);
  CompositeOptions opt;
  opt.nodes = &layout;
  CompositeStats stats;
  const PartialImage out = composite(MPI_COMM_WORLD, mine, order, opt, &stats);
  EXPECT_FALSE(nodesAreLayersOf(order, layout));
  EXPECT_EQ(stats.strategy, chooseCompositeStrategy(P, 50, 40, CompositeOptions{}));
  if (me == 0) {
    EXPECT_LE(farm::maxAbsDifference(out, compositeSerial(all, order, 50, 40)), 1e-5f);
  }
}

// Each node checks its own /dev/shm: where one lacks the room, its ranks
// composite by messages and the other nodes still share memory.
TEST(Compositing, ANodeWithoutRoomInDevShmSendsMessagesWithin) {
  const NodeLayout layout(MPI_COMM_WORLD);
  if (!layout.spansNodes()) return;  // one node: SharedMemoryWithoutRoomSendsMessagesInstead
  const int last = layout.nodes() - 1;
  if (layout.myNode() == last) setenv("OMPI_MCA_osc_sm_backing_directory", "/nonexistent/volfarm", 1);
  const NodeLayout fresh(MPI_COMM_WORLD);  // its shared memory not yet reserved
  std::mt19937 shared(11), own(17u + unsigned(rankOf()));
  const PartialImage mine = makePartial(48, 32, 3, own);
  const std::vector<PartialImage> all = gatherPartials(mine);
  const std::vector<int> order = orderByNodes(fresh, shared);
  CompositeOptions opt;
  opt.nodes = &fresh;
  CompositeStats stats;
  const PartialImage out = composite(MPI_COMM_WORLD, mine, order, opt, &stats);
  if (fresh.ranksOn(fresh.myNode()).size() > 1) {
    EXPECT_EQ(stats.withinNode == "shared-memory", fresh.myNode() != last) << "node " << fresh.myNode();
  }
  if (rankOf() == 0) {
    EXPECT_LE(farm::maxAbsDifference(out, compositeSerial(all, order, 48, 32)), 1e-5f);
  }
  unsetenv("OMPI_MCA_osc_sm_backing_directory");
}

TEST(Compositing, EmptyPartialsCostOnlyHeaders) {
  const int w = 64, h = 64;
  CompositeOptions opt;
  opt.strategy = farm::Compositing::DirectSend;
  CompositeStats stats;
  std::vector<int> order(static_cast<size_t>(sizeOf()));
  for (int i = 0; i < sizeOf(); ++i) order[size_t(i)] = sizeOf() - 1 - i;
  composite(MPI_COMM_WORLD, PartialImage(w, h, {}), order, opt, &stats);
  EXPECT_EQ(stats.bytesSent, stats.messagesSent * kPieceHeaderBytes);
}

TEST(Compositing, BadInputThrowsOnEveryRank) {
  CompositeOptions opt;
  opt.strategy = farm::Compositing::RadixK;
  std::vector<int> bad(size_t(sizeOf()), 0);
  if (sizeOf() > 1) {
    EXPECT_THROW(composite(MPI_COMM_WORLD, PartialImage::full(4, 4), bad, opt), std::invalid_argument);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

TEST(Compositing, SubCommunicatorRootIsItsRankZero) {
  // Split the world in two halves; each composites on its own communicator.
  MPI_Comm half;
  MPI_Comm_split(MPI_COMM_WORLD, rankOf() % 2, rankOf(), &half);
  std::mt19937 own(99u + unsigned(rankOf()));
  const PartialImage mine = makePartial(40, 30, 3, own);
  std::vector<int> order(static_cast<size_t>(sizeOf(half)));
  for (int i = 0; i < sizeOf(half); ++i) order[size_t(i)] = i;
  CompositeOptions opt;
  opt.strategy = farm::Compositing::BinarySwap;
  const PartialImage out = composite(half, mine, order, opt);
  EXPECT_EQ(out.pixels().empty(), rankOf(half) != 0);
  MPI_Comm_free(&half);
}
