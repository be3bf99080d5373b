// farm-recolor end to end on a small synthetic sample set: it recolours the
// view the manifest places, exactly as recolorView does, and explains bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "farm/image/image_io.h"
#include "farm/samples/manifest.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/samples/strip_packing.h"
#include "farm/transfer/transfer_function.h"
#include "tests/scratch_dir.h"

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
  s.dir = farmtest::freshScratchFolder("recolor_cli_set");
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
  writeManifest(s.dir.string(), s.manifest);
  return s;
}

struct ToolRun {
  int status;
  std::string output;
};

ToolRun runTool(const std::string& args) {
  const std::string log = (farmtest::processScratchDir() / "farm_recolor.log").string();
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
  // Curves 1 and 2 have no --color: the palette's, which colour curve 0's and
  // 3's material between the nodes (recolor.h's colour moments).
  const std::vector<Color> colors = {{1, 0, 0}, defaultCurveColor(1, 4), defaultCurveColor(2, 4), {0, 0, 1}};
  const RingStrips rs{strips, {}, {}};
  const ImageRGB8 expected = recolorView(s.manifest, rs, ring.views[2], colors, {1, 0, 0, 0.5f}, RecolorBlend::Mix);
  ASSERT_EQ(got.width, 16);
  ASSERT_EQ(got.height, 16);
  EXPECT_EQ(got.rgb, expected.rgb);
  // And it is not some other view.
  EXPECT_NE(recolorView(s.manifest, rs, ring.views[1], colors, {1, 0, 0, 0.5f}, RecolorBlend::Mix).rgb, got.rgb);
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
  EXPECT_NE(r.output.find("nothing.json: no such file"), std::string::npos) << r.output;
  r = runTool(m + " --blend depth -o " + out);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("this set has no depth layers"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// tests/data/samples/set-before-one-manifest was written before manifest.xml
// went (manifest version 1: opacity maps at peak 1, one 16-bit depth PNG per
// curve). Today's farm-recolor reads it and recolours it as recolorView does
// from what it holds, in depth order by default; the thesis's weighted
// formula it was recoloured with then (its -recolor-t1-r1-v1.png) is gone, so
// the mix differs from that picture but shows the same subranges where they are.
TEST(FarmRecolor, ASetWrittenBeforeTheOneManifestStillRecolours) {
  const std::string set = std::string(VOLFARM_TEST_DATA) + "/samples/set-before-one-manifest";
  const std::string settings = " --time 1 --ring 1 --view 1 --color 1=#ff8000 --alpha 1=1 --alpha 3=0.5 --alpha 0=0.25";
  const fs::path dir = farmtest::freshScratchFolder("old_set");
  const std::string out = (dir / "weighted.png").string(), depth = (dir / "depth.png").string();
  ToolRun r = runTool(set + settings + " --blend weighted -o " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  r = runTool(set + settings + " -o " + depth);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("subranges in depth order"), std::string::npos) << r.output;
  const SampleManifest m = readManifest(set);
  EXPECT_EQ(m.version, 1);
  EXPECT_FALSE(m.opticalDepthMaps);
  EXPECT_EQ(m.peakOpacity, 1.0f);
  const ManifestRing& ring = m.ring(1);
  const RingStrips strips = readRingStrips(m, set, ring, 1);
  ASSERT_EQ(strips.depth16.size(), 4u);
  std::vector<Color> colors;
  for (int i = 0; i < 4; ++i) colors.push_back(defaultCurveColor(i, 4));
  Color::fromHex("#ff8000", colors[1]);
  const std::vector<float> alphas = {0.25f, 1, 0, 0.5f};
  const ImageRGB8 mixed = readPng(out), ordered = readPng(depth);
  EXPECT_EQ(mixed.rgb, recolorView(m, strips, ring.views[1], colors, alphas, RecolorBlend::Mix).rgb);
  EXPECT_EQ(ordered.rgb, recolorView(m, strips, ring.views[1], colors, alphas, RecolorBlend::DepthOrder).rgb);
  // The thesis's picture of then: where it is lit, so are today's.
  const ImageRGB8 then = readPng(set + "-recolor-t1-r1-v1.png");
  size_t lit = 0, litToo = 0;
  for (size_t p = 0; p < then.rgb.size(); p += 3)
    if (then.rgb[p] + then.rgb[p + 1] + then.rgb[p + 2] > 60) {
      ++lit;
      litToo += mixed.rgb[p] + mixed.rgb[p + 1] + mixed.rgb[p + 2] > 20;
    }
  std::printf("lit then: %zu of the view's 8 x 8 pixels, lit today too: %zu\n", lit, litToo);
  EXPECT_EQ(lit, 24u);  // the stored picture's: the check is not empty
  EXPECT_EQ(litToo, lit);
  // Opacity acts on old sets too: every opacity a tenth, a fainter picture.
  const ImageRGB8 faint = recolorView(m, strips, ring.views[1], colors, {0.025f, 0.1f, 0, 0.05f}, RecolorBlend::Mix);
  double sum = 0, sumFaint = 0;
  for (size_t i = 0; i < faint.rgb.size(); ++i) sum += mixed.rgb[i], sumFaint += faint.rgb[i];
  EXPECT_LT(sumFaint, 0.5 * sum);
}

// The thesis's figure 6.10: without depth, a mix blends the colours of
// subranges that lie behind one another. Nested shells (curve 2 the
// outermost, opaque) seen from outside: a direct render shows the outer
// shell's colour; the recolour in depth order shows the same colour where
// the direct render does, the weighted one mixes them to grey.
TEST(FarmRecolor, DepthOrderShowsTheFrontSubrangeAsADirectRenderDoes) {
  const fs::path dir = farmtest::freshScratchFolder("recolor_depth_order");
  const std::string render = VOLFARM_BINARY_DIR "/worker/farm-render";
  const std::string ranges =
      R"(<range index="0" color="#ff0000" alpha="1"/><range index="1" color="#00ff00" alpha="1"/>)"
      R"(<range index="2" color="#0000ff" alpha="1"/>)";
  std::ofstream(dir / "samples.xml") << R"(<job kind="samples" name="shells">
  <dataset source="gen:sphere-shells" resolution="48"/>
  <transfer curves="3" sigma="0.04"/>
  <samples zenith-steps="1" azimuth-steps="1" width="96" height="96" jpeg-quality="95" depth="true"/>
</job>)";
  std::ofstream(dir / "direct.xml") << R"(<job kind="image" name="direct">
  <dataset source="gen:sphere-shells" resolution="48"/>
  <transfer curves="3" sigma="0.04"/>
  <image width="96" height="96"/>
  <keyframe azimuth="0" zenith="90">)" << ranges << R"(</keyframe>
</job>)";
  for (const auto& [job, out] : {std::pair<std::string, std::string>{"samples.xml", "set"}, {"direct.xml", "direct.png"}}) {
    const std::string cmd = render + " " + (dir / job).string() + " -o " + (dir / out).string() + " > " +
                            (dir / "render.log").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const std::string colours = " --color 0=#ff0000 --color 1=#00ff00 --color 2=#0000ff --alpha 0=1 --alpha 1=1 --alpha 2=1";
  const std::string set = (dir / "set").string();
  ASSERT_EQ(runTool(set + colours + " --blend weighted -o " + (dir / "weighted.png").string()).status, 0);
  ASSERT_EQ(runTool(set + colours + " -o " + (dir / "depth.png").string()).status, 0);
  const ImageRGB8 direct = readPng((dir / "direct.png").string());
  // Which subrange's colour a pixel shows: its largest channel. The shells are
  // thin and finely sampled, so pixel-exact errors mostly measure aliasing;
  // the dominant colour is what figure 6.10 gets wrong.
  auto dominant = [](const ImageRGB8& img, size_t p) {
    const uint8_t* c = &img.rgb[p];
    return c[0] >= c[1] && c[0] >= c[2] ? 0 : (c[1] >= c[2] ? 1 : 2);
  };
  auto agreement = [&](const ImageRGB8& img) {
    size_t same = 0, n = 0;
    for (size_t p = 0; p < direct.rgb.size(); p += 3) {
      if (direct.rgb[p] + direct.rgb[p + 1] + direct.rgb[p + 2] < 96) continue;  // background and faint edges
      same += dominant(direct, p) == dominant(img, p);
      ++n;
    }
    return n ? double(same) / double(n) : 0.0;
  };
  const double weighted = agreement(readPng((dir / "weighted.png").string()));
  const double depth = agreement(readPng((dir / "depth.png").string()));
  std::printf("pixels showing the direct render's dominant colour: depth order %.1f%%, weighted %.1f%%\n",
              100 * depth, 100 * weighted);
  // Measured: 69.8 % against 42.2 % (71.0 % from a set at JPEG quality 100,
  // so not JPEG's error). Version 1 reached 75 %: here the three curves meet
  // as films within one voxel at the outer shell's edge (the trilinear ramp
  // from 0 to 1 crosses every curve), which the 8-bit depth codes of version 2
  // (a third of a voxel at this size) order less surely than version 1's
  // 16-bit lossless depths did (docs/explorer.md "Fidelity", sphere-shells).
  EXPECT_GT(depth, 0.65);
  EXPECT_GT(depth, weighted + 0.25);
}

}  // namespace
}  // namespace farm
