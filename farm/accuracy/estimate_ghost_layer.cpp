#include "farm/accuracy/estimate_ghost_layer.h"

#include "farm/accuracy/quality_setting.h"
#include "farm/render/raycaster.h"

namespace farm {

int estimateGhostVoxels(const JobSpec& job) {
  if (!job.quality.estimate) return 0;
  RenderSettings s = RenderSettings::fromJob(job);
  s.classification = Classification::PreIntegrated;
  s.step = 2 * stepLadder().back();
  return ghostVoxels(s);
}

}  // namespace farm
