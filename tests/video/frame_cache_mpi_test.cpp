// Time steps are loaded once per group while frames need them, never once per
// frame: a video's frames, in order, through one FrameRenderer load each step
// exactly once, with and without time blending. The group is MPI_COMM_WORLD,
// so under -np 2 every rank loads only its box, but each step still once.
//
// Prefetch: the next time step loads on a background thread while a frame
// renders. The frames must be exactly those without prefetch; the memory
// budget decides whether it happens; a next step that fails to load is an
// error for that step's frame, not a hang. Under -np 2 each rank prefetches
// its own box.
//
// Frames: render() hands over a frame the caller owns, which later frames do
// not touch; renderInPlace() gives the same pixels, in the group's shared
// memory when it has one (under -np 2).
#include <gtest/gtest.h>
#include <mpi.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "farm/animation/keyframe_path.h"
#include "farm/animation/time_sample.h"
#include "farm/io/dataset_source.h"
#include "farm/io/dense_volume.h"
#include "farm/io/vdb_file.h"
#include "farm/job/job_spec.h"
#include "farm/volume/generators.h"
#include "worker/groups/frame_renderer.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

constexpr int kSteps = 3, kFrames = 20;

JobSpec videoOverTime(bool blend) {
  JobSpec job;
  job.kind = JobKind::Video;
  job.dataset.source = DatasetSource::TaylorGreen;
  job.dataset.resolution = 24;
  job.dataset.timesteps = kSteps;
  job.quality.step = 1;
  job.effects.timeBlend = blend;
  job.video.width = 32;
  job.video.height = 24;
  job.video.fps = 10;
  job.video.duration = kFrames / job.video.fps;
  Keyframe a, b;
  a.azimuth = 0;
  a.time = 0;
  b.azimuth = 90;
  b.time = kSteps - 1;  // time runs forward through every step
  a.ranges = b.ranges = {RangeSpec{2, Color{1, 0.8f, 0.2f}, 0.6f}};  // something visible to render
  job.keyframes = {a, b};
  return job;
}

// Renders every frame of `job` in order; returns the distinct steps they sample.
std::set<int> renderAll(const JobSpec& job, worker::FrameRenderer& renderer, int steps) {
  std::set<int> needed;
  for (const FrameParams& fp : interpolateFrames(job)) {
    const TimeSample ts = sampleTime(fp.time, steps, job.effects.timeBlend);
    needed.insert(ts.step0);
    needed.insert(ts.step1);
    renderer.render({fp.view, fp.time, fp.ranges, -1, job.video.width, job.video.height});
  }
  return needed;
}

constexpr uint64_t kPlenty = uint64_t(1) << 40;

int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

// Every frame in order; the images (on rank 0, empty elsewhere). Prefetch
// tests compare two renderers frame for frame, so their splits must not
// depend on timing: balance="view" learns each split from measured render
// times, so these use the static split (prefetch does not touch the split).
JobSpec prefetchVideo(bool blend) {
  JobSpec job = videoOverTime(blend);
  job.balance = Balance::Static;
  return job;
}

std::vector<PartialImage> framesOf(const JobSpec& job, worker::FrameRenderer& renderer) {
  std::vector<PartialImage> out;
  for (const FrameParams& fp : interpolateFrames(job))
    out.push_back(renderer.render({fp.view, fp.time, fp.ranges, -1, job.video.width, job.video.height}));
  return out;
}

void expectSameFrames(const std::vector<PartialImage>& a, const std::vector<PartialImage>& b) {
  ASSERT_EQ(a.size(), b.size());
  if (worldRank() != 0) return;
  for (size_t f = 0; f < a.size(); ++f) {
    ASSERT_EQ(a[f].rect().width(), b[f].rect().width()) << "frame " << f;
    ASSERT_EQ(a[f].pixels().size(), b[f].pixels().size()) << "frame " << f;
    for (size_t i = 0; i < a[f].pixels().size(); ++i) {
      const RGBA& p = a[f].pixels()[i];
      const RGBA& q = b[f].pixels()[i];
      ASSERT_TRUE(p.r == q.r && p.g == q.g && p.b == q.b && p.a == q.a) << "frame " << f << " pixel " << i;
    }
  }
}

// A per-rank scratch folder (ranks may share a file system).
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("volfarm_prefetch_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

}  // namespace

