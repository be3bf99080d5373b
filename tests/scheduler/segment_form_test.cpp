// The form of a chunked video's segments (scheduler/segment_form.h): raw
// yuv420p within --raw-segments and the disk's room, else lossless; H.264 for
// a concatenation.
#include <gtest/gtest.h>

#include "scheduler/segment_form.h"

using scheduler::rawFrameBytes;
using scheduler::segmentCodec;

TEST(SegmentForm, RawWithinTheLimitAndTheDisksRoomElseLossless) {
  const uint64_t G = uint64_t(1) << 30, plenty = 100 * G;
  EXPECT_EQ(rawFrameBytes(640, 360, 200), 640u * 360 * 3 / 2 * 200);  // 69 MB: bench_scheduler's video
  EXPECT_EQ(segmentCodec("encode", 640, 360, 200, 25, 2 * G, plenty), "raw");
  // 1080p: 3.1 MB a frame; 690 frames fit in 2 GiB, 700 do not.
  EXPECT_EQ(segmentCodec("encode", 1920, 1080, 690, 50, 2 * G, plenty), "raw");
  EXPECT_EQ(segmentCodec("encode", 1920, 1080, 700, 50, 2 * G, plenty), "lossless");
  EXPECT_EQ(segmentCodec("encode", 640, 360, 200, 25, 0, plenty), "lossless") << "--raw-segments 0: never";
  // The disk: the job's raw frames and this segment must fit in what is free.
  const uint64_t job = rawFrameBytes(640, 360, 200), task = rawFrameBytes(640, 360, 25);
  EXPECT_EQ(segmentCodec("encode", 640, 360, 200, 25, 2 * G, job + task), "raw");
  EXPECT_EQ(segmentCodec("encode", 640, 360, 200, 25, 2 * G, job + task - 1), "lossless");
  EXPECT_EQ(segmentCodec("concat", 640, 360, 200, 25, 2 * G, plenty), "h264");
}
