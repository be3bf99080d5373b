// The memory check before work (worker/jobs/job_preflight.h): what a rank
// will hold, against what it has, and what would fit instead.
#include <gtest/gtest.h>

#include "farm/job/job_parser.h"
#include "worker/groups/memory_model.h"
#include "worker/jobs/job_preflight.h"

using worker::memoryProblem;

namespace {

farm::VolumeInfo cube(int n) {
  farm::VolumeInfo info;
  info.dims = {n, n, n};
  return info;
}

farm::JobSpec job(const std::string& body) {
  return farm::parseJobString("<job kind=" + body + "</job>", "job.xml", "/tmp");
}

constexpr uint64_t MiB = 1 << 20;

}  // namespace

TEST(MemoryEstimate, CountsTheVolumeShareAndTheImageBuffers) {
  const farm::JobSpec video = job(R"("video"><dataset source="gen:marschner-lobb"/><video width="64" height="32"/><keyframe/>)");
  // 128^3 floats = 8 MiB, x1.5 for brick padding and ghosts = 12 MiB; automatic groups of 2 ranks at 8 MiB each.
  const worker::RankMemory m = worker::estimateRankMemory(video, cube(128), 1, 4, 8 * MiB);
  EXPECT_EQ(m.groupSize, 2);
  EXPECT_EQ(m.volumeBytes, 6 * MiB);
  EXPECT_EQ(m.imageBytes, 3u * 64 * 32 * 16);
  // An image job renders on all ranks together.
  const farm::JobSpec image = job(R"("image"><dataset source="gen:marschner-lobb"/><image width="10" height="10"/><keyframe/>)");
  EXPECT_EQ(worker::estimateRankMemory(image, cube(128), 1, 4, 8 * MiB).groupSize, 4);
  EXPECT_EQ(worker::estimateRankMemory(image, cube(128), 1, 4, 8 * MiB).volumeBytes, 3 * MiB);
  // Time blending of a series holds two steps; without it, or of one step, one.
  const farm::JobSpec blend = job(R"("video"><dataset source="gen:taylor-green"/><effects time-blend="true"/><video/><keyframe/>)");
  EXPECT_EQ(worker::estimateRankMemory(blend, cube(128), 4, 1, 0).volumeBytes, 24 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(video, cube(128), 4, 1, 0).volumeBytes, 12 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(blend, cube(128), 1, 1, 0).volumeBytes, 12 * MiB);
}

// Shading with the precomputed gradient (the default gradient) holds the
// gradient channel beside each step's values, one word a voxel as the brick
// pool stores a value: the preflight counts two layers a step for it, one
// for central differences, the trilinear slopes or no shading.
TEST(MemoryEstimate, CountsTheGradientChannel) {
  const auto video = [](const std::string& effects) {
    return job(R"("video"><dataset source="gen:marschner-lobb"/><effects )" + effects +
               R"(/><video width="64" height="32"/><keyframe/>)");
  };
  // 128^3 floats = 8 MiB, x1.5 for brick padding and ghosts = 12 MiB a layer.
  EXPECT_EQ(worker::estimateRankMemory(video(R"(shading="phong" gradient="precomputed")"), cube(128), 1, 1, 0).volumeBytes,
            24 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(video(R"(shading="phong")"), cube(128), 1, 1, 0).volumeBytes, 24 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(video(R"(shading="phong" gradient="central-differences")"), cube(128), 1, 1, 0)
                .volumeBytes,
            12 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(video(R"(shading="phong" gradient="trilinear")"), cube(128), 1, 1, 0).volumeBytes,
            12 * MiB);
  EXPECT_EQ(worker::estimateRankMemory(video(R"(gradient="precomputed")"), cube(128), 1, 1, 0).volumeBytes, 12 * MiB);
  // A blended series holds two steps, each with its channel; a budget that fits the values alone refuses it.
  EXPECT_EQ(worker::estimateRankMemory(job(R"("video"><dataset source="gen:taylor-green"/><effects time-blend="true" shading="phong"/><video/><keyframe/>)"),
                                       cube(128), 4, 1, 0)
                .volumeBytes,
            48 * MiB);
  EXPECT_NE(memoryProblem(video(R"(shading="phong")"), cube(128), 1, 1, 16 * MiB, "test").find("not enough memory"),
            std::string::npos);
  EXPECT_EQ(memoryProblem(video(R"(shading="phong" gradient="central-differences")"), cube(128), 1, 1, 16 * MiB, "test"),
            "");
}

