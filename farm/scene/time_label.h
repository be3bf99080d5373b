// The text of a time label (<time-label format="...">): placeholders
//   {step}      the time step shown (nearest to the frame's fractional time)
//   {time}      physical time = time-start + time-per-step * fractional step, shortest form (%g)
//   {time:.Nf}  the same with N decimals (N 0..9)
//   {frame}     the frame number (0 for an image)
//   {{ and }}   literal braces
// Anything else in braces is refused, so a typo is an error at parse time and
// not a wrong label in a finished video.
#pragma once

#include <string>

namespace farm {

struct TimeLabelValues {
  int step = 0;
  double time = 0;
  int frame = 0;
};

// Empty when the format is good, else what is wrong with it.
std::string timeLabelFormatError(const std::string& format);
// `text` as a format that shows it as it is (braces doubled).
std::string timeLabelLiteral(const std::string& text);
// The label; the format must be good (throws std::invalid_argument otherwise).
std::string formatTimeLabel(const std::string& format, const TimeLabelValues& values);

}  // namespace farm
