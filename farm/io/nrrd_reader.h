// NRRD volumes (teem's format): attached (.nrrd) and detached (.nhdr + data
// file) headers, 3 dimensions, encodings raw, gzip and ascii, spacing from
// "spacings" or the lengths of "space directions".
#pragma once

#include <string>

#include "farm/io/dense_volume.h"

namespace farm {

DenseVolume readNrrd(const std::string& path);

}  // namespace farm
