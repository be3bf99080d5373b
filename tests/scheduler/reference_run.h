// What the front door's outputs are compared with: a single farm-render run
// of the whole job on 2 ranks, and a video's decoded frames.
#pragma once

#include <string>
#include <vector>

#include "farm/image/image.h"
#include "farm/video/video_reader.h"
#include "tests/scheduler/farm_harness.h"

namespace farmtest {

// mpirun -np 2 farm-render of `xml` into dir/name (an image, video or folder).
inline fs::path singleRun(const fs::path& dir, const std::string& xml, const std::string& name) {
  const fs::path job = dir / (name + ".xml"), out = dir / name;
  writeFile(job, xml);
  const Outcome r = run({MPIEXEC, "-np", "2", program("worker/farm-render"), job.string(), "-o", out.string(),
                         "--threads", "1", "--log-level", "warn"});
  if (r.exitCode != 0) throw std::runtime_error("the single run failed: " + r.err);
  return out;
}

inline std::vector<farm::ImageRGB8> decodedFrames(const fs::path& video) {
  std::vector<farm::ImageRGB8> all;
  farm::VideoFrameReader reader(video.string());
  farm::ImageRGB8 f;
  while (reader.next(f)) all.push_back(f);
  return all;
}

}  // namespace farmtest
