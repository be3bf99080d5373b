#include "farm/io/volume_import.h"

#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "farm/io/nifti_reader.h"
#include "farm/io/nrrd_reader.h"

namespace farm {

bool parseVolumeFormat(const std::string& name, VolumeFormat& out) {
  if (name == "raw") out = VolumeFormat::Raw;
  else if (name == "nrrd" || name == "nhdr") out = VolumeFormat::Nrrd;
  else if (name == "nifti" || name == "nii") out = VolumeFormat::Nifti;
  else return false;
  return true;
}

std::string volumeFormatName(VolumeFormat f) {
  switch (f) {
    case VolumeFormat::Raw: return "raw";
    case VolumeFormat::Nrrd: return "nrrd";
    case VolumeFormat::Nifti: return "nifti";
  }
  return "?";
}

VolumeFormat detectVolumeFormat(const std::string& path) {
  std::string p = path;
  std::transform(p.begin(), p.end(), p.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  const auto endsWith = [&](const char* s) {
    const std::string e(s);
    return p.size() >= e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0;
  };
  if (endsWith(".nii") || endsWith(".nii.gz")) return VolumeFormat::Nifti;
  if (endsWith(".nrrd") || endsWith(".nhdr")) return VolumeFormat::Nrrd;
  if (endsWith(".raw") || endsWith(".bin") || endsWith(".den")) return VolumeFormat::Raw;
  throw std::runtime_error(path + ": unknown volume format (extensions: .raw .nrrd .nhdr .nii .nii.gz; "
                                  "or give --format raw|nrrd|nifti)");
}

DenseVolume importVolume(const std::string& path, VolumeFormat format, const RawLayout& raw) {
  switch (format) {
    case VolumeFormat::Raw: return readRaw(path, raw);
    case VolumeFormat::Nrrd: return readNrrd(path);
    case VolumeFormat::Nifti: return readNifti(path);
  }
  throw std::logic_error("importVolume: unknown format");
}

}  // namespace farm
