// Compositing schedules without MPI: symmetry, tiling, and a serial
// simulation of every plan that must reproduce the serial "over".
#include "worker/compositing/composite_plan.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "worker/compositing/compositor.h"
#include "worker/compositing/cost_model.h"
#include "worker/compositing/strategies.h"
#include "worker/compositing/wire_format.h"

using namespace worker;
using farm::PartialImage;

namespace {

std::vector<CompositePlan> plansFor(int p, int w, int h) {
  std::vector<CompositePlan> plans = {binarySwapPlan(p, w, h), directSendPlan(p, w, h)};
  for (int k : {2, 3, 4, 8}) plans.push_back(radixKPlan(p, w, h, k));
  return plans;
}

PartialImage randomPartial(int w, int h, std::mt19937& rng) {
  std::uniform_int_distribution<int> coord(-w / 2, w + w / 2);
  std::uniform_real_distribution<float> u(0, 1);
  Rect2i r{coord(rng), coord(rng), coord(rng), coord(rng)};
  if (r.x0 > r.x1) std::swap(r.x0, r.x1);
  if (r.y0 > r.y1) std::swap(r.y0, r.y1);
  PartialImage img(w, h, r);
  for (auto& px : img.pixels()) {
    const float a = u(rng) < 0.2f ? 0.0f : u(rng);
    px = {a * u(rng), a * u(rng), a * u(rng), a};
  }
  return img;
}

// Runs the plan for all positions in one process, through the wire format.
PartialImage simulate(const CompositePlan& plan, const std::vector<PartialImage>& partials,
                      const std::vector<int>& order, bool float16) {
  const int P = plan.ranks(), w = plan.width(), h = plan.height();
  const PixelEncoding enc = float16 ? PixelEncoding::Float16 : PixelEncoding::Float32;
  std::vector<PartialImage> held;
  for (int pos = 0; pos < P; ++pos) held.push_back(partials[size_t(order[size_t(pos)])]);
  for (int r = 0; r < plan.rounds(); ++r) {
    std::map<std::pair<int, int>, std::vector<uint8_t>> wire;  // (from, to) -> message
    for (int pos = 0; pos < P; ++pos)
      for (const Transfer& t : plan.round(pos, r).sends) packPiece(held[size_t(pos)], t.region, enc, wire[{pos, t.peer}]);
    std::vector<PartialImage> next;
    for (int pos = 0; pos < P; ++pos) {
      const PlanRound round = plan.round(pos, r);
      std::vector<std::pair<int, PartialImage>> pieces = {{pos, held[size_t(pos)].cropped(round.keep)}};
      for (const Transfer& t : round.receives) {
        const auto& m = wire.at({t.peer, pos});
        pieces.push_back({t.peer, unpackPiece(m.data(), m.size(), w, h, round.keep)});
      }
      std::sort(pieces.begin(), pieces.end(), [](auto& a, auto& b) { return a.first < b.first; });
      PartialImage acc(w, h, round.keep);
      for (auto& [_, piece] : pieces) acc.compositeOver(piece);
      next.push_back(acc.cropped(round.keep));
    }
    held = std::move(next);
  }
  PartialImage out = PartialImage::full(w, h);
  for (int pos = 0; pos < P; ++pos) {
    const Rect2i f = plan.finalRegion(pos);
    for (int y = f.y0; y < f.y1; ++y)
      for (int x = f.x0; x < f.x1; ++x) out.at(x, y) = held[size_t(pos)].get(x, y);
  }
  return out;
}

}  // namespace

TEST(CompositePlan, RadixFactors) {
  EXPECT_EQ(radixFactors(1, 4), std::vector<int>{});
  EXPECT_EQ(radixFactors(4096, 4), std::vector<int>(6, 4));
  EXPECT_EQ(radixFactors(4096, 8), std::vector<int>(4, 8));
  EXPECT_EQ(radixFactors(12, 4), (std::vector<int>{4, 3}));
  EXPECT_EQ(radixFactors(7, 4), std::vector<int>{7});
  EXPECT_EQ(radixFactors(18, 3), (std::vector<int>{3, 3, 2}));
}

