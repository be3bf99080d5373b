// A small samples job on 2 ranks: 3 rings x 6 views of 32x32, 4 curves, 2 time
// steps of gen:taylor-green at resolution 24. Checks the files, the manifest
// and the refusals. Every rank runs every test (runSamplesJob is collective).
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdio>
#include <filesystem>
#include <set>

#include "farm/image/image_io.h"
#include "farm/job/job_parser.h"
#include "farm/samples/manifest.h"
#include "farm/samples/sample_layout.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/volume/generators.h"
#include "worker/jobs/samples_job.h"

namespace {

namespace fs = std::filesystem;

int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

std::string jobXml(const std::string& samplesExtra, bool keyframe) {
  return R"(<job kind="samples" name="tg-small">
  <dataset source="gen:taylor-green" resolution="24" timesteps="2"/>
  <transfer curves="4" sigma="0.06"/>
  <samples zenith-steps="3" azimuth-steps="6" width="32" height="32" jpeg-quality="80" )" + samplesExtra + R"(/>
)" + (keyframe ? R"(  <keyframe><range index="1" color="#ff8000" alpha="0.5"/><range index="3" color="#2040ff" alpha="1"/></keyframe>
)" : "") + "</job>\n";
}

struct Ran {
  int status;
  fs::path out;
};

// Runs the job into a fresh folder (the same path on every rank).
Ran runJob(const std::string& xml, const std::string& name, bool fresh = true) {
  const fs::path out = fs::path(testing::TempDir()) / "samples_mpi" / name;
  if (fresh && worldRank() == 0) fs::remove_all(out);
  MPI_Barrier(MPI_COMM_WORLD);
  const farm::JobSpec job = farm::parseJobString(xml, name + ".xml", ".");
  std::shared_ptr<const farm::VolumeSource> source = farm::makeGenerator(job.dataset);
  return {worker::runSamplesJob(job, out.string(), source), out};
}

