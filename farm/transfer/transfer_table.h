// A transfer function baked for one step size: the ray caster's only view of it.
//
// Opacity correction for a step of dt voxels: alpha_dt = 1 - (1 - alpha)^dt,
// evaluated as -expm1(dt * log1p(-alpha)) in double, which stays exact for
// tiny steps (no 1 - (1 - tiny) cancellation) and gives 1 for alpha = 1.
// Entries are premultiplied (colour * alpha_dt) and interpolated linearly.
// Opacities below kOpacityFloor count as zero, in the table and in the
// empty-space test alike, so skipping a span never changes the image.
// Normalised values outside [0, 1] are empty space (VolumeInfo, "Value range").
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "farm/transfer/preintegrated_table.h"
#include "farm/transfer/transfer_function.h"

namespace farm {

struct StepSample {
  float r, g, b;   // premultiplied colour of one step
  double alpha;    // opacity of one step
};

class TransferTable {
 public:
  static constexpr int kEntries = PreIntegratedTable::kEntries;
  static constexpr float kOpacityFloor = 1e-6f;  // per voxel

  TransferTable() = default;
  // `tf` maps normalised value to colour and opacity per voxel; dt is the step in voxels.
  TransferTable(const std::function<ColorAlpha(float)>& tf, double dt);

  double step() const { return dt_; }

  // Normalised values further than this outside [0, 1] are empty space (no
  // opacity): a background outside the value range. Within it, x is clamped:
  // the slack absorbs the rounding of interpolation between range-end voxels.
  static constexpr float kRangeSlack = 1e-6f;
  static bool isEmpty(float x) { return !(x >= -kRangeSlack && x <= 1 + kRangeSlack); }  // NaN too

  // Step colour and opacity at normalised value x; zero where x is empty.
  StepSample lookup(float x) const {
    if (isEmpty(x)) return {0, 0, 0, 0};
    x = x > 0 ? (x < 1 ? x : 1) : 0;
    const float f = x * float(kEntries - 1);
    int i = int(f);
    if (i >= kEntries - 1) i = kEntries - 2;
    const float t = f - float(i);
    const StepSample& a = table_[size_t(i)];
    const StepSample& b = table_[size_t(i) + 1];
    // Entries hold float values (transfer_table.cpp), so the opacity is
    // interpolated in float too, as the vector code does (6e-8 relative).
    const float alpha = float(a.alpha) + (float(b.alpha) - float(a.alpha)) * t;
    return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t, double(alpha)};
  }
  // The baked entries (kEntries; lookup interpolates between i and i + 1), for vector code.
  const StepSample* entries() const { return table_.data(); }
  // Straight (not premultiplied) colour at x, for shading.
  Color color(float x) const;

  // Per-voxel opacity and straight colour of entry i (what pre-integration integrates).
  double voxelAlpha(int i) const { return voxelAlpha_[size_t(i)]; }
  // Per-voxel opacity at normalised value x (linear between entries; 0 where x is empty).
  double voxelAlphaAt(float x) const {
    if (isEmpty(x)) return 0;
    const float f = (x > 0 ? (x < 1 ? x : 1) : 0) * float(kEntries - 1);
    const int i = std::min(int(f), kEntries - 2);
    return voxelAlpha_[size_t(i)] + (voxelAlpha_[size_t(i) + 1] - voxelAlpha_[size_t(i)]) * double(f - float(i));
  }
  const Color& straight(int i) const { return straight_[size_t(i)]; }

  // Adds the pre-integrated tables of this function and step (O(entries)).
  void preIntegrate() { pre_ = std::make_shared<const PreIntegratedTable>(*this); }
  const PreIntegratedTable* preIntegrated() const { return pre_.get(); }

  // True when every value in [x0, x1] maps to zero opacity (empty values
  // included): spans of it can be skipped.
  bool transparentOver(float x0, float x1) const;

  // The per-step opacity for a per-voxel opacity: the formula above.
  static double correctOpacity(double alpha, double dt) {
    if (alpha <= 0) return 0;
    if (alpha >= 1) return 1;
    return -std::expm1(dt * std::log1p(-alpha));
  }

 private:
  double dt_ = 1;
  std::vector<StepSample> table_;
  std::vector<Color> straight_;
  std::vector<int> opaquePrefix_;  // number of non-zero entries in [0, i]
  std::vector<double> voxelAlpha_;
  std::shared_ptr<const PreIntegratedTable> pre_;
};

}  // namespace farm
