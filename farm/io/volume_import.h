// One entry point for every importer: the format is given or told by the
// file extension (.raw, .nrrd, .nhdr, .nii, .nii.gz).
#pragma once

#include <string>

#include "farm/io/dense_volume.h"
#include "farm/io/raw_reader.h"

namespace farm {

enum class VolumeFormat { Raw, Nrrd, Nifti };

// "raw" | "nrrd" | "nifti" (also "nii"); false for anything else.
bool parseVolumeFormat(const std::string& name, VolumeFormat& out);
// By extension; throws std::runtime_error naming the file when unknown.
VolumeFormat detectVolumeFormat(const std::string& path);
std::string volumeFormatName(VolumeFormat f);

// `raw` is used for VolumeFormat::Raw only.
DenseVolume importVolume(const std::string& path, VolumeFormat format, const RawLayout& raw = {});

}  // namespace farm
