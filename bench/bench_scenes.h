// What the benchmarks render: the transfer functions of the examples, read
// from examples/*.xml, so a bench measures exactly what a user's job renders.
#pragma once

#include <string>
#include <vector>

#include "farm/job/job_parser.h"
#include "farm/transfer/transfer_function.h"

namespace bench {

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
