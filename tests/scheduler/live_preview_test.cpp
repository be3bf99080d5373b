// The live preview end to end (docs/scheduler.md, "Live preview"), with real
// processes on loopback: farm-render's rank 0 sends a small PNG of its latest
// finished frame with its progress, farm-scheduler keeps it, and
// `farm-client watch ID --preview FILE` keeps FILE updated. The preview is
// compared with the real thing: farm-render's own frame (a lossless one-frame
// segment of the same job), shrunk by an independent area average here.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <map>
#include <regex>
#include <thread>

#include "farm/image/image_io.h"
#include "farm/samples/manifest.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/samples/recolor_view.h"
#include "farm/transfer/transfer_function.h"
#include "tests/scheduler/farm_harness.h"
#include "tests/scheduler/front_door_jobs.h"
#include "tests/scheduler/reference_run.h"

using namespace farmtest;

namespace {

// Every read of FILE while the watch runs: each one must be a whole PNG.
struct FileWatcher {
  explicit FileWatcher(fs::path file) : file_(std::move(file)), thread_([this] { loop(); }) {}
  ~FileWatcher() { stop(); }
  void stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  int reads = 0, broken = 0;
  std::vector<std::string> versions;  // distinct contents, in the order seen
  std::vector<std::string> strays;    // other names seen in the folder (a temporary left behind)

