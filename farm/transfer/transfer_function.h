// Transfer functions: normalised value x in [0, 1] -> colour and opacity.
//
// Opacity here is per unit length (one voxel); the ray caster corrects it for
// its step (transfer_table.h). All three kinds bake into one TransferTable, so
// the inner loop is the same whichever the job uses.
#pragma once

#include <vector>

#include "farm/core/vec.h"
#include "farm/job/job_spec.h"

namespace farm {

struct ColorAlpha {
  Color color;
  float alpha = 0;
};

// The Gaussian-subrange function of the design (thesis 6.4.6):
//   alpha(x) = clamp(sum_i alpha_i exp(-(x - c_i)^2 / (2 sigma^2)), 0, 1),
//   c_i = (i + 1) / (N + 1); colour linear between the nodes (c_i, C_i),
//   constant beyond the first and last node.
class GaussianTransfer {
 public:
  GaussianTransfer(int curves, float sigma, std::vector<Color> colors, std::vector<float> alphas);
  // The opacity map of curve i alone (sample images): white, peak `peak`.
  static GaussianTransfer singleCurve(int curves, float sigma, int i, float peak = 1);
  // Curves coloured from a default palette, each with opacity `alpha`.
  static GaussianTransfer withDefaultColors(int curves, float sigma, float alpha);

  int curves() const { return int(alphas_.size()); }
  float sigma() const { return sigma_; }
  static float center(int i, int curves) { return float(i + 1) / float(curves + 1); }
  float opacity(float x) const;
  Color color(float x) const;
  ColorAlpha operator()(float x) const { return {color(x), opacity(x)}; }

 private:
  float sigma_;
  std::vector<Color> colors_;
  std::vector<float> alphas_;
};

// Piecewise-linear colour and opacity between sorted points (value, colour, alpha).
class PiecewiseTransfer {
 public:
  explicit PiecewiseTransfer(std::vector<TransferPoint> points);
  ColorAlpha operator()(float x) const;

 private:
  std::vector<TransferPoint> points_;
};

// Default palette colour of curve i of n (a perceptual blue-to-yellow ramp).
Color defaultCurveColor(int i, int n);

}  // namespace farm
