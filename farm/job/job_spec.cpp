#include "farm/job/job_spec.h"

namespace farm {

const char* toString(JobKind k) {
  switch (k) {
    case JobKind::Image: return "image";
    case JobKind::Video: return "video";
    case JobKind::Samples: return "samples";
  }
  return "?";
}
const char* toString(DatasetSource s) {
  switch (s) {
    case DatasetSource::MarschnerLobb: return "gen:marschner-lobb";
    case DatasetSource::TaylorGreen: return "gen:taylor-green";
    case DatasetSource::SphereShells: return "gen:sphere-shells";
    case DatasetSource::Vdb: return "vdb";
  }
  return "?";
}
const char* toString(Interpolation i) { return i == Interpolation::Nearest ? "nearest" : "trilinear"; }
const char* toString(Classification c) { return c == Classification::PreIntegrated ? "preintegrated" : "point"; }
const char* toString(Shading s) { return s == Shading::Phong ? "phong" : "none"; }
const char* toString(Gradient g) {
  switch (g) {
    case Gradient::CentralDifferences: return "central-differences";
    case Gradient::Precomputed: return "precomputed";
    case Gradient::Trilinear: return "trilinear";
  }
  return "?";
}
const char* toString(ImageFormat f) {
  switch (f) {
    case ImageFormat::Png: return "png";
    case ImageFormat::Jpeg: return "jpeg";
    case ImageFormat::Raw: return "raw";
  }
  return "?";
}

}  // namespace farm
