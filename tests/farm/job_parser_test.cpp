// Job XML: every example parses; every malformed job under tests/data/bad/ is
// refused with an error naming its file and the line the file expects.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "farm/job/job_parser.h"
#include "tests/scratch_dir.h"

using namespace farm;
namespace fs = std::filesystem;

TEST(JobParser, EveryBadJobIsRefusedWithItsLine) {
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(std::string(VOLFARM_TEST_DATA) + "/bad")) {
    if (entry.path().extension() != ".xml") continue;
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(first, m, std::regex(R"(<!-- expect (\d+): (.*) -->)")))
        << entry.path() << " must start with <!-- expect LINE: TEXT -->";
    const int line = std::stoi(m[1]);
    const std::string text = m[2];
    SCOPED_TRACE(entry.path().string());
    try {
      parseJobFile(entry.path().string());
      ADD_FAILURE() << "accepted a bad job";
    } catch (const JobError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(entry.path().string() + ":" + std::to_string(line) + ": ", 0), 0u)
          << "the message starts with file:line: " << e.what();
    }
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

TEST(JobParser, EveryExampleParses) {
  int parsed = 0;
  for (const auto& entry : fs::directory_iterator(std::string(VOLFARM_SOURCE_DIR) + "/examples")) {
    if (entry.path().extension() != ".xml") continue;
    SCOPED_TRACE(entry.path().string());
    // Some examples name .vdb files that examples/convert-and-render.md makes first.
    ParseOptions structureOnly;
    structureOnly.checkFiles = false;
    EXPECT_NO_THROW(parseJobFile(entry.path().string(), structureOnly));
    ++parsed;
  }
  EXPECT_GE(parsed, 1);
}

TEST(JobParser, ReadsEveryFieldOfAVideoJob) {
  const std::string xml = R"(<job kind="video" name="tour">
  <dataset source="gen:taylor-green" resolution="32" timesteps="3"/>
  <quality step="0.25" early-termination="0.95" interpolation="nearest"/>
  <effects shading="phong" time-blend="true"/>
  <transfer curves="4" sigma="0.05"/>
  <video width="320" height="180" fps="30" duration="2.5" bitrate="800k"/>
  <compositing strategy="radix-k" radix-k="8" group-size="2" float16="true" balance="static"/>
  <keyframe azimuth="350" zenith="10" zoom="1.5" roll="-30" time="0" hold="0.5" interpolation="spline">
    <range index="2" color="#ff8000" alpha="0.25"/>
    <annotation>  Vortex sheets  </annotation>
  </keyframe>
  <repeat count="2">
    <keyframe azimuth="10" time="2" transition="1"/>
  </repeat>
</job>)";
  const JobSpec j = parseJobString(xml, "tour.xml", "/tmp");
  EXPECT_EQ(j.kind, JobKind::Video);
  EXPECT_EQ(j.name, "tour");
  EXPECT_EQ(j.dataset.source, DatasetSource::TaylorGreen);
  EXPECT_EQ(j.dataset.resolution, 32);
  EXPECT_EQ(j.dataset.timesteps, 3);
  EXPECT_FLOAT_EQ(j.quality.step, 0.25f);
  EXPECT_EQ(j.quality.interpolation, Interpolation::Nearest);
  EXPECT_EQ(j.effects.shading, Shading::Phong);
  EXPECT_EQ(j.effects.gradient, Gradient::Precomputed) << "job files shade from the gradient channel by default";
  EXPECT_TRUE(j.effects.timeBlend);
  EXPECT_EQ(j.transfer.curves, 4);
  EXPECT_EQ(j.video.bitrate, 800000);
  EXPECT_DOUBLE_EQ(j.video.duration, 2.5);
  EXPECT_EQ(j.compositing, Compositing::RadixK);
  EXPECT_EQ(j.radixK, 8);
  EXPECT_EQ(j.groupSize, 2);
  EXPECT_TRUE(j.float16Wire);
  EXPECT_EQ(j.balance, Balance::Static);
  EXPECT_EQ(parseJobString(R"(<job kind="image"><dataset source="gen:marschner-lobb"/><image width="8" height="8"/><keyframe/></job>)",
                           "default.xml", "/tmp")
                .balance,
            Balance::View);
  ASSERT_EQ(j.keyframes.size(), 3u);  // one + the repeated one twice
  const Keyframe& k = j.keyframes[0];
  EXPECT_FLOAT_EQ(k.azimuth, 350);
  EXPECT_FLOAT_EQ(k.roll, -30);
  EXPECT_FLOAT_EQ(j.keyframes[1].roll, 0) << "upright unless rolled";
  EXPECT_EQ(k.easing, KeyframeEasing::Spline);
  EXPECT_DOUBLE_EQ(k.hold, 0.5);
  EXPECT_FALSE(k.transition.has_value());
  EXPECT_EQ(k.annotation, "Vortex sheets");
  ASSERT_EQ(k.ranges.size(), 4u);
  EXPECT_FLOAT_EQ(k.ranges[2].alpha, 0.25f);
  EXPECT_FLOAT_EQ(k.ranges[0].alpha, 0.0f) << "ranges not listed are hidden once any is listed";
  EXPECT_NEAR(k.ranges[2].color.g, 128 / 255.0f, 1e-6);
  EXPECT_DOUBLE_EQ(*j.keyframes[1].transition, 1.0);
  EXPECT_EQ(j.keyframes[1].line, j.keyframes[2].line);
  EXPECT_FLOAT_EQ(j.keyframes[2].ranges[1].alpha, 0.5f) << "no ranges: every curve visible";
}

