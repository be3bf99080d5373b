// What -o may be for each kind of job (farm/job/output_check.h): checked
// before rendering, with messages that name the user's path.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "farm/job/job_parser.h"
#include "farm/job/output_check.h"
#include "tests/scratch_dir.h"

using namespace farm;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& name) {
  return farmtest::freshScratchFolder("output_check_" + name);
}

JobSpec job(const std::string& kindAndBody) {
  return parseJobString("<job kind=" + kindAndBody + "</job>", "job.xml", "/tmp");
}

// The message of checkOutput's refusal, "" when it accepts.
std::string refusal(const JobSpec& j, const fs::path& out) {
  try {
    checkOutput(j, out.string());
    return "";
  } catch (const std::runtime_error& e) {
    return e.what();
  }
}

const char* const kImage = R"("image"><dataset source="gen:marschner-lobb"/><image/><keyframe/>)";
const char* const kJpegImage = "\"image\"><dataset source=\"gen:marschner-lobb\"/>\n<image format=\"jpeg\"/><keyframe/>";
const char* const kVideo = R"("video"><dataset source="gen:marschner-lobb"/><video/><keyframe/>)";
const char* const kSamples = R"("samples"><dataset source="gen:marschner-lobb"/><samples/>)";

}  // namespace

TEST(OutputCheck, ImageFormatOfPath) {
  EXPECT_EQ(imageFormatOfPath("a.png"), ImageFormat::Png);
  EXPECT_EQ(imageFormatOfPath("a/b.JPEG"), ImageFormat::Jpeg);
  EXPECT_EQ(imageFormatOfPath("a.jpg"), ImageFormat::Jpeg);
  EXPECT_EQ(imageFormatOfPath("a.rgba"), ImageFormat::Raw);
  EXPECT_EQ(imageFormatOfPath("a.raw"), ImageFormat::Raw);
  EXPECT_FALSE(imageFormatOfPath("a.bmp"));
  EXPECT_FALSE(imageFormatOfPath("png"));
}

TEST(OutputCheck, ImageJobNeedsAnImageExtension) {
  const fs::path d = freshDir("image");
  const JobSpec j = job(kImage);
  EXPECT_EQ(refusal(j, d / "a.png"), "");
  EXPECT_EQ(refusal(j, d / "a.jpg"), "") << "no format in the job: the extension decides";
  EXPECT_EQ(refusal(j, d / "a.bmp"),
            "output " + (d / "a.bmp").string() + ": an image job writes .png, .jpg/.jpeg or .raw/.rgba files, not .bmp");
  EXPECT_NE(refusal(j, d / "a").find("not a name without extension"), std::string::npos);
  EXPECT_TRUE(fs::is_empty(d)) << "the checks leave nothing behind";
}

TEST(OutputCheck, AFormatInTheJobMustAgreeWithTheExtension) {
  const fs::path d = freshDir("format");
  const JobSpec j = job(kJpegImage);
  EXPECT_EQ(refusal(j, d / "a.jpeg"), "");
  EXPECT_EQ(refusal(j, d / "a.png"), "output " + (d / "a.png").string() +
                                         ": names a .png file, but the job asks for format=\"jpeg\" (job.xml:2); "
                                         "change the extension or the format");
}

TEST(OutputCheck, TheFolderMustExistAndTakeFiles) {
  const fs::path d = freshDir("folder");
  const JobSpec j = job(kImage);
  EXPECT_EQ(refusal(j, d / "missing" / "a.png"),
            "output " + (d / "missing" / "a.png").string() + ": the folder " + (d / "missing").string() + " does not exist");
  std::ofstream(d / "file") << "x";
  EXPECT_NE(refusal(j, d / "file" / "a.png").find((d / "file").string() + " is not a folder"), std::string::npos);
  EXPECT_NE(refusal(j, "/proc/a.png").find("cannot create files in /proc"), std::string::npos);
  fs::create_directories(d / "dir.png");
  EXPECT_NE(refusal(j, d / "dir.png").find("is a folder"), std::string::npos);
  EXPECT_EQ(refusal(j, "relative.png"), "") << "a bare name goes into the current folder";
}

TEST(OutputCheck, VideoJobWritesItsContainer) {
  const fs::path d = freshDir("video");
  const JobSpec j = job(kVideo);
  EXPECT_EQ(refusal(j, d / "a.mkv"), "");
  EXPECT_EQ(refusal(j, d / "a.MKV"), "");
  EXPECT_EQ(refusal(j, d / "a.mp4"),
            "output " + (d / "a.mp4").string() + ": a video job with container=\"mkv\" writes a .mkv file, not .mp4");
}

TEST(OutputCheck, SamplesJobWritesANewFolder) {
  const fs::path d = freshDir("samples");
  const JobSpec j = job(kSamples);
  EXPECT_EQ(refusal(j, d / "set"), "");
  EXPECT_EQ(refusal(j, d / "set/"), "");
  EXPECT_EQ(refusal(j, d / "new" / "nested" / "set"), "") << "missing parent folders are made by the job";
  fs::create_directories(d / "empty");
  EXPECT_EQ(refusal(j, d / "empty"), "") << "an empty folder is fine";
  fs::create_directories(d / "full");
  std::ofstream(d / "full" / "x") << "x";
  EXPECT_NE(refusal(j, d / "full").find("is not empty"), std::string::npos);
  std::ofstream(d / "file") << "x";
  EXPECT_NE(refusal(j, d / "file").find("exists and is not a folder"), std::string::npos);
  EXPECT_NE(refusal(j, d / "file" / "set").find((d / "file").string() + " is not a folder"), std::string::npos);
  EXPECT_NE(refusal(j, d / "set.png").find("a samples job writes a folder of strips and a manifest, not a .png file"),
            std::string::npos);
  EXPECT_NE(refusal(j, "/proc/volfarm-samples").find("cannot create files in /proc"), std::string::npos);
}
