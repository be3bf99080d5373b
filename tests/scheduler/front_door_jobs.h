// Small jobs for the front door's end-to-end tests: a 30-frame video with two
// annotations (three chunks of 10), a samples job of four time steps, a still.
#pragma once

#include <string>

namespace farmtest {

inline std::string smallVideo(double duration = 3, const std::string& name = "tiny-tour", int width = 64, int height = 48) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="video" name=")" + name + R"(">
  <dataset source="gen:taylor-green" resolution="24" timesteps="3"/>
  <quality step="1"/>
  <effects time-blend="true"/>
  <transfer curves="6" sigma="0.05"/>
  <video width=")" + std::to_string(width) + R"(" height=")" + std::to_string(height) + R"(" fps="10" duration=")" +
         std::to_string(duration) + R"(" bitrate="1M"/>
  <keyframe azimuth="20" zenith="70" zoom="1.1" time="0">
    <range index="2" color="#2a6fdb" alpha="0.3"/>
    <range index="4" color="#f2c14e" alpha="0.8"/>
    <annotation>Vortex tubes at t = 0</annotation>
  </keyframe>
  <keyframe azimuth="200" zenith="50" zoom="1.3" time="2">
    <range index="1" color="#76b041" alpha="0.3"/>
    <range index="3" color="#e4572e" alpha="0.9"/>
    <annotation>Décroissance: later steps</annotation>
  </keyframe>
</job>
)";
}

inline std::string smallSamples() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="samples" name="tiny-samples">
  <dataset source="gen:taylor-green" resolution="20" timesteps="4"/>
  <quality step="1"/>
  <transfer curves="4" sigma="0.05"/>
  <samples zenith-steps="2" azimuth-steps="4" width="32" height="32" jpeg-quality="60" timesteps="all"/>
</job>
)";
}

inline std::string smallImage(const std::string& name = "still", int size = 48) {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<job kind="image" name=")" + name + R"(">
  <dataset source="gen:marschner-lobb" resolution="24"/>
  <quality step="1"/>
  <image width=")" + std::to_string(size) + R"(" height=")" + std::to_string(size) + R"(" format="png"/>
  <keyframe azimuth="30" zenith="60"/>
</job>
)";
}

}  // namespace farmtest
