// farm-render as a user runs it: success writes the image and prints the
// statistics; a bad job exits non-zero, names the line, and writes nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/farm_render_run.h"

namespace fs = std::filesystem;

namespace {
using farmtest::CliRun;
using farmtest::runFarmRender;
fs::path scratch(const std::string& name) { return farmtest::scratchFile("volfarm_cli_test", name); }
}  // namespace

TEST(FarmRenderCli, RendersAnImageJobAndPrintsStatistics) {
  const fs::path job = scratch("ml.xml"), out = scratch("ml.png");
  fs::remove(out);
  std::ofstream(job) << R"(<job kind="image"><dataset source="gen:marschner-lobb" resolution="32"/>
    <image width="64" height="48"/><keyframe azimuth="30" zenith="60"/></job>)";
  const CliRun r = runFarmRender(job.string() + " -o " + out.string() + " --threads 2");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(out));
  EXPECT_GT(fs::file_size(out), 100u);
  EXPECT_NE(r.output.find("samples"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gradients evaluated    0"), std::string::npos) << "no shading, no gradients\n" << r.output;
}

TEST(FarmRenderCli, BadJobExitsNonZeroNamesTheLineAndWritesNothing) {
  const fs::path job = scratch("bad.xml"), out = scratch("bad.png");
  fs::remove(out);
  std::ofstream(job) << "<job kind=\"image\">\n<dataset source=\"gen:marschner-lobb\"/>\n<image width=\"-4\"/>\n<keyframe/>\n</job>\n";
  const CliRun r = runFarmRender(job.string() + " -o " + out.string());
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find(job.string() + ":3:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".bad.partial"), std::string::npos) << "no temporary left";
}

TEST(FarmRenderCli, ShadingIsComputedOnlyWhenAsked) {
  const fs::path job = scratch("phong.xml"), out = scratch("phong.png");
  std::ofstream(job) << R"(<job kind="image"><dataset source="gen:sphere-shells" resolution="32"/>
    <effects shading="phong"/><image width="48" height="48"/><keyframe/></job>)";
  const CliRun r = runFarmRender(job.string() + " -o " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(r.output.find("gradients evaluated    0"), std::string::npos) << r.output;
}