TEST(JobParser, ShadingTakesTheGradientTheJobNames) {
  for (const auto& [name, g] : {std::pair{"central-differences", Gradient::CentralDifferences},
                                {"precomputed", Gradient::Precomputed}, {"trilinear", Gradient::Trilinear}}) {
    const std::string xml = std::string(R"(<job kind="image"><dataset source="gen:marschner-lobb"/>)") +
                            R"(<effects shading="phong" gradient=")" + name +
                            R"("/><image width="8" height="8"/><keyframe/></job>)";
    EXPECT_EQ(parseJobString(xml, "g.xml", "/tmp").effects.gradient, g) << name;
  }
}

TEST(JobParser, DatasetUnitsAndPhysicalTimeAreLabelsForPeople) {
  const std::string xml = R"(<job kind="video" name="flow">
  <dataset source="gen:taylor-green" resolution="16" timesteps="3" units=" 1/s " time-start="2.5" time-per-step="0.1"
           time-units="ms"/>
  <video width="64" height="64"/>
  <overlays><time-label/></overlays>
  <keyframe/>
</job>)";
  const JobSpec j = parseJobString(xml, "flow.xml", "/tmp");
  EXPECT_EQ(j.dataset.units, "1/s");  // trimmed
  ASSERT_TRUE(j.dataset.timePerStep.has_value());
  EXPECT_DOUBLE_EQ(*j.dataset.timePerStep, 0.1);
  EXPECT_DOUBLE_EQ(j.dataset.timeStart, 2.5);
  EXPECT_EQ(j.dataset.timeUnits, "ms");
  // The time label shows the dataset's physical time unless told otherwise.
  ASSERT_TRUE(j.overlays.timeLabel.has_value());
  EXPECT_DOUBLE_EQ(j.overlays.timeLabel->timeStart, 2.5);
  EXPECT_DOUBLE_EQ(j.overlays.timeLabel->timePerStep, 0.1);
  EXPECT_EQ(j.overlays.timeLabel->format, "t = {time:.2f} ms");
  const JobSpec own = parseJobString(
      R"(<job kind="video"><dataset source="gen:taylor-green" time-per-step="0.1" time-units="{s}"/><video/>
         <overlays><time-label time-per-step="2" format="{step}"/></overlays><keyframe/></job>)", "own.xml", "/tmp");
  EXPECT_DOUBLE_EQ(own.overlays.timeLabel->timePerStep, 2);
  EXPECT_DOUBLE_EQ(own.overlays.timeLabel->timeStart, 0);
  EXPECT_EQ(own.overlays.timeLabel->format, "{step}");
  const JobSpec braces = parseJobString(
      R"(<job kind="video"><dataset source="gen:taylor-green" time-per-step="0.1" time-units="{s}"/><video/>
         <overlays><time-label/></overlays><keyframe/></job>)", "braces.xml", "/tmp");
  EXPECT_EQ(braces.overlays.timeLabel->format, "t = {time:.2f} {{s}}");  // units shown as they are
  // Not given: nothing is made up.
  const JobSpec plain = parseJobString(R"(<job kind="samples"><dataset source="gen:taylor-green"/><samples/></job>)",
                                       "plain.xml", "/tmp");
  EXPECT_EQ(plain.dataset.units, "");
  EXPECT_FALSE(plain.dataset.timePerStep.has_value());
  EXPECT_THROW(parseJobString(R"(<job kind="samples"><dataset source="gen:taylor-green" units="a&#9;b"/><samples/></job>)",
                              "tab.xml", "/tmp"),
               JobError);
}

TEST(JobParser, RelativeDatasetPathsResolveAgainstTheJobFolder) {
  const fs::path dir = farmtest::freshScratchFolder("parser_test");
  fs::create_directories(dir / "data");
  for (const char* f : {"step10.vdb", "step2.vdb", "step1.vdb"}) std::ofstream(dir / "data" / f) << "x";
  std::ofstream(dir / "job.xml") << R"(<job kind="samples"><dataset source="vdb" path="data/step*.vdb"/><samples/></job>)";
  const JobSpec j = parseJobFile((dir / "job.xml").string());
  ASSERT_EQ(j.dataset.files.size(), 3u);
  EXPECT_EQ(fs::path(j.dataset.files[0]).filename(), "step1.vdb");
  EXPECT_EQ(fs::path(j.dataset.files[2]).filename(), "step10.vdb") << "natural order";
  EXPECT_EQ(j.dataset.timesteps, 3);
  EXPECT_EQ(j.samples.lastTimestep, 2);
  fs::remove_all(dir);
}

