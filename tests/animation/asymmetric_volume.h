// A volume with nothing symmetric about it, for camera tests where a turned
// or flipped picture must show: on 40^3 voxels, a bar along +x, a big ball
// towards +y, a small dim one low towards -x -y, and a cap on top towards +x.
// Values 0..1 with empty space 0.
#pragma once

#include <algorithm>
#include <cmath>

#include "farm/io/dense_volume.h"

namespace farm::test {

inline DenseVolume asymmetricVolume() {
  DenseVolume v;
  v.dims = {40, 40, 40};
  v.values.resize(size_t(v.dims.volume()));
  auto ball = [](int i, int j, int k, float cx, float cy, float cz, float r) {
    const float d = std::sqrt((i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz));
    return std::clamp(r - d, 0.0f, 1.0f);
  };
  for (int k = 0; k < v.dims.z; ++k)
    for (int j = 0; j < v.dims.y; ++j)
      for (int i = 0; i < v.dims.x; ++i) {
        float s = (i > 20 && i < 37 && std::abs(j - 20) < 3 && std::abs(k - 20) < 3) ? 1.0f : 0.0f;
        s = std::max(s, ball(i, j, k, 18, 30, 22, 7));
        s = std::max(s, 0.6f * ball(i, j, k, 10, 10, 13, 4));
        s = std::max(s, 0.8f * ball(i, j, k, 28, 16, 33, 3.5f));
        v.values[v.index(i, j, k)] = s;
      }
  return v;
}

}  // namespace farm::test
