// farm-assemble: joins the outputs of a job's tasks into what one farm-render
// run of the whole job writes. farm-scheduler runs it as a job's last task;
// a user who ran the tasks by hand (farm-render --frames / --timesteps) may
// run it too.
//   farm-assemble video JOB.xml -o OUT.mkv [--mode encode|concat]
//                 [--follow SECONDS [--follow-while FILE]] SEGMENT...
//     --follow: segments that are not there yet are waited for, in order (a
//     segment is written atomically: there means complete), so the encode runs
//     while the later ones are rendered; exit code 3 when the next one has not
//     come within SECONDS, or with --follow-while when FILE (which
//     farm-scheduler touches while it runs) has not changed for SECONDS: a
//     follower whose scheduler is gone for good does not wait for ever.
//   farm-assemble samples -o OUT PART...
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "farm/assembly/sample_merge.h"
#include "farm/assembly/video_assembly.h"
#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "farm/job/job_parser.h"

int main(int argc, char** argv) {
  CLI::App app{"volfarm assembly: joins a job's task outputs into one video or one sample set"};
  app.set_version_flag("--version", farm::versionLine("farm-assemble"));
  app.require_subcommand(1);
  std::string logLevel = "info";
  app.add_option("--log-level", logLevel, "trace|debug|info|warn|error|off");

  std::string jobPath, output, mode = "encode";
  std::vector<std::string> inputs;
  double follow = 0;
  std::string followWhile;
  CLI::App* video = app.add_subcommand("video", "video segments (in frame order) -> the job's Matroska file");
  video->add_option("job", jobPath, "the job XML")->required();
  video->add_option("-o,--output", output, "the video file")->required();
  video->add_option("--mode", mode, "encode: raw or lossless segments encoded once (default); concat: H.264 joined as is");
  video->add_option("--follow", follow, "wait up to SECONDS for each segment that is not there yet (exit code 3 after)")
      ->check(CLI::PositiveNumber);
  video->add_option("--follow-while", followWhile, "with --follow: wait while FILE changed within SECONDS");
  video->add_option("segments", inputs, "segment files in frame order")->required();

  CLI::App* samples = app.add_subcommand("samples", "sample folders of some time steps each -> one sample folder");
  samples->add_option("-o,--output", output, "the sample folder")->required();
  samples->add_option("parts", inputs, "sample folders")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(logLevel));

  struct GaveUp : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  try {
    if (*video) {
      farm::ParseOptions structure;
      structure.checkFiles = false;  // the frames are rendered: the dataset is not needed
      const farm::JobSpec job = farm::parseJobFile(jobPath, structure);
      if (job.kind != farm::JobKind::Video) throw std::runtime_error(jobPath + ": not a video job");
      farm::SegmentWait wait;
      if (follow > 0)
        wait = [follow, followWhile](size_t index, const std::string& path) {
          namespace fs = std::filesystem;
          const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(follow);
          const auto stale = [&] {
            if (followWhile.empty()) return std::chrono::steady_clock::now() > until;
            std::error_code ec;
            const fs::file_time_type touched = fs::last_write_time(followWhile, ec);
            return ec || fs::file_time_type::clock::now() - touched > std::chrono::duration<double>(follow);
          };
          bool said = false;
          for (int n = 0; !fs::exists(path); ++n) {
            if (n % 50 == 0 && stale())  // about once a second
              throw GaveUp("segment " + std::to_string(index) + " (" + path + ") did not come " +
                           (followWhile.empty() ? "within " + std::to_string(int(follow)) + " s"
                                                : "while " + followWhile + " changed within " +
                                                      std::to_string(int(follow)) + " s"));
            if (!said) spdlog::info("waiting for segment {} ({})", index, path);
            said = true;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
        };
      const farm::VideoAssemblyResult r =
          farm::assembleVideo(job, inputs, output, farm::parseVideoAssembly(mode), farm::logProgress(), wait);
      spdlog::info("assembled {} frames from {} segments into {} ({}, {:.2f} s)", r.frames, inputs.size(), output, mode,
                   r.seconds);
    } else {
      const farm::SampleMergeResult r = farm::mergeSampleSets(inputs, output);
      spdlog::info("merged {} time steps ({} files) from {} parts into {}", r.timesteps, r.files, inputs.size(), output);
    }
  } catch (const GaveUp& e) {
    std::fprintf(stderr, "farm-assemble: gave up: %s\n", farm::boundedText(e.what()).c_str());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "farm-assemble: error: %s\n", farm::boundedText(e.what()).c_str());
    return 2;
  }
  return 0;
}
