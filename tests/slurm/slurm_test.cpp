// Slurm for real, on the single-node cluster of deploy/slurm/local-cluster.sh
// (a CTest fixture brings it up and down): the batch scripts a user submits,
// and farm-scheduler's Slurm launcher (sbatch, squeue, scancel).
#include <gtest/gtest.h>
#include <unistd.h>

#include "farm/image/image.h"
#include "farm/video/video_probe.h"
#include "farm/video/video_reader.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"
#include "tests/slurm/slurm_cluster.h"

using namespace farmtest;

namespace {

std::vector<farm::ImageRGB8> frames(const fs::path& video) { return decodedFrames(video); }
fs::path localRun(Farm& farm, const std::string& xml, const std::string& name) {
  return farmtest::singleRun(farm.dir, xml, name);
}

const std::string kScripts = std::string(VOLFARM_SOURCE_DIR) + "/deploy/slurm/";

}  // namespace

TEST(Slurm, TheBatchScriptRendersAJob) {
  REQUIRE_SLURM();
  Farm farm("sbatch");
  writeFile(farm.dir / "tour.xml", smallVideo(2));
  const Outcome s = run({"sbatch", "--parsable", "--chdir", farm.dir.string(),
                         "--export=ALL,FARM_RENDER=" + program("worker/farm-render"), kScripts + "render.sbatch",
                         "tour.xml", "tour.mkv"});
  ASSERT_EQ(s.exitCode, 0) << s.err;
  const std::string id = sbatchId(s);
  ASSERT_TRUE(waitForSlurmJob(id, 120));
  const std::string log = readFile(farm.dir / ("volfarm-render-" + id + ".log"));
  EXPECT_NE(log.find("on 2 ranks"), std::string::npos) << log;
  ASSERT_TRUE(fs::exists(farm.dir / "tour.mkv")) << log;
  const fs::path local = localRun(farm, smallVideo(2), "local.mkv");
  const auto a = frames(farm.dir / "tour.mkv"), b = frames(local);
  ASSERT_EQ(a.size(), 20u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << "frame " << i;
}

TEST(Slurm, TheBatchScriptRunsMpirunInsideTheAllocationToo) {
  REQUIRE_SLURM();
  Farm farm("sbatch-mpirun");
  writeFile(farm.dir / "still.xml", smallImage());
  const Outcome s = run({"sbatch", "--parsable", "--chdir", farm.dir.string(),
                         "--export=ALL,VOLFARM_LAUNCH=mpirun,FARM_RENDER=" + program("worker/farm-render"),
                         kScripts + "render.sbatch", "still.xml", "still.png"});
  ASSERT_EQ(s.exitCode, 0) << s.err;
  ASSERT_TRUE(waitForSlurmJob(sbatchId(s), 120));
  EXPECT_TRUE(fs::exists(farm.dir / "still.png")) << readFile(farm.dir / ("volfarm-render-" + sbatchId(s) + ".log"));
}

TEST(Slurm, TheArrayScriptRendersEveryLine) {
  REQUIRE_SLURM();
  Farm farm("array");
  writeFile(farm.dir / "a.xml", smallImage("a", 32));
  writeFile(farm.dir / "b.xml", smallImage("b", 40));
  writeFile(farm.dir / "jobs.txt", "# job output\na.xml a.png\n\nb.xml b.png\n");
  const Outcome s = run({"sbatch", "--parsable", "--array=1-2", "--chdir", farm.dir.string(),
                         "--export=ALL,FARM_RENDER=" + program("worker/farm-render"), kScripts + "render-array.sbatch",
                         "jobs.txt"});
  ASSERT_EQ(s.exitCode, 0) << s.err;
  ASSERT_TRUE(waitForSlurmJob(sbatchId(s), 120));
  EXPECT_GT(fs::file_size(farm.dir / "a.png"), 100u);
  EXPECT_GT(fs::file_size(farm.dir / "b.png"), 100u);
}

TEST(Slurm, TheSchedulerRunsTasksThroughSlurm) {
  REQUIRE_SLURM();
  Farm farm("slurm-launcher", {"--launcher", "slurm", "--chunk-frames", "10"});
  farm.start();
  const fs::path out = farm.dir / "fetched.mkv";
  writeFile(farm.dir / "tour.xml", smallVideo(3));
  const Outcome r = farm.client({"submit", (farm.dir / "tour.xml").string(), "--fetch", out.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err << farm.schedulerLog();
  EXPECT_NE(farm.schedulerLog().find("launched slurm:"), std::string::npos);
  const fs::path local = localRun(farm, smallVideo(3), "local.mkv");
  const auto a = frames(out), b = frames(local);
  ASSERT_EQ(a.size(), 30u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].rgb, b[i].rgb) << "frame " << i;
  EXPECT_EQ(farm::probeVideo(out.string()).count(farm::ProbedStream::Kind::Subtitle), 1);
}

TEST(Slurm, CancelMeansScancel) {
  REQUIRE_SLURM();
  Farm farm("slurm-cancel", {"--launcher", "slurm", "--chunk-frames", "1000"});
  farm.start();
  const std::string id = farm.submit(smallVideo(60));  // 600 frames in one task
  std::string slurmJob;
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = farm.schedulerLog();
        const size_t at = log.find("launched slurm:");
        if (at == std::string::npos) return false;
        slurmJob = log.substr(at + 15, log.find(' ', at + 15) - at - 15);
        return run({"squeue", "-h", "-j", slurmJob, "-o", "%T"}).out.find("RUNNING") != std::string::npos &&
               !processesMentioning(farm.jobFolder(id).string()).empty();
      },
      120))
      << farm.schedulerLog();
  ASSERT_EQ(farm.client({"cancel", id}).exitCode, 0);
  EXPECT_TRUE(waitForSlurmJob(slurmJob, 30)) << "scancel ended the Slurm job";
  EXPECT_TRUE(eventually([&] { return processesMentioning(farm.jobFolder(id).string()).empty(); }, 30));
  EXPECT_TRUE(eventually([&] { return !fs::exists(farm.jobFolder(id)); }, 15));
}