 private:
  void loop() {
    while (running_) {
      std::error_code ec;
      if (fs::exists(file_, ec)) {
        const std::string bytes = readFile(file_);
        ++reads;
        try {
          farm::readPng(file_.string());
        } catch (const std::exception&) {
          ++broken;  // a partial PNG under FILE (readPng names the file it failed on)
        }
        if (versions.empty() || versions.back() != bytes) versions.push_back(bytes);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(15));
    }
  }
  fs::path file_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

double meanAbs(const farm::ImageRGB8& a, const farm::ImageRGB8& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
  return sum / double(a.rgb.size());
}

// An area average in double precision, written apart from farm::previewOf.
farm::ImageRGB8 shrink(const farm::ImageRGB8& src, int ow, int oh) {
  farm::ImageRGB8 out{ow, oh, std::vector<uint8_t>(size_t(ow) * oh * 3)};
  const double sx = double(src.width) / ow, sy = double(src.height) / oh;
  for (int oy = 0; oy < oh; ++oy)
    for (int ox = 0; ox < ow; ++ox)
      for (int c = 0; c < 3; ++c) {
        double sum = 0, area = 0;
        for (int y = int(oy * sy); y < std::min(src.height, int(std::ceil((oy + 1) * sy))); ++y)
          for (int x = int(ox * sx); x < std::min(src.width, int(std::ceil((ox + 1) * sx))); ++x) {
            const double wx = std::min<double>(x + 1, (ox + 1) * sx) - std::max<double>(x, ox * sx);
            const double wy = std::min<double>(y + 1, (oy + 1) * sy) - std::max<double>(y, oy * sy);
            sum += wx * wy * src.rgb[(size_t(y) * src.width + x) * 3 + c], area += wx * wy;
          }
        out.rgb[(size_t(oy) * ow + ox) * 3 + c] = uint8_t(std::lround(sum / area));
      }
  return out;
}

// "preview FILE: frame N, WxH (K updates)" from farm-client's stderr.
std::map<std::string, int> previewLine(const std::string& err) {
  std::smatch m;
  if (!std::regex_search(err, m, std::regex(R"(preview \S+: (frame|view) (\d+), (\d+)x(\d+) \((\d+) updates\))")))
    return {};
  return {{"index", std::stoi(m[2])}, {"width", std::stoi(m[3])}, {"height", std::stoi(m[4])}, {"updates", std::stoi(m[5])}};
}

}  // namespace

// `schedulerArgs`: "" for warm sessions (the default), or --no-sessions for a launch per task.
static void watchAVideo(const std::string& name, const std::vector<std::string>& schedulerArgs) {
  Farm farm(name);
  farm.start(schedulerArgs);
  // 640x360 (shrunk to 320x180), 80 frames: a few seconds of rendering on 2 ranks.
  const std::string xml = smallVideo(8, "preview-tour", 640, 360);
  const std::string id = farm.submit(xml, {"--chunk", "1000"});  // one task: its last frame is the video's
  const fs::path folder = farm.dir / "watching", file = folder / "live.png";
  fs::create_directories(folder);
  FileWatcher watcher(file);
  const auto start = Clock::now();
  const Outcome r = farm.client({"watch", id, "--preview", file.string()});
  const double watched = since(start);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  watcher.stop();
  ASSERT_EQ(r.exitCode, 0) << r.err << farm.schedulerLog();
  const std::map<std::string, int> line = previewLine(r.err);
  ASSERT_FALSE(line.empty()) << r.err;
  EXPECT_EQ(line.at("index"), 79) << "the last frame is the latest finished one at the end";
  EXPECT_EQ(line.at("width"), 320);
  EXPECT_EQ(line.at("height"), 180);
  // Whole PNGs only, and nothing else in the folder; updated while the job ran, at most once a second.
  EXPECT_GT(watcher.reads, 10);
  EXPECT_EQ(watcher.broken, 0);
  for (const auto& e : fs::directory_iterator(folder)) EXPECT_EQ(e.path().filename(), "live.png");
  EXPECT_GE(line.at("updates"), 2) << "more than the last frame while a job of " << watched << " s ran";
  EXPECT_LE(line.at("updates"), int(std::ceil(watched)) + 1) << watched << " s";
  EXPECT_EQ(int(watcher.versions.size()), line.at("updates"));

  // The real thing: farm-render's frame 79 of the same job, lossless, shrunk here.
  const fs::path segment = farm.dir / "frame79.mkv", jobFile = farm.dir / "frame79.xml";
  writeFile(jobFile, xml);
  const Outcome ref = run({MPIEXEC, "-np", "2", program("worker/farm-render"), jobFile.string(), "-o", segment.string(),
                           "--threads", "1", "--log-level", "warn", "--frames", "79-79", "--segment", "lossless"});
  ASSERT_EQ(ref.exitCode, 0) << ref.err;
  const std::vector<farm::ImageRGB8> frames = decodedFrames(segment);
  ASSERT_EQ(frames.size(), 1u);
  const farm::ImageRGB8 preview = farm::readPng(file.string());
  const farm::ImageRGB8 expected = shrink(frames[0], 320, 180);
  ASSERT_EQ(preview.width, expected.width);
  ASSERT_EQ(preview.height, expected.height);
  int worst = 0;
  for (size_t i = 0; i < preview.rgb.size(); ++i) worst = std::max(worst, std::abs(int(preview.rgb[i]) - int(expected.rgb[i])));
  EXPECT_LE(worst, 2) << "the preview is frame 79 shrunk (P-rank frames within 1/255, then rounding)";
  std::printf("video preview: %d updates over a %.1f s watch, %d reads of the file, worst difference %d/255 from frame 79\n",
              line.at("updates"), watched, watcher.reads, worst);
  // And not just any frame of the video: frame 0 looks otherwise.
  const fs::path first = farm.dir / "frame0.mkv";
  ASSERT_EQ(run({MPIEXEC, "-np", "2", program("worker/farm-render"), jobFile.string(), "-o", first.string(), "--threads",
                 "1", "--log-level", "warn", "--frames", "0-0", "--segment", "lossless"}).exitCode, 0);
  EXPECT_GT(meanAbs(preview, shrink(decodedFrames(first).at(0), 320, 180)), 4 * meanAbs(preview, expected) + 0.5);
  EXPECT_NE(r.err.find("job " + id + " done"), std::string::npos) << r.err;
}

TEST(LivePreview, WatchKeepsAPngOfTheLatestFrameAtMostOnceASecond) { watchAVideo("preview-video", {}); }

TEST(LivePreview, TheSameFromAOneShotLaunch) { watchAVideo("preview-cold", {"--no-sessions"}); }

TEST(LivePreview, ASamplesJobShowsItsLatestViewAsTheExplorerFirstShowsIt) {
  Farm farm("preview-samples");
  farm.start();
  const std::string id = farm.submit(smallSamples(), {"--chunk", "1000"});
  const fs::path file = farm.dir / "samples-live.png";
  const Outcome r = farm.client({"watch", id, "--preview", file.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err << farm.schedulerLog();
  const std::map<std::string, int> line = previewLine(r.err);
  ASSERT_FALSE(line.empty()) << r.err;
  EXPECT_NE(r.err.find("preview " + file.string() + ": view "), std::string::npos) << r.err;
  EXPECT_EQ(line.at("width"), 32);
  EXPECT_EQ(line.at("height"), 32);
  // That view from the fetched set, recoloured in the default colours at full opacity (farm-recolor's default).
  const fs::path set = farm.dir / "fetched";
  ASSERT_EQ(farm.client({"fetch", id, "-o", set.string()}).exitCode, 0);
  const farm::SampleManifest m = farm::readManifest((set / "manifest.json").string());
  int index = line.at("index");
  const int t = index / m.views;
  index %= m.views;
  int ring = 0;
  while (index >= int(m.rings[size_t(ring)].views.size())) index -= int(m.rings[size_t(ring)].views.size()), ++ring;
  const farm::RingStrips strips = farm::readRingStrips(m, set.string(), m.rings[size_t(ring)], t);
  const farm::RecolorBlend blend = m.depthLayers ? farm::RecolorBlend::DepthOrder : farm::RecolorBlend::Mix;  // the page's first choice
  std::vector<farm::Color> colors;
  for (int c = 0; c < m.curves; ++c) colors.push_back(farm::defaultCurveColor(c, m.curves));
  const std::vector<float> alphas(size_t(m.curves), 1.0f);
  const farm::ImageRGB8 expected = farm::recolorView(m, strips, m.rings[size_t(ring)].views[size_t(index)], colors, alphas, blend);
  const farm::ImageRGB8 preview = farm::readPng(file.string());
  ASSERT_EQ(preview.width, expected.width);
  // The preview is the view before its strips' JPEG loss. Manifest v2's
  // log-coded optical depth (one code up to 3.6 steps of opacity) and the depth
  // layers through JPEG put the page's recolouring 5.1 levels away on average
  // (v1's linear maps, weighted: 1.5).
  EXPECT_LT(meanAbs(preview, expected), 7.0) << "the view before its strips' JPEG loss";
  // Not any recolouring of it: the curves' colours passed on one (each curve
  // the next one's colour) look otherwise in every view. (The first curve
  // alone, the check before, came within 2x in a view that curve fills.)
  std::vector<farm::Color> shifted(colors.begin() + 1, colors.end());
  shifted.push_back(colors.front());
  const double near = meanAbs(preview, expected),
               far = meanAbs(preview, farm::recolorView(m, strips, m.rings[size_t(ring)].views[size_t(index)], shifted, alphas, blend));
  std::printf("samples preview: view %d (time step slot %d, ring %d, view %d): %.2f from it, %.2f from its colours passed on one\n",
              line.at("index"), t, ring, index, near, far);
  EXPECT_GT(far, 2 * near + 0.5);
}

TEST(LivePreview, WithoutPreviewsAWatchWritesNoFileAndStatusSaysNone) {
  // An image job has no frames to preview: the file never appears, the watch ends as usual.
  Farm farm("preview-image");
  farm.start();
  const std::string id = farm.submit(smallImage());
  const fs::path file = farm.dir / "none.png";
  const Outcome r = farm.client({"watch", id, "--preview", file.string()});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_FALSE(fs::exists(file));
  EXPECT_NE(r.err.find("none came"), std::string::npos) << r.err;
}
