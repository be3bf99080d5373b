// The contract of accuracy on request through farm-render, as a user runs it
// (docs/accuracy.md): a target met by the output (measured against the
// converged render of the same job), the statistics line, the manifest's and
// the video's figures (also per chunk of a joined video), --estimate --json,
// and the refusal of a target no setting reaches, before any output.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "../farm_render_run.h"
#include "farm/accuracy/estimate_report.h"
#include "farm/accuracy/image_error.h"
#include "farm/accuracy/local_pilot.h"
#include "farm/assembly/job_video.h"
#include "farm/image/image_io.h"
#include "farm/job/job_parser.h"
#include "farm/render/frame_setup.h"
#include "farm/samples/manifest.h"
#include "farm/video/video_probe.h"
#include "farm/volume/generators.h"

using namespace farm;
using farmtest::runFarmRender;

namespace {

const std::regex kLine(
    R"(estimated psnr ([0-9.]+|inf) dB \(target ([0-9.]+|none); step ([0-9.]+)(-[0-9.]+)?, classification (point|preintegrated), termination ([0-9.]+|off)\))");

std::string write(const std::string& folder, const std::string& name, const std::string& text) {
  const std::string path = farmtest::scratchFile(folder, name).string();
  std::ofstream(path) << text;
  return path;
}

std::string imageJob(const std::string& quality) {
  return R"(<job kind="image" name="ml"><dataset source="gen:marschner-lobb" resolution="48"/>)" + quality +
         R"(<transfer curves="6" sigma="0.025"/><image width="128" height="128" format="raw"/>
  <keyframe azimuth="30" zenith="50" zoom="1.1"><range index="2" color="#3a7bd5" alpha="0.15"/>
  <range index="3" color="#f4a261" alpha="0.9"/></keyframe></job>)";
}

ChannelImage readRaw(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0;
  in >> magic >> w >> h;
  in.get();
  PartialImage img = PartialImage::full(w, h);
  in.read(reinterpret_cast<char*>(img.pixels().data()), std::streamsize(sizeof(RGBA) * img.pixels().size()));
  return colourChannels(img, {0, 0, 0});
}

TEST(AccuracyCli, TargetIsMetAndTheStatisticsSaySo) {
  const std::string job = write("image", "ml.xml", imageJob(R"(<quality target-psnr="40"/>)"));
  const std::string out = farmtest::scratchFile("image", "ml.raw").string();
  const farmtest::CliRun r = runFarmRender(job + " -o " + out);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, kLine)) << r.output;
  EXPECT_EQ(m[2], "40");
  EXPECT_NE(r.output.find("accuracy: pilot "), std::string::npos) << r.output;
  // The output against the converged render of the same job, measured here.
  const JobSpec spec = parseJobFile(job);
  const BrickVolumePtr volume = makeGenerator(spec.dataset)->loadAll(0);
  const LocalView view{viewOf(spec.keyframes.front()), spec.keyframes.front().ranges, 128, 128};
  const ImageError measured = imageError(readRaw(out), renderLocal(spec, *volume, view, convergedSetting()).image);
  EXPECT_GE(measured.psnr, 40 - 1) << r.output;
  EXPECT_NEAR(std::stod(m[1]), measured.psnr, 3.0) << r.output;
}

TEST(AccuracyCli, EveryOutputSaysItsErrorWithoutATargetToo) {
  const std::string job = write("plain", "ml.xml", imageJob(R"(<quality step="0.5"/>)"));
  const farmtest::CliRun r = runFarmRender(job + " -o " + farmtest::scratchFile("plain", "ml.raw").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, kLine)) << r.output;
  EXPECT_EQ(m[2], "none");
  EXPECT_EQ(m[3], "0.5");  // the job's own setting
  // estimate="false": no estimate, no line.
  const std::string off = write("plain", "off.xml", imageJob(R"(<quality estimate="false"/>)"));
  const farmtest::CliRun q = runFarmRender(off + " -o " + farmtest::scratchFile("plain", "off.raw").string());
  ASSERT_EQ(q.exitCode, 0) << q.output;
  EXPECT_FALSE(std::regex_search(q.output, m, kLine)) << q.output;
}

