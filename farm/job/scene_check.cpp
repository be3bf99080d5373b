#include "farm/job/scene_check.h"

#include <sstream>

#include "farm/scene/clip_region.h"

namespace farm {

bool sceneNeedsVolumeCheck(const JobSpec& job) {
  return !job.scene.isosurfaces.empty() || job.scene.hasClipping();
}

void checkScene(const JobSpec& job, const VolumeInfo& info) {
  const SceneSpec& s = job.scene;
  for (const IsosurfaceSpec& iso : s.isosurfaces) {
    if (iso.normalized) continue;  // [0, 1], checked by the parser
    if (iso.value < info.valueMin || iso.value > info.valueMax) {
      std::ostringstream os;
      os << "isosurface value=\"" << iso.value << "\" is outside the dataset's value range [" << info.valueMin << ", "
         << info.valueMax << "] (or give normalized=\"true\" and a value in [0, 1])";
      throw JobError(job.sourceFile, iso.line, os.str());
    }
  }
  if (!s.hasClipping()) return;
  const ClipRegion clip = ClipRegion::fromScene(s, info);
  // The box of the voxels' centres: clipping that keeps none of them removes all data.
  Bounds3f domain{{0, 0, 0}, toFloat(info.dims - Vec3i{1, 1, 1})};
  for (int a = 0; a < 3; ++a)
    if (info.dims[a] < 2) domain.lo[a] = -0.5f, domain.hi[a] = 0.5f;  // a flat axis: a slab, not nothing
  int culprit = -1;
  if (clip.removesAll(domain, &culprit)) {
    const int planes = int(s.clipPlanes.size());
    if (culprit < planes)
      throw JobError(job.sourceFile, s.clipPlanes[size_t(culprit)].line,
                     "clip-plane removes all that is left of the volume (it keeps the side its normal points into; "
                     "the voxels' centres span " + domain.toString() + " in index coordinates)");
    throw JobError(job.sourceFile, s.cutAways[size_t(culprit - planes)].line,
                   "cut-away removes all of the volume that the clip planes leave (the voxels' centres span " +
                       domain.toString() + " in index coordinates)");
  }
}

}  // namespace farm
