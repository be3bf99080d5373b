// One sample set out of the parts of a chunked samples job (each part a
// complete sample folder for some time steps, with its own manifest): the
// folder a single farm-render run writes, with one manifest.
#pragma once

#include <string>
#include <vector>

namespace farm {

struct SampleMergeResult {
  int timesteps = 0;
  int files = 0;  // strips, manifests not counted
};

// The parts must come from the same job (every manifest field equal but the
// time steps and their files) and hold disjoint time steps. Files are hard
// linked (copied across file systems), so the parts stay intact until the
// caller removes them. The output folder must not exist or be empty; it is
// staged beside itself and renamed when complete. Throws std::runtime_error
// naming the part and the difference.
SampleMergeResult mergeSampleSets(const std::vector<std::string>& parts, const std::string& output);

}  // namespace farm
