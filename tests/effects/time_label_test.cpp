// Time-label formats: placeholders filled in, typos refused at parse time.
#include <gtest/gtest.h>

#include "farm/overlay/overlay_painter.h"
#include "farm/scene/time_label.h"

using namespace farm;

TEST(TimeLabel, FillsPlaceholders) {
  TimeLabelValues v{7, 0.126, 42};
  EXPECT_EQ(formatTimeLabel("t = {time:.2f} s", v), "t = 0.13 s");
  EXPECT_EQ(formatTimeLabel("step {step} of frame {frame}", v), "step 7 of frame 42");
  EXPECT_EQ(formatTimeLabel("{time}", v), "0.126");
  EXPECT_EQ(formatTimeLabel("{{literal}} {time:.0f}", v), "{literal} 0");
  EXPECT_EQ(formatTimeLabel("", v), "");
  EXPECT_EQ(formatTimeLabel("Zeit: {time:.1f} µs", v), "Zeit: 0.1 µs");
}

TEST(TimeLabel, RefusesTypos) {
  EXPECT_NE(timeLabelFormatError("{tme}").find("unknown placeholder {tme}"), std::string::npos);
  EXPECT_NE(timeLabelFormatError("{time:.2e}").find("unknown placeholder"), std::string::npos);
  EXPECT_NE(timeLabelFormatError("t = {time").find("is not closed"), std::string::npos);
  EXPECT_NE(timeLabelFormatError("a } b").find("single '}'"), std::string::npos);
  EXPECT_EQ(timeLabelFormatError("t = {time:.9f}"), "");
  EXPECT_THROW(formatTimeLabel("{x}", {}), std::invalid_argument);
}

TEST(TimeLabel, PhysicalTimeAndTheStepShown) {
  TimeLabelSpec s;
  s.format = "{step}|{time:.3f}|{frame}";
  s.timeStart = 100;
  s.timePerStep = 0.5;
  EXPECT_EQ(timeLabelText(s, 2.5, 9), "3|101.250|9");   // step: round half up, like the frame's nearest step
  EXPECT_EQ(timeLabelText(s, 2.49, 0), "2|101.245|0");
}
