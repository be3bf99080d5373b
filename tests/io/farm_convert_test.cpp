// Runs the farm-convert binary on the Debian datasets and on bad input.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include "farm/io/vdb_file.h"
#include "io_test_util.h"

namespace {

const std::string kTool = std::string(VOLFARM_BINARY_DIR) + "/tools/farm-convert";
const char* const kBrainSmall = "/usr/share/doc/libvolpack1-dev/examples/brainsmall.den";
const char* const kItkT1 = "/usr/share/doc/insighttoolkit5-examples/examples/Data/KmeansTest_T1UCharRaw.nii.gz";

struct ToolRun {
  int exitCode;
  std::string output;  // stdout and stderr
};

ToolRun run(const std::string& args) {
  ToolRun r{-1, {}};
  FILE* p = popen((kTool + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace

TEST(FarmConvert, BrainSmallRawToVdb) {
  if (!std::filesystem::exists(kBrainSmall)) GTEST_SKIP() << "libvolpack1-dev not installed";
  iotest::TempDir dir;
  const std::string out = dir.file("brain.vdb");
  const ToolRun r = run(std::string(kBrainSmall) + " -o " + out +
                    " --dims 128,128,84 --type uint8 --header-bytes 62 --spacing 1,1,1.5 --threshold 10");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("128 x 128 x 84"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("active"), std::string::npos) << r.output;
  const farm::VolumeInfo info = farm::readVdbInfo(out, "density");
  EXPECT_EQ(info.dims, farm::Vec3i(128, 128, 84));
  EXPECT_FLOAT_EQ(info.spacing.z, 1.5f);
  EXPECT_GT(info.valueMin, 10.0f) << "the range of the voxels above the threshold";
  EXPECT_EQ(info.background, 10.0f) << "the threshold is the background: empty space";
  EXPECT_GT(info.valueMax, 100.0f);
  // The threshold drops the scanner noise: far fewer bricks than the whole box.
  const auto weights = farm::vdbBrickOccupancy(out, "density", info);
  EXPECT_LT(weights.size(), size_t(info.brickGrid().volume()));
  EXPECT_GT(weights.size(), size_t(info.brickGrid().volume()) / 10);
}

TEST(FarmConvert, NiftiKeepsAnisotropicSpacing) {
  if (!std::filesystem::exists(kItkT1)) GTEST_SKIP() << "insighttoolkit5-examples not installed";
  iotest::TempDir dir;
  const std::string out = dir.file("t1.vdb");
  const ToolRun r = run(std::string(kItkT1) + " -o " + out + " --grid t1 --log-level warn");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const farm::VolumeInfo info = farm::readVdbInfo(out, "t1");
  EXPECT_EQ(info.dims, farm::Vec3i(128, 128, 62));
  EXPECT_FLOAT_EQ(info.spacing.x, 2.0f);
  EXPECT_FLOAT_EQ(info.spacing.z, 3.0f);
}

TEST(FarmConvert, ErrorsExitNonZeroAndLeaveNoOutput) {
  iotest::TempDir dir;
  const std::string out = dir.file("out.vdb");
  const std::string raw = dir.file("small.raw");
  iotest::writeFile(raw, iotest::Bytes(100, 1));

  ToolRun r = run(raw + " -o " + out + " --dims 10,10,2");  // 200 bytes expected, 100 there
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("expected 200 bytes"), std::string::npos) << r.output;
  r = run(raw + " -o " + out);  // raw without --dims
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("--dims"), std::string::npos) << r.output;
  r = run(raw + " -o " + out + " --dims 10,10,1 --type int12");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("int12"), std::string::npos) << r.output;
  r = run(dir.file("missing.nii") + " -o " + out);
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("missing.nii"), std::string::npos) << r.output;
  r = run(dir.file("scan.dcm") + " -o " + out);
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("unknown volume format"), std::string::npos) << r.output;

  EXPECT_EQ(dir.entries(), std::vector<std::string>{"small.raw"});
  r = run(raw + " -o " + out + " --dims 10,10,1");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out));
}

// NaN and +-Inf voxels in float input of every format: counted and named by
// the first one's index, written as inactive background, never in the range.
TEST(FarmConvert, NonFiniteVoxelsAreReportedAndKeptOutOfTheRange) {
  iotest::TempDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  // 6 x 5 x 4 float32 voxels: a ramp 1..120 with three non-finite voxels.
  std::vector<float> values(120);
  for (size_t i = 0; i < values.size(); ++i) values[i] = float(i + 1);
  values[2 + 6 * (1 + 5 * 3)] = nan;   // (2, 1, 3)
  values[4 + 6 * (3 + 5 * 1)] = -inf;  // (4, 3, 1): the first in z, y, x order
  values[0 + 6 * (4 + 5 * 2)] = inf;   // (0, 4, 2)
  const auto bytesOf = [&](bool bigEndian) {
    iotest::Bytes b;
    for (float v : values) iotest::put(b, v, bigEndian);
    return b;
  };
  const std::string raw = dir.file("ramp.raw"), nrrd = dir.file("ramp.nrrd"), nii = dir.file("ramp.nii");
  iotest::writeFile(raw, bytesOf(false));
  iotest::Bytes n;
  const std::string header = "NRRD0004\ntype: float\ndimension: 3\nsizes: 6 5 4\nendian: big\nencoding: raw\n\n";
  n.insert(n.end(), header.begin(), header.end());
  const iotest::Bytes big = bytesOf(true);
  n.insert(n.end(), big.begin(), big.end());
  iotest::writeFile(nrrd, n);
  iotest::NiftiSpec spec;
  spec.dims[0] = 6, spec.dims[1] = 5, spec.dims[2] = 4;
  spec.datatype = 16, spec.bitpix = 32;  // float32
  iotest::Bytes ni = iotest::niftiHeader(spec);
  const iotest::Bytes little = bytesOf(false);
  ni.insert(ni.end(), little.begin(), little.end());
  iotest::writeFile(nii, ni);

  for (const std::string& in : {raw + " --dims 6,5,4 --type float32", nrrd, nii})
    for (const std::string threshold : {"", " --threshold 10"}) {
      SCOPED_TRACE(in + threshold);
      const std::string out = dir.file("out.vdb");
      const ToolRun r = run(in + " -o " + out + threshold);
      ASSERT_EQ(r.exitCode, 0) << r.output;
      EXPECT_NE(r.output.find("3 NaN/Inf voxels (the first at (4, 3, 1))"), std::string::npos) << r.output;
      const farm::VolumeInfo info = farm::readVdbInfo(out, "density");
      EXPECT_TRUE(std::isfinite(info.valueMin) && std::isfinite(info.valueMax));
      EXPECT_EQ(info.valueMin, threshold.empty() ? 1.0f : 11.0f);
      EXPECT_EQ(info.valueMax, 120.0f);
    }
}