std::string mpirunFarmRender(const std::string& args, int ranks) {
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe --quiet -np " +
                          std::to_string(ranks) + " " + std::string(VOLFARM_BINARY_DIR) + "/worker/farm-render " + args +
                          " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  EXPECT_EQ(p ? pclose(p) : -1, 0) << out;
  return out;
}

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A still's own setting on 2 ranks (the explorer's render this view): the
// image renders before its estimate and is the image of estimate="false"
// byte for byte; the estimate (its pilot at a 16th of the side) is the same
// run after run (the image does not teach the balancer the pilot's split) and
// costs under 5 % of the output's samples (at an 8th of the side: 14 %).
TEST(AccuracyCli, AStillsEstimateFollowsItsImageAndCostsFewSamples) {
  const auto still = [](const std::string& quality) {
    return R"(<job kind="image" name="tg"><dataset source="gen:taylor-green" resolution="96"/>)" + quality +
           R"(<transfer curves="4" sigma="0.05"/><image width="512" height="512" format="raw"/>
  <keyframe azimuth="30" zenith="60"><range index="1" color="#2a6fdb" alpha="0.2"/>
  <range index="3" color="#f2c14e" alpha="0.8"/></keyframe></job>)";
  };
  const std::string on = write("still", "on.xml", still(R"(<quality step="0.5"/>)"));
  const std::string off = write("still", "off.xml", still(R"(<quality step="0.5" estimate="false"/>)"));
  const std::string a = farmtest::scratchFile("still", "a.raw").string(), b = farmtest::scratchFile("still", "b.raw").string(),
                    c = farmtest::scratchFile("still", "c.raw").string();
  const std::string first = mpirunFarmRender(on + " -o " + a, 2), second = mpirunFarmRender(on + " -o " + b, 2);
  mpirunFarmRender(off + " -o " + c, 2);
  EXPECT_EQ(fileBytes(a), fileBytes(c));
  EXPECT_EQ(fileBytes(b), fileBytes(c));
  std::smatch m1, m2;
  ASSERT_TRUE(std::regex_search(first, m1, kLine)) << first;
  ASSERT_TRUE(std::regex_search(second, m2, kLine)) << second;
  EXPECT_EQ(m1[1], m2[1]);
  const std::regex samples(R"(([0-9.]+) M samples beside the outputs' ([0-9.]+) M \(([0-9.]+) %\))");
  ASSERT_TRUE(std::regex_search(first, m1, samples)) << first;
  ASSERT_TRUE(std::regex_search(second, m2, samples)) << second;
  EXPECT_EQ(m1[1], m2[1]);
  EXPECT_LT(std::stod(m1[3]), 5.0) << first;
}

// A still of few pixels (bench_scheduler's, Taylor-Green 64^3 into 320x180):
// its own setting's pilot keeps 16 pixels on the shorter side (29x16), not
// the 32 of a job's pilot (64x36, whose stream marched 21 % of the output's
// samples): its estimate costs under 5 % of them.
TEST(AccuracyCli, AStillOfFewPixelsKeepsItsPilotSmall) {
  const std::string job = write("small-still", "tg.xml",
                                R"(<job kind="image" name="tg"><dataset source="gen:taylor-green" resolution="64"/>
  <transfer curves="4" sigma="0.05"/><image width="320" height="180" format="raw"/>
  <keyframe azimuth="51" zenith="60"><range index="1" color="#2a6fdb" alpha="0.2"/>
  <range index="3" color="#f2c14e" alpha="0.8"/></keyframe></job>)");
  const std::string out = mpirunFarmRender(job + " -o " + farmtest::scratchFile("small-still", "tg.raw").string(), 2);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, kLine)) << out;
  const std::regex samples(R"(([0-9.]+) M samples beside the outputs' ([0-9.]+) M \(([0-9.]+) %\))");
  ASSERT_TRUE(std::regex_search(out, m, samples)) << out;
  EXPECT_LT(std::stod(m[3]), 5.0) << out;
}

