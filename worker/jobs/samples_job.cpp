#include "worker/jobs/samples_job.h"

#include "worker/groups/job_groups.h"
#include "worker/groups/render_groups.h"

#include <mpi.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "farm/image/image_io.h"
#include "farm/job/output_check.h"
#include "farm/render/frame_setup.h"
#include "farm/samples/depth_layers.h"
#include "farm/samples/manifest.h"
#include "farm/samples/map_coding.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/transfer/transfer_function.h"
#include "farm/samples/strip_packing.h"

namespace worker {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string inDir(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

// World rank 0's string on every rank.
std::string broadcastString(std::string s, MPI_Comm comm) {
  int n = int(s.size());
  MPI_Bcast(&n, 1, MPI_INT, 0, comm);
  s.resize(size_t(n));
  MPI_Bcast(s.data(), n, MPI_CHAR, 0, comm);
  return s;
}

// The staging folder beside `out`, or "" with `error` set when `out` is refused
// (farm::checkOutput, again: the folder may have changed since prepareJob).
std::string prepareStaging(const farm::JobSpec& job, const fs::path& out, std::string& error) {
  try {
    farm::checkOutput(job, out.string());
  } catch (const std::runtime_error& e) {
    error = e.what();
    return "";
  }
  std::error_code ec;
  const fs::path parent = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  fs::create_directories(parent, ec);
  if (ec) {
    error = "cannot create " + parent.string() + ": " + ec.message();
    return "";
  }
  const fs::path staging = parent / ("." + out.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(staging, ec);
  if (!fs::create_directory(staging, ec) || ec) {
    error = "cannot create the staging folder " + staging.string() + ": " + ec.message();
    return "";
  }
  return staging.string();
}

// The staging folder becomes the output folder (an empty one is replaced).
void publish(const fs::path& staging, const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec)) fs::remove(out, ec);  // only ever an empty folder here
  fs::rename(staging, out, ec);
  if (ec) throw std::runtime_error("cannot rename " + staging.string() + " to " + out.string() + ": " + ec.message());
}

// Removes the staging folder unless the job published it (world rank 0 only).
struct StagingGuard {
  std::string path;
  bool published = false;
  ~StagingGuard() {
    std::error_code ec;
    if (!published && !path.empty()) fs::remove_all(path, ec);
  }
};

// Views done, for the progress of world rank 0: other group roots send their
// counts without blocking; rank 0 takes what has arrived after each of its
// own tasks, and the rest at the end.
class ViewsDone {
 public:
  ViewsDone(const RenderGroups& groups, int total, const farm::ProgressCallback& progress) : groups_(groups) {
    if (groups.worldRank() == 0) meter_ = std::make_unique<farm::ProgressMeter>("sample views", total, progress);
  }
  void add(int views) {
    if (meter_) {
      meter_->advance(views);
      drain(false);
      return;
    }
    counts_.push_back(views);
    MPI_Isend(&counts_.back(), 1, MPI_INT, 0, kTag, groups_.world(), &requests_.emplace_back());
  }
  // Collective end: rank 0 receives the counts of `tasksByOthers` tasks.
  void finish(int tasksByOthers) {
    for (MPI_Request& r : requests_) MPI_Wait(&r, MPI_STATUS_IGNORE);
    if (!meter_) return;
    while (received_ < tasksByOthers) drain(true);
  }

