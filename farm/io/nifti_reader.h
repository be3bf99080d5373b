// NIfTI-1 single-file volumes (.nii, .nii.gz; magic "n+1"). Spacing from
// pixdim[1..3] (anisotropic kept), scl_slope/scl_inter applied when the slope
// is not 0, byte order detected from sizeof_hdr. Orientation (qform/sform) is
// not applied: voxels stay in file order.
#pragma once

#include <cstddef>
#include <string>

#include "farm/io/dense_volume.h"
#include "farm/io/sample_type.h"

namespace farm {

// What a NIfTI-1 header says about the voxels.
struct NiftiLayout {
  Vec3i dims;
  SampleType type = SampleType::UInt8;
  Endian endian = Endian::Little;
  Vec3f spacing{1, 1, 1};
  size_t voxOffset = 352;     // first voxel byte
  float slope = 0, inter = 0;  // applied when slope is finite and not 0 (and not the identity)
};

// Parses the 348-byte header at the start of `bytes` (already inflated);
// `size` is the whole file's, for vox_offset. `path` names the file in errors.
NiftiLayout parseNiftiHeader(const unsigned char* bytes, size_t size, const std::string& path);

// The voxels of an inflated single file `bytes` of `size` bytes.
DenseVolume decodeNifti(const NiftiLayout& layout, const unsigned char* bytes, size_t size, const std::string& path);

DenseVolume readNifti(const std::string& path);

}  // namespace farm
