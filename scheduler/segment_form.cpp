#include "scheduler/segment_form.h"

#include "farm/video/video_encoder.h"

namespace scheduler {

uint64_t rawFrameBytes(int width, int height, int frames) {
  return uint64_t(farm::yuv420pBytes(width, height)) * uint64_t(frames > 0 ? frames : 0);
}

std::string segmentCodec(const std::string& assembly, int width, int height, int jobFrames, int taskFrames,
                         uint64_t rawLimit, uint64_t available) {
  if (assembly != "encode") return "h264";
  const uint64_t job = rawFrameBytes(width, height, jobFrames), task = rawFrameBytes(width, height, taskFrames);
  return job <= rawLimit && available >= job + task ? "raw" : "lossless";
}

}  // namespace scheduler