TEST(CompositePlan, SendsMatchReceivesAndFinalRegionsTileTheFrame) {
  const int w = 37, h = 23;
  for (int p = 1; p <= 40; ++p)
    for (const CompositePlan& plan : plansFor(p, w, h)) {
      for (int r = 0; r < plan.rounds(); ++r)
        for (int pos = 0; pos < p; ++pos)
          for (const Transfer& s : plan.round(pos, r).sends) {
            int matches = 0;
            for (const Transfer& t : plan.round(s.peer, r).receives) matches += t.peer == pos && t.region == s.region;
            EXPECT_EQ(matches, 1) << plan.name() << " P=" << p << " round " << r;
          }
      std::vector<int> cover(size_t(w * h), 0);
      for (int pos = 0; pos < p; ++pos) {
        const Rect2i f = plan.finalRegion(pos);
        for (int y = f.y0; y < f.y1; ++y)
          for (int x = f.x0; x < f.x1; ++x) ++cover[size_t(y * w + x)];
      }
      for (int c : cover) ASSERT_EQ(c, 1) << plan.name() << " P=" << p;
    }
}

TEST(CompositePlan, SimulatedPlansEqualSerialOver) {
  std::mt19937 rng(11);
  const int w = 29, h = 17;
  for (int p : {1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 16, 17, 24, 31, 33}) {
    std::vector<PartialImage> partials;
    for (int i = 0; i < p; ++i) partials.push_back(randomPartial(w, h, rng));
    std::vector<int> order(static_cast<size_t>(p));
    for (int i = 0; i < p; ++i) order[size_t(i)] = i;
    std::shuffle(order.begin(), order.end(), rng);
    const PartialImage reference = compositeSerial(partials, order, w, h);
    for (const CompositePlan& plan : plansFor(p, w, h)) {
      EXPECT_LE(farm::maxAbsDifference(simulate(plan, partials, order, false), reference), 1e-5f)
          << plan.name() << " P=" << p;
      EXPECT_LE(farm::maxAbsDifference(simulate(plan, partials, order, true), reference), 1.0f / 255)
          << plan.name() << " float16 P=" << p;
    }
  }
}

TEST(CostModel, CountsOfKnownSchedules) {
  const int w = 1024, h = 1024;
  const uint64_t px = 16, hdr = kPieceHeaderBytes;
  const StrategyCost bs4 = costOf(binarySwapPlan(4, w, h), false);
  EXPECT_EQ(bs4.rounds, 3);
  EXPECT_EQ(bs4.maxMessagesPerRank, 3u);  // two swaps and the gather
  EXPECT_EQ(bs4.maxBytesPerRank, (512 * 1024 + 512 * 512 + 512 * 512) * px + 3 * hdr);
  const StrategyCost bs3 = costOf(binarySwapPlan(3, w, h), false);
  EXPECT_EQ(bs3.rounds, 3);  // fold-in, one swap, gather
  // The folded rank sends its whole image; a survivor half an image twice.
  EXPECT_EQ(bs3.maxBytesPerRank, uint64_t(w) * h * px + 2 * hdr);
  const StrategyCost ds = costOf(directSendPlan(4096, w, h), false);
  EXPECT_EQ(ds.rounds, 2);
  EXPECT_EQ(ds.maxMessagesPerRank, 4096u);
  EXPECT_EQ(ds.rootMessagesReceived, 4095u);
  const StrategyCost rk = costOf(radixKPlan(4096, w, h, 4), false);
  EXPECT_EQ(rk.rounds, 7);
  EXPECT_EQ(rk.maxMessagesPerRank, 6u * 3 + 1);
  const StrategyCost half = costOf(radixKPlan(4096, w, h, 4), true);
  EXPECT_LT(half.maxBytesPerRank, rk.maxBytesPerRank * 0.51);
}

TEST(CostModel, AutoPicksByRankCountAndSize) {
  CompositeOptions o;
  // P = 3: one round of three (radix-k factors {3} is direct send), not a fold-in.
  EXPECT_NE(chooseCompositeStrategy(3, 1024, 1024, o), "binary-swap");
  EXPECT_EQ(planFor(farm::Compositing::Auto, 3, 1024, 1024, o).factors(), std::vector<int>{3});
  EXPECT_NE(chooseCompositeStrategy(4096, 1024, 1024, o), "direct-send");
  for (int p = 1; p <= 64; ++p) EXPECT_NE(cheapestMessageStrategy(p, 640, 480, o).plan, nullptr);
}