 private:
  static constexpr int kTag = 0x7720;
  void drain(bool block) {
    for (;;) {
      int flag = 0;
      MPI_Status st;
      if (block) MPI_Probe(MPI_ANY_SOURCE, kTag, groups_.world(), &st), flag = 1;
      else MPI_Iprobe(MPI_ANY_SOURCE, kTag, groups_.world(), &flag, &st);
      if (!flag) return;
      int views = 0;
      MPI_Recv(&views, 1, MPI_INT, st.MPI_SOURCE, kTag, groups_.world(), MPI_STATUS_IGNORE);
      ++received_;
      meter_->advance(views);
      if (block) return;
    }
  }
  const RenderGroups& groups_;
  std::unique_ptr<farm::ProgressMeter> meter_;
  std::deque<int> counts_;  // a deque: Isend buffers must not move
  std::deque<MPI_Request> requests_;
  int received_ = 0;
};

farm::OrbitView viewOf(const farm::SampleRing& ring, int v) { return {ring.azimuths[size_t(v)], ring.zenith, 1.0f}; }

constexpr int kPilotViews = 4;  // the accuracy pilot's views with a target, spread over rings and time steps

// Every group root's (task, accuracy) pairs on world rank 0 (collective).
std::vector<std::pair<int, farm::OutputAccuracy>> gatherTaskAccuracy(
    const std::vector<std::pair<int, farm::OutputAccuracy>>& mine, MPI_Comm world) {
  constexpr int kFields = 9;
  std::vector<double> packed;
  for (const auto& [t, a] : mine)
    packed.insert(packed.end(), {double(t), a.psnr, a.p999, a.setting.step, a.finestStep,
                                 a.setting.classification == farm::Classification::PreIntegrated ? 1.0 : 0.0,
                                 a.setting.termination, double(a.outputs), a.target ? double(*a.target) : NAN});
  int rank = 0, size = 1;
  MPI_Comm_rank(world, &rank);
  MPI_Comm_size(world, &size);
  const int n = int(packed.size());
  std::vector<int> counts(static_cast<size_t>(size)), offsets(static_cast<size_t>(size));
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
  int sum = 0;
  for (int r = 0; r < size; ++r) offsets[size_t(r)] = sum, sum += counts[size_t(r)];
  std::vector<double> all(rank == 0 ? size_t(sum) : 0);
  MPI_Gatherv(packed.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, 0, world);
  std::vector<std::pair<int, farm::OutputAccuracy>> out;
  for (size_t i = 0; i + kFields <= all.size(); i += kFields) {
    farm::OutputAccuracy a;
    a.psnr = all[i + 1];
    a.p999 = all[i + 2];
    a.setting = {all[i + 5] != 0 ? farm::Classification::PreIntegrated : farm::Classification::Point, float(all[i + 3]),
                 float(all[i + 6])};
    a.finestStep = float(all[i + 4]);
    a.outputs = int(all[i + 7]);
    if (!std::isnan(all[i + 8])) a.target = float(all[i + 8]);
    out.push_back({int(all[i]), a});
  }
  return out;
}

farm::StripAccuracy stripAccuracy(const farm::OutputAccuracy& a) {
  farm::StripAccuracy s;
  s.psnr = a.psnr;
  s.p999 = a.p999;
  s.target = a.target;
  s.step = a.setting.step;
  s.finestStep = a.finestStep;
  s.classification = farm::classificationText(a.setting.classification);
  s.termination = a.setting.termination;
  s.views = a.outputs;
  return s;
}

}  // namespace

std::vector<SampleTask> sampleTasks(const farm::SampleLayout& layout) {
  std::vector<SampleTask> tasks;
  for (int t : layout.timesteps)
    for (int r = 0; r < int(layout.rings.size()); ++r) tasks.push_back({t, r});
  return tasks;
}

std::vector<FrameRequest> sampleViews(const farm::SampleLayout& layout) {
  std::vector<FrameRequest> views;
  for (const SampleTask& t : sampleTasks(layout)) {
    const farm::SampleRing& ring = layout.rings.at(size_t(t.ring));
    for (int v = 0; v < ring.views(); ++v)
      views.push_back(FrameRequest{viewOf(ring, v), float(t.timestep), {}, -1, layout.width, layout.height});
  }
  return views;
}

