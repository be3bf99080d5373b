// The scene of the compositing benchmarks: each rank's synthetic partial
// image and the ranks' visibility order, the same for bench_compositing and
// for the IceT peer (bench/peer/bench_icet_compositing.cpp), so that both
// composite the same pixels in the same order.
#pragma once

#include <algorithm>
#include <random>
#include <vector>

#include "farm/image/image.h"
#include "worker/compositing/node_layout.h"

namespace bench {

// What a slab decomposition seen from the front gives: P overlapping column
// bands (each ~1/P of the width plus 20% overlap, 90% of the height), dense;
// or (fullFrame) every partial covering the whole frame, the worst case.
// Each rank has a hue of its own, so that "over" in another order gives
// another frame (with one hue for all, premultiplied "over" commutes).
inline farm::PartialImage syntheticPartial(int w, int h, int rank, int ranks, bool fullFrame) {
  const int x0 = fullFrame ? 0 : int(0.8 * w * rank / ranks), x1 = fullFrame ? w : int(0.8 * w * (rank + 1) / ranks + 0.2 * w);
  const int y0 = fullFrame ? 0 : h / 20, y1 = fullFrame ? h : h - h / 20;
  farm::PartialImage img(w, h, {x0, y0, x1, y1});
  std::mt19937 rng(unsigned(rank) + 1);
  std::uniform_real_distribution<float> u(0.05f, 0.6f);
  const float hue[3] = {0.5f, 0.7f, 0.9f};
  const float r = hue[rank % 3], g = hue[(rank + 1) % 3], b = hue[(rank + 2) % 3] * (rank % 2 ? 0.4f : 1.0f);
  for (auto& p : img.pixels()) {
    const float a = u(rng);
    p = {a * r, a * g, a * b, a};
  }
  return img;
}

// A visibility order that is not rank order and, across nodes, keeps each
// node's ranks together (what FrameRenderer's split gives). `ranksOn` holds
// each node's ranks, ascending (NodeLayout's); one node: rank order shuffled.
inline std::vector<int> benchOrder(const std::vector<std::vector<int>>& ranksOn) {
  std::mt19937 shuffle(5);
  std::vector<int> order;
  if (ranksOn.size() <= 1) {
    if (!ranksOn.empty()) order = ranksOn.front();
    std::shuffle(order.begin(), order.end(), shuffle);
    return order;
  }
  std::vector<int> nodes;
  for (int n = 0; n < int(ranksOn.size()); ++n) nodes.push_back(n);
  std::shuffle(nodes.begin(), nodes.end(), shuffle);
  for (int n : nodes) {
    std::vector<int> r = ranksOn[size_t(n)];
    std::shuffle(r.begin(), r.end(), shuffle);
    order.insert(order.end(), r.begin(), r.end());
  }
  return order;
}

inline std::vector<std::vector<int>> ranksOnNodes(const worker::NodeLayout& layout) {
  std::vector<std::vector<int>> ranksOn;
  for (int n = 0; n < layout.nodes(); ++n) ranksOn.push_back(layout.ranksOn(n));
  return ranksOn;
}

inline std::vector<int> benchOrder(const worker::NodeLayout& layout, int ranks) {
  if (!layout.spansNodes()) {
    std::vector<int> all;
    for (int i = 0; i < ranks; ++i) all.push_back(i);
    return benchOrder(std::vector<std::vector<int>>{all});
  }
  return benchOrder(ranksOnNodes(layout));
}

}  // namespace bench
