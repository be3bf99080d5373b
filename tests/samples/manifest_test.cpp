// The manifest: manifest.json reads back what was written (the one reader of
// farm-recolor and the assembly), it is valid and escaped JSON for any other
// reader, sets written before the one-manifest change still read, and a bad
// manifest gets a clear error naming the field.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "farm/samples/manifest.h"
#include "farm/samples/map_coding.h"
#include "tests/scratch_dir.h"

namespace farm {
namespace {

namespace fs = std::filesystem;

JobSpec richJob() {
  JobSpec job;
  job.kind = JobKind::Samples;
  job.name = "odd \"name\" <&> \\ tab\t nl\n ünï";
  job.dataset.source = DatasetSource::TaylorGreen;
  job.dataset.timesteps = 4;
  job.samples.zenithSteps = 3;
  job.samples.azimuthSteps = 7;
  job.samples.width = 40;
  job.samples.height = 30;
  job.samples.jpegQuality = 77;
  job.samples.firstTimestep = 1;
  job.samples.lastTimestep = 3;
  job.samples.poleAware = true;
  job.samples.depth = true;
  job.transfer.curves = 5;
  job.transfer.sigma = 0.05f;
  Keyframe k;
  k.ranges = {{0, {1, 0, 0}, 0.25f}, {3, {0, 0.5f, 1}, 1}};
  job.keyframes.push_back(k);
  return job;
}

VolumeInfo someInfo() {
  VolumeInfo info;
  info.name = "taylor-green";
  info.dims = {24, 25, 26};
  info.spacing = {0.5f, 1, 2};
  info.valueMin = -0.125f;
  info.valueMax = 2;
  return info;
}

SampleManifest richManifest() {
  const JobSpec job = richJob();
  return makeSampleManifest(job, someInfo(), makeSampleLayout(job, 4));
}

fs::path freshDir(const std::string& name) { return farmtest::freshScratchFolder(name); }

TEST(Manifest, RoundTrips) {
  const SampleManifest m = richManifest();
  const fs::path dir = freshDir("manifest_roundtrip");
  writeManifest(dir.string(), m);
  EXPECT_FALSE(fs::exists(dir / "manifest.xml"));  // the XML twin is gone
  for (const std::string& given : {(dir / "manifest.json").string(), dir.string()}) {
    const SampleManifest r = readManifest(given);
    EXPECT_EQ(r.job, m.job);
    EXPECT_EQ(r.datasetName, m.datasetName);
    EXPECT_EQ(r.datasetSource, "gen:taylor-green");
    EXPECT_EQ(r.dims, m.dims);
    EXPECT_EQ(r.spacing.x, m.spacing.x);
    EXPECT_EQ(r.spacing.z, m.spacing.z);
    EXPECT_EQ(r.valueMin, m.valueMin);
    EXPECT_EQ(r.valueMax, m.valueMax);
    EXPECT_EQ(r.datasetTimesteps, 4);
    EXPECT_EQ(r.fovDegrees, m.fovDegrees);
    EXPECT_EQ(r.width, 40);
    EXPECT_EQ(r.height, 30);
    EXPECT_EQ(r.jpegQuality, 77);
    EXPECT_EQ(r.mapQuality, 77);  // above the maps' floor: the job's
    EXPECT_EQ(r.chromaSubsampling, "4:4:4");
    EXPECT_EQ(r.colorTransform, m.colorTransform);
    EXPECT_FALSE(r.colorTransform.empty());
    EXPECT_EQ(r.zenithSteps, 3);
    EXPECT_EQ(r.azimuthSteps, 7);
    EXPECT_TRUE(r.poleAware);
    EXPECT_EQ(r.views, m.views);
    EXPECT_EQ(r.pixelsPerTimestep, m.pixelsPerTimestep);
    EXPECT_EQ(r.fullLayoutPixels, m.fullLayoutPixels);
    EXPECT_EQ(r.curves, 5);
    EXPECT_EQ(r.sigma, 0.05f);
    EXPECT_EQ(r.centres, m.centres);
    EXPECT_EQ(r.timesteps, (std::vector<int>{1, 2, 3}));
    EXPECT_TRUE(r.colorStrips);
    ASSERT_EQ(r.colorRanges.size(), 5u);
    EXPECT_EQ(r.colorRanges[3].color.toHex(), "#0080ff");
    EXPECT_EQ(r.colorRanges[0].alpha, 0.25f);
    EXPECT_EQ(r.colorRanges[1].alpha, 0.0f);  // not in the keyframe: hidden
    EXPECT_TRUE(r.depthLayers);
    ASSERT_EQ(r.rings.size(), m.rings.size());
    for (size_t i = 0; i < m.rings.size(); ++i) {
      const ManifestRing &a = m.rings[i], &b = r.rings[i];
      EXPECT_EQ(b.index, a.index);
      EXPECT_EQ(b.zenith, a.zenith);
      EXPECT_EQ(b.azimuths, a.azimuths);
      ASSERT_EQ(b.views.size(), a.views.size());
      for (size_t v = 0; v < a.views.size(); ++v) EXPECT_EQ(b.views[v], a.views[v]);
      EXPECT_EQ(b.stripWidth, a.stripWidth);
      EXPECT_EQ(b.stripHeight, a.stripHeight);
      ASSERT_EQ(b.files.size(), 3u);
      for (size_t t = 0; t < a.files.size(); ++t) {
        EXPECT_EQ(b.files[t].timestep, a.files[t].timestep);
        EXPECT_EQ(b.files[t].curveGroups, a.files[t].curveGroups);
        EXPECT_EQ(b.files[t].color, a.files[t].color);
        EXPECT_EQ(b.files[t].depth, a.files[t].depth);
        EXPECT_EQ(b.files[t].layers, a.files[t].layers);
      }
    }
    EXPECT_EQ(r.ring(2).files[1].curveGroups[1], "t0002_ring2_curves3-4.jpg");
    // Version 2: optical-depth maps at peak 0.5, five kinds of layer per channel group.
    EXPECT_EQ(r.version, 2);
    EXPECT_TRUE(r.opticalDepthMaps);
    EXPECT_EQ(r.peakOpacity, 0.5f);
    EXPECT_EQ(r.tau0, m.tau0);
    EXPECT_EQ(r.tauMax, m.tauMax);
    EXPECT_EQ(r.runOpacity, m.runOpacity);
    ASSERT_EQ(r.ring(2).files[1].layers.size(), 5u);
    EXPECT_EQ(r.ring(2).files[1].layers[2][1], "t0002_ring2_rest-depth_curves3-4.jpg");
    EXPECT_TRUE(r.ring(2).files[1].depth.empty());
    EXPECT_EQ(r.timestepSlot(3), 2);
    EXPECT_THROW(r.timestepSlot(0), std::out_of_range);
  }
}

TEST(Manifest, SaysWhatTheValuesAndStepsMean) {
  JobSpec job = richJob();
  job.dataset.units = "1/s";
  job.dataset.timePerStep = 0.25;
  job.dataset.timeStart = -1;
  job.dataset.timeUnits = "µs";
  const SampleManifest m = makeSampleManifest(job, someInfo(), makeSampleLayout(job, 4));
  const std::string json = manifestJson(m);
  EXPECT_NE(json.find("\"transferAxis\": [\n      -0.125,\n      2.0\n    ]"), std::string::npos) << json.substr(0, 1500);
  const SampleManifest r = parseManifestJson(json, "mem.json");
  EXPECT_EQ(r.variable, "vorticity magnitude");
  EXPECT_EQ(r.units, "1/s");
  EXPECT_EQ(r.axisMin, -0.125f);
  EXPECT_EQ(r.axisMax, 2.0f);
  EXPECT_TRUE(r.hasTime);
  EXPECT_EQ(r.timeStart, -1);
  EXPECT_EQ(r.timePerStep, 0.25);
  EXPECT_EQ(r.timeUnits, "µs");

  // Not given: null, and read back as not given.
  const SampleManifest bare = parseManifestJson(manifestJson(richManifest()), "bare.json");
  EXPECT_EQ(bare.units, "");
  EXPECT_FALSE(bare.hasTime);
  EXPECT_NE(manifestJson(richManifest()).find("\"time\": null"), std::string::npos);

  // A vdb's variable is its grid; a flat range's axis is the renderer's widened one.
  JobSpec vdb = richJob();
  vdb.dataset.source = DatasetSource::Vdb;
  VolumeInfo mask = someInfo();
  mask.name = "mask.vdb:labels";
  mask.valueMin = mask.valueMax = 3;
  mask.background = 0;
  const SampleManifest f = makeSampleManifest(vdb, mask, makeSampleLayout(vdb, 4));
  EXPECT_EQ(f.variable, "labels");
  EXPECT_FLOAT_EQ(f.axisMin, 1.5f);  // 3 at x = 1/2, the background 0 at x = -1/2
  EXPECT_FLOAT_EQ(f.axisMax, 4.5f);
  EXPECT_FLOAT_EQ(mask.normalise(3), 0.5f);
}

TEST(Manifest, TheMapsTakeAtLeastQuality70) {
  // The optical-depth maps' JPEG errors are what the preview amplifies most
  // (map_coding.h mapJpegQuality; explorer.fidelity_test's shells miss the
  // goal with maps at the default 60).
  JobSpec job = richJob();
  job.samples.jpegQuality = 60;  // the default
  const SampleManifest m = makeSampleManifest(job, someInfo(), makeSampleLayout(job, 4));
  const fs::path dir = freshDir("manifest_map_quality");
  writeManifest(dir.string(), m);
  const SampleManifest r = readManifest(dir.string());
  EXPECT_EQ(r.jpegQuality, 60);
  EXPECT_EQ(r.mapQuality, 70);
  EXPECT_EQ(mapJpegQuality(90), 90);
}

TEST(Manifest, StringsAreEscaped) {
  SampleManifest m = richManifest();
  m.job = std::string("a\"b\\c\n\t\x01 ü/<>", 14);
  const SampleManifest r = parseManifestJson(manifestJson(m), "mem.json");
  EXPECT_EQ(r.job, m.job);
  EXPECT_NE(manifestJson(m).find("\\u0001"), std::string::npos);
}

TEST(Manifest, NumbersAreTheShortestDecimals) {
  const std::string json = manifestJson(richManifest());
  EXPECT_NE(json.find("\"sigma\": 0.05,"), std::string::npos) << json.substr(0, 2000);
  EXPECT_NE(json.find("\"zenith\": 30.0,"), std::string::npos);
  EXPECT_EQ(json.find("0.0500000"), std::string::npos);
}

TEST(Manifest, ASetWrittenBeforeTheOneManifestStillReads) {
  // tests/data/samples/set-before-one-manifest: written by the hand-made JSON
  // writer (with its manifest.xml twin), a 4-curve pole-aware set with colour
  // strips and depth layers; its manifest.json is read, given the file, the
  // folder, or the old twin's name.
  const std::string set = std::string(VOLFARM_TEST_DATA) + "/samples/set-before-one-manifest";
  for (const std::string& given : {set, set + "/manifest.json", set + "/manifest.xml"}) {
    const SampleManifest r = readManifest(given);
    EXPECT_EQ(r.job, "before-one-manifest");
    EXPECT_EQ(r.datasetSource, "gen:taylor-green");
    EXPECT_EQ(r.datasetGrid, "");  // not written then
    EXPECT_EQ(r.mapQuality, r.jpegQuality);  // nor the maps' own quality: they had the strips'
    EXPECT_EQ(r.curves, 4);
    EXPECT_EQ(r.timesteps, (std::vector<int>{0, 1}));
    EXPECT_TRUE(r.poleAware);
    EXPECT_TRUE(r.depthLayers);
    ASSERT_EQ(r.rings.size(), 2u);
    EXPECT_EQ(r.rings[1].azimuths, (std::vector<float>{0, 180}));
    EXPECT_EQ(r.rings[1].files[1].depth[3], "t0001_ring1_depth_curve3.png");
    EXPECT_EQ(r.colorRanges[3].color.toHex(), "#e4572e");
    // Version 1: opacity maps at peak 1, one 16-bit depth per curve.
    EXPECT_EQ(r.version, 1);
    EXPECT_FALSE(r.opticalDepthMaps);
    EXPECT_EQ(r.peakOpacity, 1.0f);
    EXPECT_TRUE(r.rings[1].files[1].layers.empty());
    // Written again (a merge of such sets), it stays version 1 and reads the same.
    const SampleManifest again = parseManifestJson(manifestJson(r), "again.json");
    EXPECT_EQ(again.version, 1);
    EXPECT_EQ(again.rings[1].files[1].depth, r.rings[1].files[1].depth);
    EXPECT_EQ(manifestJson(again), manifestJson(r));
    // What it did not say then: no variable, the axis from the value range, no physical time.
    EXPECT_EQ(r.variable, "");
    EXPECT_EQ(r.axisMin, r.valueMin);
    EXPECT_EQ(r.axisMax, r.valueMax);
    EXPECT_FALSE(r.hasTime);
  }
}

TEST(Manifest, JsonIsValidForAnotherReader) {
  if (std::system("python3 -c 'import json' > /dev/null 2>&1") != 0) GTEST_SKIP() << "no python3 to validate JSON";
  const SampleManifest m = richManifest();
  const fs::path dir = freshDir("manifest_json");
  writeManifest(dir.string(), m);
  // Checks a few fields through an independent JSON parser.
  const std::string check =
      "python3 -c \"import json,sys; m=json.load(open(sys.argv[1], encoding='utf-8')); "
      "assert m['job'] == 'odd \\\"name\\\" <&> \\\\\\\\ tab\\t nl\\n ünï', repr(m['job']); "
      "assert m['curves']['list'][4]['group'] == 1 and m['curves']['list'][4]['channel'] == 'g'; "
      "assert m['rings'][2]['files'][1]['curveGroups'][1] == 't0002_ring2_curves3-4.jpg'; "
      "assert m['rings'][0]['views'][1]['x'] == 40; "
      "assert m['layout']['poleAware'] is True and m['timesteps'] == [1,2,3]; "
      "assert m['colorStrips']['ranges'][3]['color'] == '#0080ff'; "
      "assert len(m['rings'][1]['files'][0]['layers']['run-depth']) == 2; "
      "assert m['depthLayers']['kinds'][4] == 'colour-down' and m['curves']['peakOpacity'] == 0.5; "
      "assert m['curves']['list'][0]['defaultColor'].startswith('#')\" " +
      (dir / "manifest.json").string();
  EXPECT_EQ(std::system(check.c_str()), 0) << check;
}

TEST(Manifest, BadManifestsNameTheFileAndTheField) {
  const fs::path dir = freshDir("manifest_bad");
  const std::string file = (dir / "manifest.json").string();
  auto error = [&](const std::string& text) -> std::string {
    std::ofstream(file, std::ios::trunc) << text;
    try {
      readManifest(dir.string());
    } catch (const ManifestError& e) {
      return e.what();
    }
    return "no error";
  };
  try {
    readManifest(file);
    FAIL();
  } catch (const ManifestError& e) {
    EXPECT_NE(std::string(e.what()).find(file + ": no such file"), std::string::npos) << e.what();
  }
  EXPECT_NE(error("{\"format\": ").find(file + ": not valid JSON at byte"), std::string::npos);
  EXPECT_NE(error("[1, 2]").find("not a JSON object"), std::string::npos);
  EXPECT_NE(error("{\"format\": \"other\"}").find("format: must be \"volfarm-samples\""), std::string::npos);
  const std::string good = manifestJson(richManifest());
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return error(t.replace(at, from.size(), to));
  };
  EXPECT_NE(edited("\"version\": 2", "\"version\": 7").find("version: 7, this reader knows 1 to 2"), std::string::npos);
  std::string l = edited("\"t0002_ring2_run-share_curves0-2.jpg\",", "");
  EXPECT_NE(l.find("rings[2].files[1].layers.run-share: lists 1 files, 5 curves need 2"), std::string::npos) << l;
  l = edited("\"tau0\": 0.02", "\"tau0\": 0");
  EXPECT_NE(l.find("curves.opticalDepthCode: needs 0 < tau0 < tauMax"), std::string::npos) << l;
  std::string e = edited("\"azimuth\": 0.0,", "");
  EXPECT_NE(e.find("rings[0].views[0].azimuth: missing"), std::string::npos) << e;
  e = edited("\"x\": 40,\n          \"y\": 0,\n          \"width\": 40", "\"x\": 40,\n          \"y\": 0,\n          \"width\": 40.5");
  EXPECT_NE(e.find("rings[0].views[1].width: must be a whole number"), std::string::npos) << e;
  e = edited("\"x\": 40", "\"x\": 400");
  EXPECT_NE(e.find("rings[0].views[1]: [400,0 .. 440,30) lies outside its 120x30 strip"), std::string::npos) << e;
  e = edited("\"t0002_ring2_curves3-4.jpg\"", "\"../../etc/passwd\"");
  EXPECT_NE(e.find("rings[2].files[1]: file name '../../etc/passwd' must be a plain name"), std::string::npos) << e;
  e = edited("\"poleAware\": true", "\"poleAware\": \"yes\"");
  EXPECT_NE(e.find("layout.poleAware: must be true or false"), std::string::npos) << e;
  e = edited("\"transferAxis\": [\n      -0.125,", "\"transferAxis\": [\n      7,");
  EXPECT_NE(e.find("variable.transferAxis: must rise"), std::string::npos) << e;
  e = edited("\"timestep\": 2", "\"timestep\": 5");
  EXPECT_NE(e.find("rings[0].files[1].timestep: must be 2"), std::string::npos) << e;
}

}  // namespace
}  // namespace farm
