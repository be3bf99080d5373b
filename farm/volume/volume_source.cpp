#include "farm/volume/volume_source.h"

namespace farm {

// Without better knowledge every brick costs the same.
std::vector<float> VolumeSource::brickWeights() const {
  return std::vector<float>(size_t(info().brickGrid().volume()), 1.0f);
}

}  // namespace farm
