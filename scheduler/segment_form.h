// The form of a chunked video's segments, chosen per render task
// (docs/scheduler.md, "Assembly"):
//   concat assembly  - "h264": the job's own H.264, whose packets are joined;
//   encode assembly  - "raw": the final encoder's own input, yuv420p frames
//                      uncompressed (1.5 bytes a pixel), which the final
//                      encode takes without decoding or converting anything,
//                      while the whole job's frames take at most `rawLimit`
//                      bytes and the job folder's file system has room for
//                      them all besides this segment;
//                    - "lossless": RGB H.264 at qp 0 above that (a few times
//                      smaller on our renders, but each frame is encoded
//                      again and decoded again).
// Raw and lossless segments give the final encoder the same input, so a job
// whose tasks chose differently (the disk filled up meanwhile) still writes
// the single run's video.
#pragma once

#include <cstdint>
#include <string>

namespace scheduler {

// Bytes of `frames` raw yuv420p frames of width x height.
uint64_t rawFrameBytes(int width, int height, int frames);

// "h264", "raw" or "lossless" for --segment. `available`: free bytes of the
// job folder's file system.
std::string segmentCodec(const std::string& assembly, int width, int height, int jobFrames, int taskFrames,
                         uint64_t rawLimit, uint64_t available);

}  // namespace scheduler
