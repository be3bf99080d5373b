// Recolouring the object movie offline, per pixel: from what a sample set
// stores of each curve (CurveSample, decoded from the strips) and a user's
// colour C_i and opacity alpha_i per curve, the colour the farm's render with
// that transfer function would show (docs/explorer.md, "Recolouring";
// tests/explorer/fidelity_test.py measures it against farm-render).
//
// Curve i at opacity alpha_i has optical depth x_i = tau_i * k_i,
// k_i = opacityScale(alpha_i, peak) (map_coding.h), and colour
//   C_i' = C_i (1 - up_i - down_i) + C_(i+1) up_i + C_(i-1) down_i
// (the farm interpolates colour between the nodes C_i; up and down are the
// curve's material's mean hat weights of the neighbouring nodes, C_(-1) = C_0
// and C_N = C_(N-1) as the farm's colour is constant beyond the end nodes).
//
//   Depth order (sets with depth layers): each curve is two layers, its first
//   run (x_i * share_i at runDepth_i) and the rest (x_i * (1 - share_i) at
//   restDepth_i); the 2N layers, sorted by depth (a stable sort: ties in curve
//   order, a curve's run before its rest), are composited front to back,
//   layer j of opacity O_j = 1 - exp(-x_j):
//     C = sum_j T_j O_j C_j',  T_j = prod_(l < j) (1 - O_l).
//   Mix (sets without): the curves as one even medium,
//     C = (1 - exp(-X)) sum_i x_i C_i' / X,  X = sum_i x_i (X = 0: black).
// Both darken as the opacities drop, as the farm's render does. Every
// opacity 0 gives black, never NaN.
#pragma once

#include <vector>

#include "farm/core/vec.h"

namespace farm {

enum class RecolorBlend { Mix, DepthOrder };

// One curve at one pixel, as a viewer decodes it.
struct CurveSample {
  double tau = 0;                      // optical depth at the set's peak opacity
  double runShare = 1;                 // depth order: the share of tau in the first run
  float runDepth = 2, restDepth = 2;   // depth order: normalised depths (2: behind everything)
  float up = 0, down = 0;              // colour moments
};

// The colour moments of a curve crossed evenly, for sets without layers:
// sigma (N + 1) / sqrt(2 pi) each way.
float evenCrossingMoment(float sigma, int curves);

// One user colouring of a set: per curve colour, and the factor k_i.
struct Recoloring {
  std::vector<Color> colors;
  std::vector<double> scales;
  Recoloring(std::vector<Color> colors, const std::vector<float>& alphas, double peakOpacity);
};

Color recolorPixel(const CurveSample* curves, const Recoloring& r, RecolorBlend blend);

}  // namespace farm