TEST(FrameRendererCache, EachTimeStepIsLoadedOnceNotOncePerFrame) {
  for (bool blend : {false, true}) {
    const JobSpec job = videoOverTime(blend);
    ASSERT_EQ(interpolateFrames(job).size(), size_t(kFrames));
    const auto source = makeVolumeSource(job.dataset);
    worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
    const std::set<int> needed = renderAll(job, renderer, source->timesteps());
    EXPECT_EQ(needed.size(), size_t(kSteps)) << "the frames should visit every step";
    EXPECT_EQ(renderer.loads(), kSteps) << (blend ? "with" : "without") << " time blending";
    EXPECT_GT(renderer.stats().loadSeconds, 0);
  }
}

TEST(FrameRendererCache, RepeatedFramesOfOneStepLoadNothingMore) {
  const JobSpec job = videoOverTime(false);
  const auto source = makeVolumeSource(job.dataset);
  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  const std::vector<FrameParams> frames = interpolateFrames(job);
  for (int i = 0; i < 5; ++i) renderer.render({frames[0].view, 0, frames[0].ranges, -1, 32, 24});
  EXPECT_EQ(renderer.loads(), 1);
  // Alternating between two steps stays inside the 2-entry cache.
  for (int i = 0; i < 4; ++i) renderer.render({frames[0].view, float(i % 2), frames[0].ranges, -1, 32, 24});
  EXPECT_EQ(renderer.loads(), 2);
}

// Shadows: the light volume depends on the time step and the ranges' opacity,
// not on the step or classification a render asks for, so the accuracy
// pilot's and checks' renders (FrameRequest::quality) between a job's frames
// build none of their own (they once rebuilt it per render: a 12-frame shadows
// orbit spent more in its pilot than in its frames). The frames are those of
// a renderer that never saw another quality.
TEST(FrameRendererCache, OtherQualitiesShareTheLightVolumeOfTheStepAndRanges) {
  JobSpec job = prefetchVideo(false);
  job.dataset.timesteps = 1;
  job.scene.light.kind = LightKind::Scene;
  job.scene.light.direction = normalize(Vec3f{0.3f, -0.5f, -1.0f});
  job.scene.shadows = ShadowSpec{};
  const auto source = makeVolumeSource(job.dataset);
  const std::vector<FrameParams> frames = interpolateFrames(job);
  const auto request = [&](const FrameParams& fp) {
    return worker::FrameRequest{fp.view, 0, fp.ranges, -1, job.video.width, job.video.height};
  };
  QualitySpec other = job.quality;
  other.step = 2;
  other.classification = Classification::PreIntegrated;
  worker::FrameRenderer plain(MPI_COMM_WORLD, job, source);
  const std::vector<PartialImage> expected = {plain.render(request(frames.front())), plain.render(request(frames.back()))};
  worker::FrameRenderer mixed(MPI_COMM_WORLD, job, source);
  std::vector<PartialImage> got;
  RenderStats pilotStats;
  for (const FrameParams& fp : {frames.front(), frames.back()}) {
    for (float step : {0.5f, 2.0f, 4.0f}) {  // the pilot's and the checks' renders
      worker::FrameRequest r = request(fp);
      other.step = step;
      r.quality = other;
      r.stats = &pilotStats;
      mixed.render(r);
    }
    got.push_back(mixed.render(request(fp)));
  }
  EXPECT_EQ(plain.lightBuilds(), 1);
  EXPECT_EQ(mixed.lightBuilds(), 1) << "renders at other steps and classifications rebuilt the light volume";
  expectSameFrames(expected, got);
  // Other ranges are another light volume.
  worker::FrameRequest brighter = request(frames.front());
  brighter.ranges.front().alpha = 0.9f;
  mixed.render(brighter);
  EXPECT_EQ(mixed.lightBuilds(), 2);
}

