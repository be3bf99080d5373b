#include "farm/transfer/segment_table.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "farm/transfer/preintegrated_table.h"

namespace farm {

SegmentTable::SegmentTable(const PreIntegratedTable& pre, int resolution)
    : r_(resolution), planes_(4 * size_t(resolution) * size_t(resolution)) {
  const size_t n = size_t(r_) * size_t(r_);
  const float scale = 1.0f / float(r_ - 1);
  tbb::parallel_for(0, r_, [&](int f) {
    for (int b = 0; b < r_; ++b) {
      // PreIntegratedClassify::at of the whole segment.
      const PreIntegratedTable::Segment s = pre.segment(float(f) * scale, float(b) * scale, pre.step());
      const double a = s.depth > 0 ? -std::expm1(-s.depth) : 0.0;
      const size_t e = size_t(f) * size_t(r_) + size_t(b);
      planes_[e] = float(s.color.r * a);
      planes_[n + e] = float(s.color.g * a);
      planes_[2 * n + e] = float(s.color.b * a);
      planes_[3 * n + e] = float(a);
    }
  });
}

}  // namespace farm
