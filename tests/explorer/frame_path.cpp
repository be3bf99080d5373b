// The farm's own interpolation of a video job, as JSON, for the browser tests
// that compare the page's path preview with it (tests/explorer/workflow_test.py):
// every frame's view, time and ranges (farm/animation/keyframe_path.h) and the
// subtitle cues (subtitle_cues.h).
//   explorer_frame_path JOB.xml
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>

#include "farm/animation/keyframe_path.h"
#include "farm/animation/subtitle_cues.h"
#include "farm/job/job_parser.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s JOB.xml\n", argv[0]);
    return 2;
  }
  try {
    farm::ParseOptions structureOnly;
    structureOnly.checkFiles = false;
    const farm::JobSpec job = farm::parseJobFile(argv[1], structureOnly);
    nlohmann::json frames = nlohmann::json::array(), cues = nlohmann::json::array();
    for (const farm::FrameParams& f : farm::interpolateFrames(job)) {
      nlohmann::json ranges = nlohmann::json::array();
      for (const farm::RangeSpec& r : f.ranges)
        ranges.push_back({{"index", r.index}, {"color", r.color.toHex()}, {"alpha", r.alpha}});
      frames.push_back({{"azimuth", f.view.azimuth}, {"zenith", f.view.zenith}, {"zoom", f.view.zoom},
                        {"roll", f.view.roll}, {"time", f.time}, {"segment", f.segment}, {"ranges", ranges}});
    }
    for (const farm::SubtitleCue& c : farm::subtitleCues(job))
      cues.push_back({{"start", c.start}, {"end", c.end}, {"text", c.text}});
    std::printf("%s\n", nlohmann::json{{"frames", frames}, {"cues", cues}}.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