// The accuracy estimate's renders of a view (FrameRequest::stats: other
// steps and classifications, the same eye, time step and ranges) are not the
// job's frames: they teach the balancer nothing and exchange no render times
// (the job's imbalance figures count its own frames only), and they keep the
// split the view was planned with, which is the split a renderer that never
// saw the view plans for them: every image equals that renderer's, bit for bit.
// Another view is planned anew.
TEST(FrameRendererCache, TheEstimatesRendersOfAViewKeepItsSplitAndExchangeNothing) {
  JobSpec job = videoOverTime(false);  // balance="view", the default: per-view splits
  job.dataset.timesteps = 1;
  const auto source = makeVolumeSource(job.dataset);
  const std::vector<FrameParams> frames = interpolateFrames(job);
  const auto request = [&](const FrameParams& fp) {
    return worker::FrameRequest{fp.view, 0, fp.ranges, -1, job.video.width, job.video.height};
  };
  RenderStats estimateStats;
  std::vector<worker::FrameRequest> estimate;  // a still's pilot: the stream's steps, then the image's own setting
  for (const auto& [step, c] : std::vector<std::pair<float, Classification>>{{0.25f, Classification::PreIntegrated},
                                                                            {0.5f, Classification::PreIntegrated},
                                                                            {1.0f, Classification::PreIntegrated},
                                                                            {2.0f, Classification::PreIntegrated},
                                                                            {1.0f, Classification::Point}}) {
    worker::FrameRequest r = request(frames.front());
    r.quality = job.quality;
    r.quality->step = step;
    r.quality->classification = c;
    r.stats = &estimateStats;
    r.waitAsleep = true;
    estimate.push_back(r);
  }
  worker::FrameRequest otherView = estimate.front();
  otherView.view = frames.back().view;
  estimate.push_back(otherView);

  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  worker::FrameRequest image = request(frames.front());
  image.teaches = false;  // a still's image: the estimate after it sees the split a first frame sees
  renderer.render(image);
  std::vector<PartialImage> got;
  for (const worker::FrameRequest& r : estimate) got.push_back(renderer.render(r));
  std::vector<PartialImage> fresh;  // each render alone, in a renderer that planned nothing before it
  for (const worker::FrameRequest& r : estimate) {
    worker::FrameRenderer alone(MPI_COMM_WORLD, job, source);
    fresh.push_back(alone.render(r));
  }
  expectSameFrames(fresh, got);
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (ranks == 1) return;  // one rank: no split, no exchange
  ASSERT_GT(renderer.freeParts(), 1) << "the test needs per-view splits";
  EXPECT_EQ(renderer.plans(), 2) << "the image's view, then the other view: the renders between keep the split";
  EXPECT_EQ(renderer.stats().groupFrames, 1u) << "the estimate's renders counted as the job's data-parallel frames";
  EXPECT_GT(estimateStats.samples, 0u);
}

TEST(FrameRendererFrames, RenderOwnsItsFrameAndInPlaceGivesTheSamePixels) {
  const JobSpec job = prefetchVideo(false);  // static boxes: the same view gives the same pixels
  const auto source = makeVolumeSource(job.dataset);
  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  const std::vector<FrameParams> frames = interpolateFrames(job);
  const auto request = [&](const FrameParams& fp) {
    return worker::FrameRequest{fp.view, fp.time, fp.ranges, -1, job.video.width, job.video.height};
  };
  const PartialImage first = renderer.render(request(frames.front()));
  const PartialImage firstAgain = renderer.render(request(frames.front()));
  const PartialImage last = renderer.render(request(frames.back()));
  const PartialImage& inPlace = renderer.renderInPlace(request(frames.front()));
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (worldRank() != 0) return;
  EXPECT_FALSE(first.borrowsPixels());
  EXPECT_EQ(inPlace.borrowsPixels(), ranks > 1);  // one node: composited in the shared window
  expectSameFrames({first}, {firstAgain});  // the renders after it left it alone
  expectSameFrames({first}, {inPlace});
  EXPECT_GT(maxAbsDifference(first, last), 0.01f);  // frames that differ, so the checks above can fail
}

TEST(Prefetch, GivesTheSameFramesAsLoadingOnDemand) {
  for (bool blend : {false, true}) {
    const JobSpec job = prefetchVideo(blend);
    const auto source = makeVolumeSource(job.dataset);
    worker::FrameRenderer plain(MPI_COMM_WORLD, job, source);
    const std::vector<PartialImage> expected = framesOf(job, plain);
    worker::FrameRenderer ahead(MPI_COMM_WORLD, job, source);
    ahead.enablePrefetch(kPlenty);
    const std::vector<PartialImage> got = framesOf(job, ahead);
    expectSameFrames(expected, got);
    EXPECT_EQ(plain.stats().stepsPrefetched, 0u);
    // Every step after the first is loaded ahead, each still once, none wasted.
    EXPECT_EQ(ahead.loads(), kSteps) << (blend ? "with" : "without") << " time blending";
    EXPECT_EQ(ahead.stats().stepsPrefetched, uint64_t(kSteps - 1));
    EXPECT_EQ(ahead.stats().prefetchesUnused, 0u);
    EXPECT_GE(ahead.stats().loadHiddenSeconds, 0.0);
    EXPECT_LE(ahead.stats().loadHiddenSeconds, ahead.stats().loadSeconds);
  }
}