SampleTaskResult renderSampleTask(FrameRenderer& renderer, const farm::JobSpec& job, const farm::SampleLayout& layout,
                                  const SampleTask& task, const std::string& dir, const SampleChecks* checks,
                                  bool keepLastView) {
  const farm::SampleRing& ring = layout.rings.at(size_t(task.ring));
  const bool writer = renderer.groupRank() == 0;
  SampleTaskResult res;
  res.views = ring.views();
  farm::PackedStrips packed(layout.curves, ring.views(), layout.width, layout.height);
  farm::ImageRGB8 colorStrip;
  const farm::VolumeInfo& info = renderer.info();
  std::unique_ptr<farm::LayerStrips> layers;
  if (layout.depthLayers && writer)
    layers = std::make_unique<farm::LayerStrips>(layout.curves, ring.views(), layout.width, layout.height);
  if (layout.colorStrips && writer) colorStrip = farm::makeStrip(ring.views(), layout.width, layout.height);
  const size_t pixels = size_t(layout.width) * size_t(layout.height);
  std::vector<uint8_t> codes(pixels);
  // Every kSampleCheckStride-th view is checked before it renders; a view
  // between two checked ones (the ring closes on view 0) takes the worse of
  // their estimates, so the next checked view is checked before it.
  std::vector<std::optional<farm::OutputAccuracy>> checked(size_t(ring.views()));
  const auto checkedView = [&](int v) {
    if (!checked[size_t(v)]) checked[size_t(v)] = checks->guard.check(checks->checker, checks->firstView + v);
    return *checked[size_t(v)];
  };
  for (int v = 0; v < ring.views(); ++v) {
    FrameRequest req{viewOf(ring, v), float(task.timestep), {}, -1, layout.width, layout.height, layout.depthLayers};
    if (checks) {  // rendered with what the checks leave
      const auto [lo, hi] = farm::checkedAround(v, ring.views(), kSampleCheckStride);
      res.accuracy.merge(lo == v ? checkedView(v) : checks->guard.between(checkedView(lo), checkedView(hi)));
      req.quality = farm::withSetting(job.quality, checks->guard.setting());
    }
    const auto start = Clock::now();
    const farm::DepthRange range =
        farm::depthRangeOf(farm::makeCamera(req.view, info, layout.width, layout.height), info.worldBounds());
    // Every curve's map in one pass: one brick walk and one value per sample.
    const std::vector<farm::PartialImage> maps = renderer.renderMaps(req);
    if (writer)
      for (int c = 0; c < layout.curves; ++c) {
        // The optical depth: from the layers' double where there are (exact), else from the map's opacity.
        if (layers) {
          const std::vector<farm::MapLayer>& l = renderer.mapLayers()[size_t(c)];
          for (size_t p = 0; p < pixels; ++p) codes[p] = farm::kOpticalDepthCode.encode(l[p].tau);
        } else {
          const farm::PartialImage& m = maps[size_t(c)];
          for (int y = 0; y < layout.height; ++y)
            for (int x = 0; x < layout.width; ++x)
              codes[size_t(y) * layout.width + x] = farm::kOpticalDepthCode.encode(-std::log1p(-double(m.get(x, y).a)));
        }
        packed.putCodes(v, c, codes);
      }
    if (writer && layers) layers->put(v, renderer.mapLayers(), range);
    req.layers = false;
    if (layout.colorStrips) {
      req.ranges = job.keyframes.front().ranges;
      const farm::PartialImage& img = renderer.renderInPlace(req);
      if (writer) {
        farm::ImageRGB8 rgb = farm::toRGB8(img, {0, 0, 0});
        farm::blitView(colorStrip, layout.viewRect(task.ring, v), rgb);
        if (keepLastView && v == ring.views() - 1) res.lastView = std::move(rgb);
      }
    }
    res.renderSeconds += secondsSince(start);
  }
  if (!writer) return res;
  if (keepLastView && ring.views() > 0) {
    const farm::Rect2i rect = layout.viewRect(task.ring, ring.views() - 1);
    if (!layout.colorStrips) {  // else it is the colour view, kept as it was rendered
      std::vector<farm::Color> colors;
      for (int c = 0; c < layout.curves; ++c) colors.push_back(farm::defaultCurveColor(c, layout.curves));
      // As the explorer first shows it: default colours at full opacity, in
      // depth order where the set has its layers.
      // Recoloured from copies of that view's pixels, not of the ring's strips.
      const auto viewOfStrips = [&](const std::vector<farm::ImageRGB8>& strips) {
        std::vector<farm::ImageRGB8> views;
        for (const farm::ImageRGB8& strip : strips) views.push_back(farm::copyView(strip, rect));
        return views;
      };
      farm::RingStrips rs;
      rs.maps = viewOfStrips(packed.strips());
      if (layers)
        for (int k = 0; k < farm::kLayerKinds; ++k) rs.layers.push_back(viewOfStrips(layers->strips(farm::layerKind(k)).strips()));
      res.lastView = farm::recolorView(farm::makeSampleManifest(job, info, layout), rs,
                                       farm::Rect2i{0, 0, rect.width(), rect.height()}, colors,
                                       std::vector<float>(size_t(layout.curves), 1.0f),
                                       layers ? farm::RecolorBlend::DepthOrder : farm::RecolorBlend::Mix);
    }
  }
  const auto start = Clock::now();
  const int quality = job.samples.jpegQuality;
  for (int g = 0; g < int(packed.strips().size()); ++g) {
    res.bytes += farm::writeStripJpeg(inDir(dir, farm::curveStripName(task.timestep, ring.index, g, layout.curves)),
                                      packed.strips()[size_t(g)], farm::mapJpegQuality(quality));
    ++res.files;
  }
  if (layout.colorStrips) {
    // A colour image: the usual chroma choice is fine here, but one encoder keeps the strips alike.
    res.bytes += farm::writeStripJpeg(inDir(dir, farm::colorStripName(task.timestep, ring.index)), colorStrip, quality);
    ++res.files;
  }
  if (layers) res.bytes += farm::writeLayerStrips(dir, task.timestep, ring.index, *layers, quality, res.files);
  res.writeSeconds = secondsSince(start);
  return res;
}

