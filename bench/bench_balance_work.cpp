// How evenly each way of splitting a volume among P ranks shares the work of
// the frames of an orbit, counted in samples (RenderStats::samples of each
// box's renderPartial): counts, not times, so the table is the same on a busy
// machine as on an idle one. For each frame and policy:
//
//   busiest = the samples of the busiest rank / (the samples of the whole
//             volume rendered alone / P)
//
// 1.00 is a perfect split; above it a rank renders more than its share,
// because the split is uneven ("imbalance", busiest / mean rank) or because
// boxes render what boxes in front of them hide ("waste", all ranks' samples
// / the whole volume's: early ray termination does not cross boxes).
//
// Policies: the fixed split by brick weights (balance="static"); ViewBalancer
// splits per view without learning and learning from each frame's samples
// (balance="view", which learns from times); over-decomposition, B fixed
// boxes shared out among the ranks by a checkerboard or, per frame, by
// longest-processing-time on the last frame's samples.
//
//   build/.../bench/bench_balance_work [--ranks 2] [--dataset taylor-green] [--size 480x270]
#include <CLI/CLI.hpp>
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "bench/bench_scenes.h"
#include "farm/animation/keyframe_path.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "worker/decomposition/view_balancer.h"

using namespace worker;

namespace {

struct Tally {
  std::string name;
  double busiest = 0, worst = 0, waste = 0, imbalance = 0;
  int frames = 0;
  void add(const std::vector<double>& perRank, double whole) {
    const double sum = std::accumulate(perRank.begin(), perRank.end(), 0.0);
    const double top = *std::max_element(perRank.begin(), perRank.end());
    const double b = top / (whole / double(perRank.size()));
    busiest += b;
    worst = std::max(worst, b);
    waste += sum / whole;
    imbalance += top / (sum / double(perRank.size()));
    ++frames;
  }
};

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);  // the worker library is an MPI library; this program sends nothing
  CLI::App app{"work balance of the data-parallel splits, in samples"};
  int ranks = 2, frames = 50, resolution = 128, every = 1;
  std::string dataset = "taylor-green", sizeText = "480x270";
  app.add_option("--ranks", ranks, "ranks of the render group")->capture_default_str();
  app.add_option("--dataset", dataset, "built-in dataset")->capture_default_str();
  app.add_option("--size", sizeText, "frame size WxH")->capture_default_str();
  app.add_option("--frames", frames, "frames of the orbit")->capture_default_str();
  app.add_option("--every", every, "evaluate every n-th frame (learning still sees only those)")->capture_default_str();
  app.add_option("--resolution", resolution, "voxels per axis")->capture_default_str();
  if (const auto rc = bench::parseOrFinalize(app, argc, argv)) return *rc;
  const std::vector<bench::FrameSize> sizes = bench::parseSizes(sizeText);
  if (sizes.empty() || ranks < 2) {
    std::fprintf(stderr, "bench_balance_work: --size WxH and --ranks >= 2\n");
    MPI_Finalize();
    return 2;
  }
  const int w = sizes.front().w, h = sizes.front().h;
  const farm::JobSpec job = farm::parseJobString(bench::orbitJobXml("balance-work", dataset, w, h, frames, resolution), "bench.xml", ".");
  const auto source = farm::makeVolumeSource(job.dataset);
  const farm::VolumeInfo& info = source->info();
  const auto volume = source->loadAll(0);
  const std::vector<float> weights = source->brickWeights();
  const Decomposition fixed = Decomposition::build(info.brickGrid(), weights, ranks);
  const farm::RenderSettings settings = farm::RenderSettings::fromJob(job);
  const auto ranges = std::make_shared<const BrickRanges>(brickRangesOf(*volume));

  ViewBalancer modelOnly(info, weights, fixed, ranks), learning(info, weights, fixed, ranks);
  modelOnly.setBrickRanges(ranges);
  learning.setBrickRanges(ranges);
  std::vector<Tally> tallies = {{"static"}, {"view, model only"}, {"view, learning"}};
  const std::vector<int> overBoxes = {2 * ranks, 4 * ranks};
  std::vector<Decomposition> over;
  std::vector<std::vector<double>> lastSamples;
  for (int b : overBoxes) {
    over.push_back(Decomposition::build(info.brickGrid(), weights, b));
    lastSamples.emplace_back(size_t(b), 1.0);
    tallies.push_back({"over " + std::to_string(b) + ", checkerboard"});
    tallies.push_back({"over " + std::to_string(b) + ", LPT"});
  }

  auto samplesOf = [&](const farm::Camera& cam, const farm::TransferTable& tf, const farm::Bounds3i& box) {
    farm::RenderStats st;
    farm::renderPartial({volume.get()}, cam, tf, settings, box, st);
    return double(st.samples);
  };
  auto perRank = [&](const Decomposition& d, const farm::Camera& cam, const farm::TransferTable& tf) {
    std::vector<double> s(static_cast<size_t>(ranks));
    for (int r = 0; r < ranks; ++r) s[size_t(r)] = samplesOf(cam, tf, d.box(r));
    return s;
  };

  std::printf("bench_balance_work: %s %d^3, %dx%d, P = %d, %d frames of the orbit (every %d)\n", dataset.c_str(),
              resolution, w, h, ranks, frames, every);
  std::printf("per frame: busiest rank's samples / (whole volume's samples / P)\n%5s %7s", "frame", "azimuth");
  for (const Tally& t : tallies) std::printf(" %22s", t.name.c_str());
  std::printf("\n");
  const std::vector<farm::FrameParams> path = farm::interpolateFrames(job);
  for (size_t f = 0; f < path.size(); f += size_t(std::max(every, 1))) {
    const farm::FrameParams& p = path[f];
    const farm::TransferTable tf = farm::makeTransferTable(job, p.ranges);
    const farm::Camera cam = farm::makeCamera(p.view, info, w, h);
    const double whole = samplesOf(cam, tf, {{0, 0, 0}, info.brickGrid()});
    std::vector<std::vector<double>> row;
    row.push_back(perRank(fixed, cam, tf));
    row.push_back(perRank(modelOnly.plan(cam, tf), cam, tf));
    row.push_back(perRank(learning.plan(cam, tf), cam, tf));
    learning.learn(row.back());
    for (size_t o = 0; o < over.size(); ++o) {
      const int b = overBoxes[o];
      std::vector<double> boxes(static_cast<size_t>(b));
      for (int i = 0; i < b; ++i) boxes[size_t(i)] = samplesOf(cam, tf, over[o].box(i));
      // Checkerboard: leaf i to rank popcount(i) mod P (neighbours in the tree differ).
      std::vector<double> checker(static_cast<size_t>(ranks), 0.0);
      for (int i = 0; i < b; ++i) checker[size_t(__builtin_popcount(unsigned(i)) % ranks)] += boxes[size_t(i)];
      // LPT: largest last-frame boxes first, each to the least loaded rank.
      std::vector<int> byCost(static_cast<size_t>(b));
      std::iota(byCost.begin(), byCost.end(), 0);
      const std::vector<double>& est = lastSamples[o];
      std::stable_sort(byCost.begin(), byCost.end(), [&](int x, int y) { return est[size_t(x)] > est[size_t(y)]; });
      std::vector<double> planned(static_cast<size_t>(ranks), 0.0), actual(static_cast<size_t>(ranks), 0.0);
      for (int i : byCost) {
        const size_t r = size_t(std::min_element(planned.begin(), planned.end()) - planned.begin());
        planned[r] += est[size_t(i)];
        actual[r] += boxes[size_t(i)];
      }
      lastSamples[o] = boxes;
      row.push_back(checker);
      row.push_back(actual);
    }
    std::printf("%5zu %7.1f", f, p.view.azimuth);
    for (size_t i = 0; i < row.size(); ++i) {
      const double top = *std::max_element(row[i].begin(), row[i].end());
      std::printf(" %22.2f", top / (whole / ranks));
      tallies[i].add(row[i], whole);
    }
    std::printf("\n");
  }
  std::printf("\n%-26s %8s %8s %8s %10s\n", "policy", "busiest", "worst", "waste", "imbalance");
  for (const Tally& t : tallies)
    std::printf("%-26s %8.3f %8.3f %8.3f %10.3f\n", t.name.c_str(), t.busiest / t.frames, t.worst, t.waste / t.frames,
                t.imbalance / t.frames);
  std::printf("(means over frames; busiest ~ waste x imbalance)\n");
  MPI_Finalize();
  return 0;
}
