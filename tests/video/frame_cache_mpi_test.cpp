// Time steps are loaded once per group while frames need them, never once per
// frame: a video's frames, in order, through one FrameRenderer load each step
// exactly once, with and without time blending. The group is MPI_COMM_WORLD,
// so under -np 2 every rank loads only its box, but each step still once.
#include <gtest/gtest.h>
#include <mpi.h>

#include <set>

#include "farm/animation/keyframe_path.h"
#include "farm/animation/time_sample.h"
#include "farm/io/dataset_source.h"
#include "farm/job/job_spec.h"
#include "worker/groups/frame_renderer.h"

using namespace farm;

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
