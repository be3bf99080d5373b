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
const char* toString(Compositing c) {
  switch (c) {
    case Compositing::Auto: return "auto";
    case Compositing::BinarySwap: return "binary-swap";
    case Compositing::RadixK: return "radix-k";
    case Compositing::DirectSend: return "direct-send";
    case Compositing::SharedMemory: return "shared-memory";
  }
  return "?";
}
const char* toString(Balance b) { return b == Balance::Static ? "static" : "view"; }

namespace {
template <class E>
std::map<std::string, E> byName(std::initializer_list<E> all) {
  std::map<std::string, E> m;
  for (E e : all) m.emplace(toString(e), e);
  return m;
}
}  // namespace

const std::map<std::string, Compositing>& compositingByName() {
  static const auto m = byName({Compositing::Auto, Compositing::BinarySwap, Compositing::RadixK,
                                Compositing::DirectSend, Compositing::SharedMemory});
  return m;
}
const std::map<std::string, Balance>& balanceByName() {
  static const auto m = byName({Balance::View, Balance::Static});
  return m;
}

}  // namespace farm
