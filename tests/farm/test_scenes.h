// Small volumes, transfer functions and checks shared by the farm tests.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <memory>

#include "farm/image/image.h"
#include "farm/job/scene_spec.h"
#include "farm/render/raycaster.h"
#include "farm/transfer/transfer_table.h"
#include "farm/volume/brick_volume.h"

namespace farmtest {

// A volume of dims^3 voxels filled by f(i, j, k), value range [vmin, vmax].
std::shared_ptr<farm::BrickVolume> volumeOf(int dims, const std::function<float(int, int, int)>& f, float vmin = 0,
                                            float vmax = 1);
// A transfer function of constant colour and per-voxel opacity for values above `threshold`.
farm::TransferTable constantTable(farm::Color c, float alpha, double step, float threshold = -1);
// A Gaussian table with every curve visible in the default palette.
farm::TransferTable gaussianTable(int curves, float sigma, float alpha, double step);

farm::PartialImage renderView(const farm::BrickVolume& v, const farm::TransferTable& tf, float azimuth, float zenith,
                              int size, farm::RenderSettings s, farm::RenderStats* stats = nullptr);

// A scene light that is not the headlight (coloured, from the upper left,
// other Blinn-Phong parameters, a non-integer shininess), a clip plane and a
// cut-away (several kept spans per ray), in unit coordinates.
farm::SceneSpec sceneLightAndClipping();

// Root mean square difference of all four channels over the frame.
double rmse(const farm::PartialImage& a, const farm::PartialImage& b);
// Every pixel finite, 0 <= alpha <= 1 and 0 <= colour <= alpha.
::testing::AssertionResult premultipliedValid(const farm::PartialImage& img);
double meanAlpha(const farm::PartialImage& img);

}  // namespace farmtest