TEST(AccuracyCli, UnreachableTargetIsRefusedBeforeWork) {
  const std::string job = write("refuse", "ml.xml", imageJob(R"(<quality target-psnr="99"/>)"));
  const std::string out = farmtest::scratchFile("refuse", "ml.raw").string();
  const farmtest::CliRun r = runFarmRender(job + " -o " + out);
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("ml.xml:1: quality target-psnr=\"99\" is not reachable for this job: the best estimated is "),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(AccuracyCli, EstimateJsonIsTheTable) {
  const std::string job = write("estimate", "ml.xml", imageJob(R"(<quality target-psnr="45"/>)"));
  const std::string out = farmtest::scratchFile("estimate", "estimate.json").string();
  const farmtest::CliRun r = runFarmRender(job + " --estimate --json -o " + out);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);  // throws when not JSON
  EXPECT_EQ(j["format"], "volfarm-estimate");
  EXPECT_EQ(j["target"], 45);
  ASSERT_EQ(j["rows"].size(), 2 * stepLadder().size() * terminationLadder().size());
  int chosen = 0, front = 0;
  for (const nlohmann::json& row : j["rows"]) {
    for (const char* k : {"classification", "step", "termination", "psnr", "p999", "samples_per_output", "seconds"})
      EXPECT_TRUE(row.contains(k)) << k;
    chosen += row["chosen"].get<bool>();
    front += row["pareto"].get<bool>();
  }
  EXPECT_EQ(chosen, 1);
  EXPECT_GT(front, 1);
  ASSERT_TRUE(j["choice"].is_object());
  EXPECT_GE(j["choice"]["psnr"].get<double>(), 45);
  EXPECT_GT(j["pilot"]["seconds"].get<double>(), 0);
  // The text table to stdout, the choice marked.
  const farmtest::CliRun t = runFarmRender(job + " --estimate");
  ASSERT_EQ(t.exitCode, 0) << t.output;
  EXPECT_NE(t.output.find("\n> "), std::string::npos) << t.output;
  EXPECT_NE(t.output.find("target 45 dB: chosen step "), std::string::npos) << t.output;
}

TEST(AccuracyCli, SamplesManifestCarriesEachStripsError) {
  const std::string job = write("samples", "tg.xml", R"(<job kind="samples" name="tg">
  <dataset source="gen:taylor-green" resolution="32" timesteps="2"/><quality target-psnr="40"/>
  <transfer curves="3" sigma="0.08"/><samples zenith-steps="2" azimuth-steps="3" width="32" height="32"/></job>)");
  const std::string out = farmtest::scratchFile("samples", "set").string();
  const farmtest::CliRun r = runFarmRender(job + " -o " + out);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::smatch m;
  EXPECT_TRUE(std::regex_search(r.output, m, kLine)) << r.output;
  const SampleManifest manifest = readManifest(out);
  int strips = 0;
  for (const ManifestRing& ring : manifest.rings)
    for (const ManifestFiles& f : ring.files) {
      ASSERT_TRUE(f.accuracy) << "ring " << ring.index << " t " << f.timestep;
      EXPECT_TRUE(std::isfinite(f.accuracy->psnr));
      EXPECT_EQ(*f.accuracy->target, 40);
      EXPECT_GT(f.accuracy->step, 0);
      EXPECT_EQ(f.accuracy->views, int(ring.views.size()));
      ++strips;
    }
  EXPECT_EQ(strips, 4);
}