std::set<std::string> filesIn(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

TEST(SamplesJob, WritesEveryStripAndAManifestThatFindsThem) {
  const Ran r = runJob(jobXml(R"(depth="false")", true), "full");
  ASSERT_EQ(r.status, 0);
  const farm::SampleManifest m = farm::readManifest(r.out.string());
  // 2 time steps x 3 rings x (2 curve groups + 1 colour strip) + the manifest.
  std::set<std::string> expected = {"manifest.json"};
  for (int t = 0; t < 2; ++t)
    for (int ring = 0; ring < 3; ++ring) {
      expected.insert(farm::curveStripName(t, ring, 0, 4));
      expected.insert(farm::curveStripName(t, ring, 1, 4));
      expected.insert(farm::colorStripName(t, ring));
    }
  EXPECT_EQ(filesIn(r.out), expected);
  EXPECT_EQ(m.timesteps, (std::vector<int>{0, 1}));
  EXPECT_EQ(m.curves, 4);
  EXPECT_EQ(m.views, 18);
  EXPECT_EQ(m.jpegQuality, 80);
  EXPECT_EQ(m.mapQuality, 80);
  EXPECT_EQ(m.dims, (farm::Vec3i{24, 24, 24}));
  ASSERT_EQ(m.rings.size(), 3u);
  EXPECT_FLOAT_EQ(m.rings[0].zenith, 30);
  EXPECT_FLOAT_EQ(m.rings[1].zenith, 90);
  ASSERT_TRUE(m.colorStrips);
  EXPECT_EQ(m.colorRanges[3].color.toHex(), "#2040ff");
  for (const farm::ManifestRing& ring : m.rings)
    for (const farm::ManifestFiles& f : ring.files) {
      std::vector<std::string> all = f.curveGroups;
      all.push_back(f.color);
      for (const std::string& name : all) {
        const farm::ImageRGB8 img = farm::decodeJpeg((r.out / name).string());
        EXPECT_EQ(img.width, ring.stripWidth) << name;
        EXPECT_EQ(img.height, ring.stripHeight) << name;
        EXPECT_EQ(img.width, 6 * 32) << name;
        size_t lit = 0;
        for (uint8_t b : img.rgb) lit += b > 8;
        EXPECT_GT(lit, 0u) << name << " is black";
      }
      // Curve 3 sits alone in group 1 (R): its G and B channels are empty, up
      // to JPEG's chroma crosstalk with the YCbCr fallback (packed_jpeg.h):
      // measured at quality 80, RGB strips: 0; YCbCr: mean 2.1-2.6, max 33-49.
      const farm::ImageRGB8 g1 = farm::decodeJpeg((r.out / f.curveGroups[1]).string());
      double sumGB = 0;
      for (size_t i = 0; i < g1.rgb.size(); i += 3) sumGB += g1.rgb[i + 1] + g1.rgb[i + 2];
      const double meanGB = sumGB / double(2 * g1.rgb.size() / 3);
      std::printf("%s: mean leak into the empty G, B channels %.2f\n", f.curveGroups[1].c_str(), meanGB);
      EXPECT_LT(meanGB, 0.05) << f.curveGroups[1];
    }
  // No staging folder is left beside the output.
  if (worldRank() == 0) {
    for (const auto& e : fs::directory_iterator(r.out.parent_path()))
      EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  }
}

TEST(SamplesJob, PoleAwareWritesFewerViews) {
  const Ran r = runJob(jobXml(R"(pole-aware="true" depth="false")", false), "pole");
  ASSERT_EQ(r.status, 0);
  const farm::SampleManifest m = farm::readManifest(r.out.string());
  // round(6 sin 30) = 3, 6, 3.
  ASSERT_EQ(m.rings.size(), 3u);
  EXPECT_EQ(m.rings[0].views.size(), 3u);
  EXPECT_EQ(m.rings[1].views.size(), 6u);
  EXPECT_EQ(m.rings[2].views.size(), 3u);
  EXPECT_EQ(m.pixelsPerTimestep, 12 * 32 * 32);
  EXPECT_EQ(m.fullLayoutPixels, 18 * 32 * 32);
  EXPECT_FALSE(m.colorStrips);
  EXPECT_EQ(filesIn(r.out).size(), 2u * 3 * 2 + 1);  // + manifest.json
  EXPECT_EQ(farm::decodeJpeg((r.out / m.rings[0].files[1].curveGroups[0]).string()).width, 3 * 32);
}

TEST(SamplesJob, RefusesANonEmptyFolderAndLeavesItAlone) {
  const Ran first = runJob(jobXml("", false), "again");
  ASSERT_EQ(first.status, 0);
  const std::set<std::string> before = filesIn(first.out);
  const Ran second = runJob(jobXml(R"(pole-aware="true")", false), "again", false);
  EXPECT_EQ(second.status, 2);
  EXPECT_EQ(filesIn(second.out), before);
}

// Depth layers are on by default: five kinds of strip per channel group.
TEST(SamplesJob, WritesTheDepthLayersByDefault) {
  const Ran r = runJob(jobXml("", false), "depth");
  ASSERT_EQ(r.status, 0);
  std::set<std::string> expected = {"manifest.json"};
  for (int t = 0; t < 2; ++t)
    for (int ring = 0; ring < 3; ++ring)
      for (int g = 0; g < 2; ++g) {
        expected.insert(farm::curveStripName(t, ring, g, 4));
        for (const char* kind : {"run-share", "run-depth", "rest-depth", "colour-up", "colour-down"})
          expected.insert(farm::layerStripName(t, ring, kind, g, 4));
      }
  EXPECT_EQ(filesIn(r.out), expected);
  const farm::SampleManifest m = farm::readManifest(r.out.string());
  EXPECT_TRUE(m.depthLayers);
  std::set<std::string> listed = {"manifest.json"};
  for (const farm::ManifestRing& ring : m.rings)
    for (const farm::ManifestFiles& f : ring.files)
      for (const std::string& name : f.allFiles()) listed.insert(name);
  EXPECT_EQ(listed, expected);
  // The middle ring's layers see the volume: depths inside (0, 1), some material in a run.
  const farm::ImageRGB8 depth = farm::decodeJpeg((r.out / m.rings[1].files[0].layers[1][0]).string());
  const farm::ImageRGB8 share = farm::decodeJpeg((r.out / m.rings[1].files[0].layers[0][0]).string());
  size_t inside = 0, inRun = 0;
  for (size_t i = 0; i < depth.rgb.size(); ++i) inside += depth.rgb[i] > 20 && depth.rgb[i] < 235, inRun += share.rgb[i] > 128;
  EXPECT_GT(inside, depth.rgb.size() / 2);
  EXPECT_GT(inRun, 0u);
}

}  // namespace