TEST(Prefetch, FallsBackToLoadingOnDemandWhenTwoStepsDoNotFitTheBudget) {
  const JobSpec job = prefetchVideo(false);
  const auto source = makeVolumeSource(job.dataset);
  worker::FrameRenderer plain(MPI_COMM_WORLD, job, source);
  const std::vector<PartialImage> expected = framesOf(job, plain);
  const uint64_t stepBytes = source->load(0, plain.loadRegion())->memoryBytes();
  // One step and a half: a frame's step fits, the next one beside it does not.
  worker::FrameRenderer tight(MPI_COMM_WORLD, job, source);
  tight.enablePrefetch(stepBytes * 3 / 2);
  expectSameFrames(expected, framesOf(job, tight));
  EXPECT_EQ(tight.stats().stepsPrefetched, 0u);
  EXPECT_EQ(tight.loads(), kSteps);
  // Two steps and a bit: prefetch is on.
  worker::FrameRenderer roomy(MPI_COMM_WORLD, job, source);
  roomy.enablePrefetch(stepBytes * 2 + stepBytes / 4);
  expectSameFrames(expected, framesOf(job, roomy));
  EXPECT_GT(roomy.stats().stepsPrefetched, 0u);
}

TEST(Prefetch, ANextStepThatFailsToLoadIsThatStepsErrorNotAHang) {
  // A series of .vdb files; after the source has read their headers, step 2's
  // file is overwritten with garbage, as a file broken on disk mid-job.
  std::vector<std::string> files;
  for (int s = 0; s < kSteps; ++s) {
    const std::string path = scratch("step" + std::to_string(s) + ".vdb").string();
    DatasetSpec d;
    d.source = DatasetSource::TaylorGreen;
    d.resolution = 24;
    d.timesteps = kSteps;
    const auto gen = makeGenerator(d);
    const auto v = gen->loadAll(s);
    DenseVolume dense{v->info().dims, v->info().spacing, {}};
    dense.values.resize(size_t(dense.dims.volume()));
    for (int z = 0; z < dense.dims.z; ++z)
      for (int y = 0; y < dense.dims.y; ++y)
        for (int x = 0; x < dense.dims.x; ++x) dense.values[dense.index(x, y, z)] = v->voxel({x, y, z});
    writeVdb(path, dense, 0, "density");
    files.push_back(path);
  }
  JobSpec job = prefetchVideo(false);
  job.dataset.source = DatasetSource::Vdb;
  job.dataset.files = files;
  job.dataset.timesteps = kSteps;
  const auto source = makeVolumeSource(job.dataset);
  std::ofstream(files[2], std::ios::trunc) << "not a vdb file";

  worker::FrameRenderer renderer(MPI_COMM_WORLD, job, source);
  renderer.enablePrefetch(kPlenty);
  int rendered = 0;
  std::string error;
  for (const FrameParams& fp : interpolateFrames(job)) {
    try {
      renderer.render({fp.view, fp.time, fp.ranges, -1, job.video.width, job.video.height});
      ++rendered;
    } catch (const std::exception& e) {
      error = e.what();
      break;
    }
  }
  // Frames of steps 0 and 1 render (step 2 was being prefetched meanwhile);
  // the first frame of step 2 fails with the step and the file in its message.
  const std::vector<FrameParams> frames = interpolateFrames(job);
  int beforeStep2 = 0;
  while (beforeStep2 < int(frames.size()) && sampleTime(frames[size_t(beforeStep2)].time, kSteps, false).step0 < 2)
    ++beforeStep2;
  ASSERT_GT(beforeStep2, 0);
  ASSERT_LT(beforeStep2, int(frames.size()));
  EXPECT_EQ(rendered, beforeStep2);
  EXPECT_NE(error.find("time step 2"), std::string::npos) << error;
  EXPECT_NE(error.find("step2.vdb"), std::string::npos) << error;
  EXPECT_GT(renderer.stats().stepsPrefetched, 0u);
  fs::remove_all(scratch("").parent_path());
}
