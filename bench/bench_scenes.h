// What the benchmarks render: the transfer functions of the examples, read
// from examples/*.xml, so a bench measures exactly what a user's job renders.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "farm/job/job_parser.h"
#include "farm/transfer/transfer_function.h"

namespace bench {

// The orbit of bench_data_parallel and bench_balance_work (bench_video's in
// one time step): a full turn at zenith 60-80 degrees through three
// keyframes, as a video job of `frames` frames at 25 fps.
inline std::string orbitJobXml(const std::string& name, const std::string& dataset, int w, int h, int frames,
                               int resolution) {
  char b[2048];
  std::snprintf(b, sizeof b, R"(<job kind="video" name="%s">
  <dataset source="gen:%s" resolution="%d" timesteps="1"/>
  <quality step="0.75"/>
  <transfer curves="6" sigma="0.04"/>
  <video width="%d" height="%d" fps="25" duration="%.3f" bitrate="4M" codec="h264" container="mkv"/>
  <keyframe azimuth="0" zenith="70" zoom="1.1">
    <range index="2" color="#2a6fdb" alpha="0.1"/>
    <range index="4" color="#f2c14e" alpha="0.6"/>
    <range index="5" color="#e4572e" alpha="0.9"/>
  </keyframe>
  <keyframe azimuth="120" zenith="60" zoom="1.2"/>
  <keyframe azimuth="240" zenith="80" zoom="1.2"/>
  <keyframe azimuth="0" zenith="70" zoom="1.1"/>
</job>
)",
                name.c_str(), dataset.c_str(), resolution, w, h, frames / 25.0);
  return b;
}

// The job of examples/NAME.xml.
inline farm::JobSpec exampleJob(const std::string& name) {
  return farm::parseJobFile(std::string(VOLFARM_SOURCE_DIR) + "/examples/" + name + ".xml");
}

// The Gaussian transfer function of the first keyframe of examples/NAME.xml.
inline farm::GaussianTransfer exampleTransfer(const std::string& name) {
  const farm::JobSpec job = exampleJob(name);
  const int n = job.transfer.curves;
  std::vector<farm::Color> colors(static_cast<size_t>(n));
  std::vector<float> alphas(static_cast<size_t>(n), 0.0f);
  for (const farm::RangeSpec& r : job.keyframes.front().ranges) {
    colors[size_t(r.index)] = r.color;
    alphas[size_t(r.index)] = r.alpha;
  }
  return farm::GaussianTransfer(n, job.transfer.sigma, colors, alphas);
}

}  // namespace bench
