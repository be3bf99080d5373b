// farm-recolor end to end on a small synthetic sample set: it recolours the
// view the manifest places, exactly as recolorView does, and explains bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "farm/image/image_io.h"
#include "farm/samples/manifest.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/samples/strip_packing.h"

namespace farm {
namespace {

namespace fs = std::filesystem;

const std::string kTool = VOLFARM_BINARY_DIR "/tools/farm-recolor";

struct SampleSet {
  fs::path dir;
  SampleManifest manifest;
};

// 2 rings of 3 views, 16x16, 4 curves, time steps 0 and 1; curve c of view v
// is a ramp so that every view and curve differs.
SampleSet writeSampleSet() {
  SampleSet s;
  s.dir = fs::path(testing::TempDir()) / "recolor_cli_set";
  fs::remove_all(s.dir);
  fs::create_directories(s.dir);
  JobSpec job;
  job.kind = JobKind::Samples;
  job.name = "cli";
  job.dataset.timesteps = 2;
  job.transfer.curves = 4;
  job.samples = {2, 3, 16, 16, 95, 0, 1, false, false};
  const SampleLayout l = makeSampleLayout(job, 2);
  for (int t : l.timesteps)
    for (int r = 0; r < 2; ++r) {
      PackedStrips p(4, 3, 16, 16);
      for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 4; ++c) {
          std::vector<float> map(256);
          for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x)
              map[size_t(y * 16 + x)] = float((x + 2 * y) * (c + 1) + 20 * v + 30 * r + 10 * t) / 400.0f;
          p.put(v, c, map);
        }
      for (int g = 0; g < 2; ++g)
        writeStripJpeg((s.dir / curveStripName(t, r, g, 4)).string(), p.strips()[size_t(g)], 95);
    }
  s.manifest = makeSampleManifest(job, VolumeInfo{}, l);
  writeManifests(s.dir.string(), s.manifest);
  return s;
}

struct ToolRun {
  int status;
  std::string output;
};

ToolRun runTool(const std::string& args) {
  const std::string log = testing::TempDir() + "/farm_recolor.log";
  const int rc = std::system((kTool + " " + args + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

TEST(FarmRecolor, RecoloursTheViewTheManifestPlaces) {
  const SampleSet s = writeSampleSet();
  const std::string out = (s.dir / "view.png").string();
  const ToolRun r = runTool((s.dir / "manifest.json").string() +
                    " --time 1 --ring 1 --view 2 --color 0=#ff0000 --alpha 0=1 --color 3=#0000ff --alpha 3=0.5 -o " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const ImageRGB8 got = readPng(out);
  const ManifestRing& ring = s.manifest.ring(1);
  std::vector<ImageRGB8> strips;
  for (const std::string& f : ring.files[1].curveGroups) strips.push_back(decodeJpeg((s.dir / f).string()));
  const std::vector<Color> colors = {{1, 0, 0}, {0, 1, 0}, {1, 1, 1}, {0, 0, 1}};
  const ImageRGB8 expected = recolorView(strips, ring.views[2], colors, {1, 0, 0, 0.5f});
  ASSERT_EQ(got.width, 16);
  ASSERT_EQ(got.height, 16);
  EXPECT_EQ(got.rgb, expected.rgb);
  // And it is not some other view.
  EXPECT_NE(recolorView(strips, ring.views[1], colors, {1, 0, 0, 0.5f}).rgb, got.rgb);
}

TEST(FarmRecolor, BadInputGetsAClearError) {
  const SampleSet s = writeSampleSet();
  const std::string m = (s.dir / "manifest.json").string(), out = (s.dir / "x.png").string();
  ToolRun r = runTool(m + " --ring 1 --view 3 -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("ring 1 has views 0..2, not 3"), std::string::npos) << r.output;
  r = runTool(m + " --time 5 -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("no time step 5"), std::string::npos) << r.output;
  r = runTool(m + " --color 7=#ffffff -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("curve must be 0..3"), std::string::npos) << r.output;
  r = runTool(m + " --color 1=red -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("#rrggbb"), std::string::npos) << r.output;
  r = runTool(m + " --alpha 1=-2 -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("opacity must be a number >= 0"), std::string::npos) << r.output;
  fs::remove(s.dir / curveStripName(0, 0, 1, 4));
  r = runTool(m + " -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find(curveStripName(0, 0, 1, 4)), std::string::npos) << r.output;
  r = runTool((s.dir / "nothing.json").string() + " -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("nothing.xml: no such file"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace farm