int runSamplesJob(const farm::JobSpec& job, const std::string& outDir, std::shared_ptr<const farm::VolumeSource> source,
                  const farm::ProgressCallback& progress, const std::function<void(const std::string&)>& accuracyHeard,
                  std::pair<int, int> jobTimesteps, const FrameDoneCallback& frameDone,
                  const PilotKeeping& keeping) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const auto wallStart = Clock::now();
  const double cpuStart = farm::processCpuSeconds();

  // Refusals come before any rendering, decided by rank 0, the same on every rank.
  std::string error;
  farm::SampleLayout layout;
  try {
    layout = farm::makeSampleLayout(job, source->timesteps());
  } catch (const std::invalid_argument& e) {
    error = e.what();
  }
  const fs::path out = fs::absolute(outDir);
  StagingGuard staging;
  if (rank == 0 && error.empty()) staging.path = prepareStaging(job, out, error);
  error = broadcastString(error, MPI_COMM_WORLD);
  if (!error.empty()) {
    if (rank == 0) spdlog::error("samples job refused: {}", error);
    return 2;
  }
  const std::string dir = broadcastString(staging.path, MPI_COMM_WORLD);
  if (rank == 0) {
    const int64_t full = layout.fullLayoutPixels(), used = layout.pixelsPerTimestep();
    spdlog::info("samples: {} time steps x {} views ({} rings), {} curves in {} strip groups, {} files, into {}",
                 layout.timesteps.size(), layout.views(), layout.rings.size(), layout.curves,
                 farm::channelGroups(layout.curves), layout.fileCount(), out.string());
    if (layout.poleAware)
      spdlog::info("pole-aware: {} of {} views, {} of {} pixels per time step and image set ({:.1f}% saved)",
                   layout.views(), layout.zenithSteps * layout.azimuthSteps, used, full,
                   100.0 * double(full - used) / double(full));
  }

  // (time step, ring) tasks handed out by the frame queue to render groups.
  const std::vector<SampleTask> tasks = sampleTasks(layout);
  // Depth layers need the whole ray in one rank: groups of one then.
  RenderGroups groups(MPI_COMM_WORLD, job.samples.depth ? 1 : resolveGroupSize(job, *source, MPI_COMM_WORLD));
  FrameRenderer renderer(groups.group(), job, source);
  if (job.dataset.prefetch) renderer.enablePrefetch(memoryBudgetPerRank(job, MPI_COMM_WORLD));
  // The accuracy: group 0's pilot over views of the whole job's set (every
  // task's the same), then every view checked in its group.
  farm::JobSpec whole = job;
  if (jobTimesteps.first >= 0) {
    whole.samples.firstTimestep = jobTimesteps.first;
    whole.samples.lastTimestep = jobTimesteps.second;
  }
  const farm::SampleLayout wholeLayout = farm::makeSampleLayout(whole, source->timesteps());
  const std::vector<FrameRequest> views = sampleViews(wholeLayout);
  GroupPilot checker(renderer, job, [&](int i) { return views[size_t(i)]; }, int(views.size()), true);
  std::optional<JobQuality> quality;
  try {
    // Its views spread over the rings of the whole job's first time step: a
    // task loads at most one step more for it (the checks see every step).
    quality = decideQuality(job, groups.groupIndex() == 0 ? &checker : nullptr, MPI_COMM_WORLD,
                            spreadViews(wholeLayout.views(), pilotViewCount(job, kPilotViews)), int(views.size()), groups.groupCount(), keeping);
  } catch (const TargetUnreachable& e) {  // on every rank alike: nothing was written
    if (rank == 0) std::fprintf(stderr, "farm-render: error: %s\n", e.what());
    return 2;
  }
  farm::AccuracyGuard guard(job.quality, quality->pilot);
  std::vector<int> firstView;  // of each task, in the whole job's sampleViews order (time step major)
  for (const SampleTask& t : tasks) {
    int v = (t.timestep - wholeLayout.timesteps.front()) * wholeLayout.views();
    for (int r = 0; r < t.ring; ++r) v += wholeLayout.rings[size_t(r)].views();
    firstView.push_back(v);
  }
  std::vector<std::pair<int, farm::OutputAccuracy>> taskAccuracy;  // this group's tasks
  SampleTaskResult mine;
  ViewsDone viewsDone(groups, layout.views() * int(layout.timesteps.size()), progress);
  int myTasks = 0;
  runFrameQueue(groups, int(tasks.size()), [&](const FrameContext& ctx) {
    const SampleTask& task = tasks[size_t(ctx.frame)];
    const SampleChecks checks{guard, checker, firstView[size_t(ctx.frame)]};
    // World rank 0 sees its own group's views only; a preview the throttle would drop is not made.
    const bool previewed = rank == 0 && frameDone.due(ctx.frame == int(tasks.size()) - 1);
    const SampleTaskResult r =
        renderSampleTask(renderer, job, layout, task, dir, job.quality.estimate ? &checks : nullptr, previewed);
    if (ctx.poll) ctx.poll();
    if (!groups.isGroupRoot()) return;  // the group root wrote the files and counts them once
    if (job.quality.estimate) taskAccuracy.push_back({ctx.frame, r.accuracy});
    ++myTasks;
    viewsDone.add(r.views);
    if (previewed && !r.lastView.rgb.empty())
      frameDone(firstView[size_t(ctx.frame)] + r.views - 1, r.lastView, ctx.frame == int(tasks.size()) - 1);
    spdlog::debug("group {}: t={} ring {}: {} views, {:.1f} ms/view render, {:.1f} ms encode, {} bytes",
                  groups.groupIndex(), task.timestep, task.ring, r.views, 1e3 * r.renderSeconds / r.views,
                  1e3 * r.writeSeconds, r.bytes);
    mine.views += r.views;
    mine.files += r.files;
    mine.bytes += r.bytes;
    mine.renderSeconds += r.renderSeconds;
    mine.writeSeconds += r.writeSeconds;
  });

  viewsDone.finish(int(tasks.size()) - myTasks);

  unsigned long long bytes = mine.bytes, totalBytes = 0;
  long long counts[2] = {mine.views, mine.files}, totalCounts[2] = {0, 0};
  double seconds[2] = {mine.renderSeconds, mine.writeSeconds}, totalSeconds[2] = {0, 0};
  MPI_Reduce(&bytes, &totalBytes, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Reduce(counts, totalCounts, 2, MPI_LONG_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
  MPI_Reduce(seconds, totalSeconds, 2, MPI_DOUBLE, MPI_SUM, 0, MPI_COMM_WORLD);  // also the barrier before publishing
  const std::vector<std::pair<int, farm::OutputAccuracy>> strips = gatherTaskAccuracy(taskAccuracy, MPI_COMM_WORLD);
  const AccuracyReport accuracy = gatherAccuracy(
      reportOf(guard, *quality, checker, farm::processCpuSeconds() - cpuStart, renderer.stats().samples),
      groups.isGroupRoot(), MPI_COMM_WORLD);
  if (rank == 0) {
    farm::SampleManifest manifest = farm::makeSampleManifest(job, source->info(), layout);
    for (const auto& [t, a] : strips) {  // each strip set's estimated error
      const SampleTask& task = tasks[size_t(t)];
      manifest.rings.at(size_t(task.ring)).files.at(size_t(manifest.timestepSlot(task.timestep))).accuracy = stripAccuracy(a);
    }
    const uint64_t manifestBytes = farm::writeManifest(dir, manifest);
    publish(dir, out);
    staging.published = true;
    const double views = double(std::max(1LL, totalCounts[0]));
    spdlog::info("samples: wrote {} strips, {} bytes ({:.1f} kB per time step) + {} bytes of manifest to {}",
                 totalCounts[1], totalBytes, totalBytes / 1e3 / double(layout.timesteps.size()), manifestBytes,
                 out.string());
    spdlog::info("samples: {:.1f} ms per view rendering ({} curves{}), {:.1f} ms per view encoding, {:.2f} s wall on {} ranks",
                 1e3 * totalSeconds[0] / views, layout.curves, layout.colorStrips ? " + colour" : "",
                 1e3 * totalSeconds[1] / views, secondsSince(wallStart), ranks);
    if (job.quality.estimate) {
      std::printf("%s", accuracyStatistics(accuracy, totalSeconds[0]).c_str());
      std::fflush(stdout);
      if (accuracyHeard) accuracyHeard(farm::accuracyTag(accuracy.total));
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);  // the output exists on every rank's return
  return 0;
}

}  // namespace worker
