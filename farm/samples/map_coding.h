// What a sample set stores per curve and pixel, and how, in 8-bit channels
// (docs/explorer.md, "What a sample set stores"; explorer.fidelity_test
// measures the result against farm-render).
//
// Maps: each curve alone at peak opacity kMapPeakOpacity (per voxel), its
// optical depth over the whole ray tau = -ln T (no early termination), in a
// logarithmic code that spans the depths any opacity 0..1 makes visible:
//   code = round(255 * ln(1 + tau / tau0) / ln(1 + tauMax / tau0)).
// The old sets (manifest version 1) stored the opacity 1 - T at peak 1.
//
// A viewer scales a curve's optical depth to opacity alpha by
// opacityScale(alpha, peak) = Li_1.5(alpha) / Li_1.5(peak): the optical depth
// of a ray that crosses the curve's whole Gaussian at a steady rate is
// proportional to Li_1.5(alpha) = sum_k alpha^k / k^1.5, since
// -ln(1 - alpha G) = sum_k (alpha G)^k / k. It is linear in alpha for thin
// curves and grows to zeta(1.5) = 2.612 at alpha = 1, where the Gaussian's
// peak is opaque.
#pragma once

#include <cstdint>

namespace farm {

constexpr float kMapPeakOpacity = 0.5f;

struct OpticalDepthCode {
  double tau0 = 0.02, tauMax = 300;
  uint8_t encode(double tau) const;
  double decode(double code) const;  // code 0..255 (fractional codes of interpolation too)
};
constexpr OpticalDepthCode kOpticalDepthCode{};

// The JPEG quality of the maps' strips: the job's jpeg-quality, at least
// kMinMapJpegQuality. The maps are the error the preview amplifies most (a
// code is 3.8 % of tau, up to 3.6 levels of 255 in colour, where a layer's
// code is a linear 1/255): measured on explorer.fidelity_test's sets, maps at
// 60 cost the sharp shells 13 dB (29.7 dB; 42.7 dB with maps at 100), at 70
// they reach the goal in every row (30.8 dB) for 2-3 % more bytes per set.
constexpr int kMinMapJpegQuality = 70;
constexpr int mapJpegQuality(int jpegQuality) {
  return jpegQuality > kMinMapJpegQuality ? jpegQuality : kMinMapJpegQuality;
}

// A value in [0, 1] as a byte and back (shares, depths, colour moments).
uint8_t encodeUnit(double v);
inline double decodeUnit(double code) { return code / 255.0; }

// The per-voxel opacity above which a piece of a curve's material belongs to
// its first run (the depth layers, farm/render/raycaster.h MapLayers).
constexpr double kRunVoxelOpacity = 1.0 / 255;

// Li_1.5(a) for a in [0, 1] (a series below 1/2, the expansion about 1 above).
double polylog15(double a);
// The factor from a curve's optical depth at `peak` to the one at `alpha`.
double opacityScale(double alpha, double peak);

}  // namespace farm
