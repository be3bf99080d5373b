// The memory check before work (worker/jobs/job_preflight.h): what a rank
// will hold, against what it has, and what would fit instead.
#include <gtest/gtest.h>

#include "farm/job/job_parser.h"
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
  const worker::RankMemory m = worker::estimateRankMemory(video, cube(128), 4, 8 * MiB);
  EXPECT_EQ(m.groupSize, 2);
  EXPECT_EQ(m.volumeBytes, 6 * MiB);
  EXPECT_EQ(m.imageBytes, 3u * 64 * 32 * 16);
  // An image job renders on all ranks together.
  const farm::JobSpec image = job(R"("image"><dataset source="gen:marschner-lobb"/><image width="10" height="10"/><keyframe/>)");
  EXPECT_EQ(worker::estimateRankMemory(image, cube(128), 4, 8 * MiB).groupSize, 4);
  EXPECT_EQ(worker::estimateRankMemory(image, cube(128), 4, 8 * MiB).volumeBytes, 3 * MiB);
  // Time blending holds two steps.
  const farm::JobSpec blend = job(R"("video"><dataset source="gen:taylor-green"/><effects time-blend="true"/><video/><keyframe/>)");
  EXPECT_EQ(worker::estimateRankMemory(blend, cube(128), 1, 0).volumeBytes, 24 * MiB);
}

TEST(MemoryEstimate, FitsOrSaysWhatWouldFit) {
  const farm::JobSpec video = job(R"("video"><dataset source="gen:marschner-lobb"/><video width="64" height="32"/><keyframe/>)");
  EXPECT_EQ(memoryProblem(video, cube(128), 4, 8 * MiB, "test"), "") << "automatic groups of 2 fit";
  EXPECT_EQ(memoryProblem(video, cube(128), 1, 0, "test"), "") << "an unknown budget refuses nothing";
  const std::string tooFew = memoryProblem(video, cube(128), 2, 4 * MiB, "test");
  EXPECT_NE(tooFew.find("not enough memory: a rank would hold about 6.09 MiB (6 MiB of volume in render groups of 2 ranks, "
                        "96 KiB of image buffers) but has 4 MiB (test)"),
            std::string::npos)
      << tooFew;
  EXPECT_NE(tooFew.find("it needs at least 4 ranks per render group: run on at least 4 ranks (ranks on one node share"),
            std::string::npos)
      << tooFew;

  farm::JobSpec forced = video;
  forced.groupSize = 1;
  const std::string small = memoryProblem(forced, cube(128), 4, 8 * MiB, "test");
  EXPECT_NE(small.find("use render groups of at least 2 ranks (--group-size 2, or 0 to choose automatically)"),
            std::string::npos)
      << small;

  const farm::JobSpec huge = job(R"("image"><dataset source="gen:marschner-lobb"/><image width="16384" height="16384"/><keyframe/>)");
  const std::string pixels = memoryProblem(huge, cube(16), 1, 1024 * MiB, "test");
  EXPECT_NE(pixels.find("12 GiB of image buffers"), std::string::npos) << pixels;
  EXPECT_NE(pixels.find("the image buffers alone do not fit"), std::string::npos) << pixels;

  const farm::JobSpec depth = job(R"("samples"><dataset source="gen:marschner-lobb"/><samples depth="true"/>)");
  EXPECT_NE(memoryProblem(depth, cube(256), 4, 32 * MiB, "test").find("depth layers render on groups of one rank"),
            std::string::npos);
}
