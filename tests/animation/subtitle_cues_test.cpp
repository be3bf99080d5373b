#include "farm/animation/subtitle_cues.h"

#include <gtest/gtest.h>

#include "animation_test_util.h"
#include "farm/animation/keyframe_timeline.h"

using namespace farm;
using farm::test::key;
using farm::test::videoJob;

TEST(SubtitleCues, EachAnnotationPlaysThroughItsKeyframesSegment) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90), key(180, 90), key(270, 90)};
  keys[0].annotation = "Start";
  keys[0].hold = 0.5;
  keys[2].annotation = "Vortex \xCF\x89";  // UTF-8 omega
  keys[3].annotation = "End";
  const JobSpec job = videoJob(keys, 3.6, 10);  // 36 frames, span 3.5 s
  const KeyframeTimeline timeline(job.keyframes, job.video);
  const auto cues = subtitleCues(job);
  ASSERT_EQ(cues.size(), 3u);
  EXPECT_EQ(cues[0].text, "Start");
  EXPECT_DOUBLE_EQ(cues[0].start, 0);  // its hold included
  EXPECT_NEAR(cues[0].end, timeline.arriveTime(1), 1e-12);
  EXPECT_NEAR(cues[0].end, 0.5 + 1.0, 1e-9);  // (3.5 - 0.5) / 3 per segment
  EXPECT_EQ(cues[1].text, "Vortex \xCF\x89");
  EXPECT_NEAR(cues[1].start, 2.5, 1e-9);
  EXPECT_NEAR(cues[1].end, 3.5, 1e-9);
  EXPECT_EQ(cues[2].text, "End");
  EXPECT_NEAR(cues[2].start, 3.5, 1e-9);
  EXPECT_NEAR(cues[2].end, 3.6, 1e-9);  // to the end of the video
}

TEST(SubtitleCues, NoAnnotationsNoCuesAndZeroLengthSegmentsAreSkipped) {
  std::vector<Keyframe> keys{key(0, 90), key(90, 90)};
  EXPECT_TRUE(subtitleCues(videoJob(keys, 2, 25)).empty());
  keys[0].annotation = "never shown";
  keys[0].transition = 0;
  keys[1].transition = 0;
  keys[1].annotation = "shown";
  const auto cues = subtitleCues(videoJob(keys, 2, 25));
  ASSERT_EQ(cues.size(), 1u);
  EXPECT_EQ(cues[0].text, "shown");
}