std::string videoJob(const std::string& quality) {
  return R"(<job kind="video" name="tour"><dataset source="gen:marschner-lobb" resolution="32"/>)" + quality +
         R"(<transfer curves="6" sigma="0.04"/><video width="64" height="64" fps="4" duration="1"/>
  <keyframe azimuth="0" zenith="60"/><keyframe azimuth="90" zenith="70"/></job>)";
}

std::string tagOf(const std::string& video, const std::string& key) {
  for (const auto& [k, v] : readVideoTags(video))
    if (k == key) return v;
  return "";
}

TEST(AccuracyCli, VideoMetadataCarriesTheErrorPerChunk) {
  const std::string job = write("video", "tour.xml", videoJob(R"(<quality target-psnr="38"/>)"));
  const std::string whole = farmtest::scratchFile("video", "tour.mkv").string();
  const farmtest::CliRun r = runFarmRender(job + " -o " + whole);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, kLine)) << r.output;
  const std::optional<OutputAccuracy> tag = parseAccuracyTag(tagOf(whole, kAccuracyTag));
  ASSERT_TRUE(tag) << tagOf(whole, kAccuracyTag);
  EXPECT_EQ(*tag->target, 38);
  EXPECT_EQ(tag->outputs, 1);  // frames checked: every 8th of the whole video, and a chunk's first
  EXPECT_EQ(psnrText(tag->psnr), std::string(m[1]));  // the statistics' figures
  // Two chunks (segments, as the scheduler's tasks) joined: each chunk's figures, and the worst as the video's.
  std::vector<std::string> segments;
  for (const char* frames : {"0-1", "2-3"}) {
    segments.push_back(farmtest::scratchFile("video", std::string("part-") + frames + ".mkv").string());
    const farmtest::CliRun s =
        runFarmRender(job + " -o " + segments.back() + " --frames " + frames + " --segment lossless");
    ASSERT_EQ(s.exitCode, 0) << s.output;
    EXPECT_EQ(parseAccuracyTag(tagOf(segments.back(), kAccuracyTag))->outputs, 1);  // its first frame
  }
  const std::string joined = farmtest::scratchFile("video", "joined.mkv").string();
  const std::string cmd = std::string(VOLFARM_BINARY_DIR) + "/tools/farm-assemble video " + job + " -o " + joined +
                          " " + segments[0] + " " + segments[1] + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string chunks = tagOf(joined, kAccuracyChunksTag);
  EXPECT_NE(chunks.find("0-1: psnr="), std::string::npos) << chunks;
  EXPECT_NE(chunks.find(" | 2-3: psnr="), std::string::npos) << chunks;
  const std::optional<OutputAccuracy> all = parseAccuracyTag(tagOf(joined, kAccuracyTag));
  ASSERT_TRUE(all);
  EXPECT_EQ(all->outputs, 2);
}

TEST(AccuracyCli, DataParallelJobChoosesOnItsGroup) {
  // Three ranks in one render group: the pilot and the checks go through the group (P-rank = 1-rank).
  const std::string job = write("mpi", "ml.xml", imageJob(R"(<quality target-psnr="40"/>)"));
  const std::string one = farmtest::scratchFile("mpi", "one.raw").string(),
                    three = farmtest::scratchFile("mpi", "three.raw").string();
  const farmtest::CliRun a = runFarmRender(job + " -o " + one);
  ASSERT_EQ(a.exitCode, 0) << a.output;
  const std::string cmd =
      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun --oversubscribe --quiet -np 3 " +
      std::string(VOLFARM_BINARY_DIR) + "/worker/farm-render " + job + " -o " + three + " --group-size 3 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, kLine)) << out;
  const JobSpec spec = parseJobFile(job);
  const BrickVolumePtr volume = makeGenerator(spec.dataset)->loadAll(0);
  const LocalView view{viewOf(spec.keyframes.front()), spec.keyframes.front().ranges, 128, 128};
  const ChannelImage converged = renderLocal(spec, *volume, view, convergedSetting()).image;
  EXPECT_GE(imageError(readRaw(three), converged).psnr, 39) << out;
}

}  // namespace
