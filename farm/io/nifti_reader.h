// NIfTI-1 single-file volumes (.nii, .nii.gz; magic "n+1"). Spacing from
// pixdim[1..3] (anisotropic kept), scl_slope/scl_inter applied when the slope
// is not 0, byte order detected from sizeof_hdr. Orientation (qform/sform) is
// not applied: voxels stay in file order.
#pragma once

#include <string>

#include "farm/io/dense_volume.h"

namespace farm {

DenseVolume readNifti(const std::string& path);

}  // namespace farm
