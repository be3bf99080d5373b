// Accuracy on request through the front door (docs/accuracy.md): farm-client
// estimate runs farm-render --estimate as a small task on the farm and prints
// its table (or JSON), and farm-client status shows each task's and the job's
// estimated error once its farm-render has reported it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <regex>

#include "tests/scheduler/farm_harness.h"

using namespace farmtest;

namespace {

std::string still(const std::string& quality) {
  return R"(<job kind="image" name="still"><dataset source="gen:marschner-lobb" resolution="32"/>)" + quality +
         R"(<transfer curves="6" sigma="0.04"/><image width="64" height="64"/><keyframe azimuth="30" zenith="60"/></job>)";
}

TEST(FrontDoorAccuracy, EstimateRunsOnTheFarmAndPrintsTheTable) {
  Farm farm("estimate");
  farm.start();
  const fs::path job = farm.dir / "still.xml";
  writeFile(job, still(R"(<quality target-psnr="40"/>)"));
  const Outcome j = farm.client({"estimate", job.string(), "--json"});
  ASSERT_EQ(j.exitCode, 0) << j.err << j.out << farm.schedulerLog();
  const nlohmann::json t = nlohmann::json::parse(j.out);  // stdout is the JSON alone
  EXPECT_EQ(t["format"], "volfarm-estimate");
  EXPECT_EQ(t["target"], 40);
  ASSERT_TRUE(t["choice"].is_object()) << j.out;
  EXPECT_GE(t["choice"]["psnr"].get<double>(), 40);
  EXPECT_NE(j.err.find("estimating still.xml as job 1"), std::string::npos) << j.err;
  const Outcome text = farm.client({"estimate", job.string()});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_NE(text.out.find("target 40 dB: chosen step"), std::string::npos) << text.out;
  // The estimates are jobs of kind "estimate", with their table as the result.
  EXPECT_NE(farm.status("1").find("(estimate, owner alice"), std::string::npos) << farm.status("1");
}

TEST(FrontDoorAccuracy, StatusShowsTheEstimatedError) {
  Farm farm("status");
  farm.start();
  const std::string id = farm.submit(still(R"(<quality target-psnr="38"/>)"), {"--watch"});
  const std::string status = farm.status(id);
  const std::regex line(R"(accuracy: estimated psnr [0-9.]+ dB \(target 38; step [0-9.]+, classification )");
  EXPECT_TRUE(std::regex_search(status, line)) << status;
  EXPECT_TRUE(std::regex_search(status, std::regex(R"(task 0: estimated psnr [0-9.]+ dB \(target 38;)"))) << status;
}

}  // namespace