TEST(JobParser, AGapInTheTimeSeriesIsAWarningOrWithTimestepsAnError) {
  const fs::path dir = farmtest::freshScratchFolder("parser_gap_test");
  for (const char* f : {"step_0.vdb", "step_1.vdb", "step_3.vdb"}) std::ofstream(dir / f) << "x";
  std::ofstream(dir / "job.xml") << "<job kind=\"samples\">\n<dataset source=\"vdb\" path=\"step_*.vdb\"/>\n<samples/></job>";
  const JobSpec j = parseJobFile((dir / "job.xml").string());
  EXPECT_EQ(j.dataset.timesteps, 3);
  ASSERT_EQ(j.warnings.size(), 1u);
  EXPECT_EQ(j.warnings[0], (dir / "job.xml").string() +
                               ":2: dataset path: time series: 'step_*.vdb' matches 3 files numbered 0 to 3, without "
                               "step_2.vdb; they become time steps 0 to 2");
  std::ofstream(dir / "strict.xml") << "<job kind=\"samples\">\n<dataset source=\"vdb\" path=\"step_*.vdb\" timesteps=\"4\"/>\n<samples/></job>";
  try {
    parseJobFile((dir / "strict.xml").string());
    ADD_FAILURE() << "accepted 3 files for 4 time steps";
  } catch (const JobError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("timesteps=\"4\" but path names 3 files (time series: 'step_*.vdb' matches 3 "
                                         "files numbered 0 to 3, without step_2.vdb"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(parseJobString("<job kind=\"image\"><dataset source=\"gen:marschner-lobb\"/><image/><keyframe/></job>",
                             "a.xml", "/tmp").warnings.empty());
  fs::remove_all(dir);
}

TEST(JobParser, RemembersWhetherTheImageFormatWasGiven) {
  const char* given = "<job kind=\"image\">\n<dataset source=\"gen:marschner-lobb\"/>\n<image format=\"jpeg\"/><keyframe/></job>";
  EXPECT_EQ(parseJobString(given, "a.xml", "/tmp").image.formatLine, 3);
  const char* implicit = "<job kind=\"image\"><dataset source=\"gen:marschner-lobb\"/><image/><keyframe/></job>";
  EXPECT_EQ(parseJobString(implicit, "a.xml", "/tmp").image.formatLine, 0);
}

TEST(JobParser, EveryFuzzSeedJobParses) {
  // The seeds of fuzz/targets/job_xml.cpp start the fuzzer deep in the parser only if they are valid.
  ParseOptions structureOnly;
  structureOnly.checkFiles = false;
  int parsed = 0;
  for (const auto& entry : fs::directory_iterator(std::string(VOLFARM_TEST_DATA) + "/fuzz/job_xml")) {
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(parseJobFile(entry.path().string(), structureOnly));
    ++parsed;
  }
  EXPECT_GE(parsed, 3);
}

// Found by review while fuzzing the parser: a small job file could make the
// parser allocate without bound (nested repeats multiply) or overflow its stack
// (one recursion per nesting level: 200000 levels crashed farm-render).
TEST(JobParser, RepeatsCannotExhaustMemoryOrStack) {
  const std::string head = "<job kind=\"video\"><dataset source=\"gen:marschner-lobb\"/><video/>";
  const std::string explosion = head + "<repeat count=\"1000\"><repeat count=\"1000\"><repeat count=\"1000\"><keyframe/>"
                                       "</repeat></repeat></repeat></job>";
  EXPECT_THROW(parseJobString(explosion, "x.xml", "/tmp"), JobError);
  std::string deep = head;
  for (int i = 0; i < 200000; ++i) deep += "<repeat count=\"1\">";
  deep += "<keyframe/>";
  for (int i = 0; i < 200000; ++i) deep += "</repeat>";
  deep += "</job>";
  try {
    parseJobString(deep, "deep.xml", "/tmp");
    ADD_FAILURE() << "accepted 200000 nested repeats";
  } catch (const JobError& e) {
    EXPECT_NE(std::string(e.what()).find("repeats nest more than 32 deep"), std::string::npos) << e.what();
  }
  // Up to the limits is fine: 32 levels, and 100000 keyframes.
  std::string ok = head;
  for (int i = 0; i < 32; ++i) ok += "<repeat count=\"1\">";
  ok += "<keyframe/>";
  for (int i = 0; i < 32; ++i) ok += "</repeat>";
  EXPECT_EQ(parseJobString(ok + "</job>", "ok.xml", "/tmp").keyframes.size(), 1u);
  const std::string many = head + "<repeat count=\"100\"><repeat count=\"1000\"><keyframe/></repeat></repeat></job>";
  EXPECT_EQ(parseJobString(many, "many.xml", "/tmp").keyframes.size(), 100000u);
}