// Every planner takes its bytes from memory_model.h: the group size, the
// per-view balancer's free nodes (a region's bricks) and the preflight agree.
TEST(MemoryModel, OneModelForEveryPlanner) {
  // A region of whole bricks: 9^3 floats per brick; a blend of a series holds two steps.
  const farm::Bounds3i region{{0, 0, 0}, {64, 64, 64}};
  EXPECT_EQ(worker::stepBytes(region), uint64_t(8 * 8 * 8) * 729 * 4);
  EXPECT_EQ(worker::stepsHeld(true, 10), 2);
  EXPECT_EQ(worker::stepsHeld(false, 10), 1);
  EXPECT_EQ(worker::stepsHeld(true, 1), 1);
  EXPECT_EQ(worker::heldVolumeBytes(region, 2), 2 * worker::stepBytes(region));
  // A region that ends inside bricks stores those bricks whole.
  EXPECT_EQ(worker::stepBytes(farm::Bounds3i{{3, 0, 0}, {9, 8, 8}}), uint64_t(2) * 729 * 4);
  // The voxel-count form (a share of the volume) is within 6 % of the brick form for whole bricks.
  const double voxels = double(region.volume());
  EXPECT_NEAR(double(worker::stepBytes(voxels)) / double(worker::stepBytes(region)), 1.0, 0.06);
  // The preflight's volume share is the group sizing's held bytes over the group.
  const farm::JobSpec series = job(R"("video"><dataset source="gen:taylor-green"/><effects time-blend="true"/><video width="16" height="16"/><keyframe/>)");
  EXPECT_EQ(worker::estimateRankMemory(series, cube(64), 3, 1, 0).volumeBytes, worker::heldVolumeBytes(voxels, 2));
  EXPECT_EQ(worker::estimateRankMemory(series, cube(64), 3, 2, 0).volumeBytes, worker::heldVolumeBytes(voxels, 2) / 2);
}

TEST(MemoryEstimate, FitsOrSaysWhatWouldFit) {
  const farm::JobSpec video = job(R"("video"><dataset source="gen:marschner-lobb"/><video width="64" height="32"/><keyframe/>)");
  EXPECT_EQ(memoryProblem(video, cube(128), 1, 4, 8 * MiB, "test"), "") << "automatic groups of 2 fit";
  EXPECT_EQ(memoryProblem(video, cube(128), 1, 1, 0, "test"), "") << "an unknown budget refuses nothing";
  const std::string tooFew = memoryProblem(video, cube(128), 1, 2, 4 * MiB, "test");
  EXPECT_NE(tooFew.find("not enough memory: a rank would hold about 6.09 MiB (6 MiB of volume, 1 time step in render "
                        "groups of 2 ranks, 96 KiB of image buffers) but has 4 MiB (test)"),
            std::string::npos)
      << tooFew;
  EXPECT_NE(tooFew.find("it needs at least 4 ranks per render group: run on at least 4 ranks (ranks on one node share"),
            std::string::npos)
      << tooFew;

  farm::JobSpec forced = video;
  forced.groupSize = 1;
  const std::string small = memoryProblem(forced, cube(128), 1, 4, 8 * MiB, "test");
  EXPECT_NE(small.find("use render groups of at least 2 ranks (--group-size 2, or 0 to choose automatically)"),
            std::string::npos)
      << small;

  const farm::JobSpec huge = job(R"("image"><dataset source="gen:marschner-lobb"/><image width="16384" height="16384"/><keyframe/>)");
  const std::string pixels = memoryProblem(huge, cube(16), 1, 1, 1024 * MiB, "test");
  EXPECT_NE(pixels.find("12 GiB of image buffers"), std::string::npos) << pixels;
  EXPECT_NE(pixels.find("the image buffers alone do not fit"), std::string::npos) << pixels;

  const farm::JobSpec depth = job(R"("samples"><dataset source="gen:marschner-lobb"/><samples depth="true"/>)");
  EXPECT_NE(memoryProblem(depth, cube(256), 1, 4, 32 * MiB, "test").find("depth layers render on groups of one rank"),
            std::string::npos);
}
