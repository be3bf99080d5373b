// An independent check of the inner loop (packet_marcher-inl.h) that is
// neither of its widths: the same image model computed plainly in double,
// pixel by pixel, with none of the loop's machinery (no bricks or brick pool
// offsets, no skipping, no lanes, no tables laid out for gathers, no
// pipelining). It reads voxels through BrickVolume::voxel() and interpolates
// them itself; it classifies from the transfer table's entries (point) or its
// pre-integrated segment; it shades with its own Blinn-Phong in double and
// takes the gradient by central differences of its own reconstruction (the
// settings must ask for central differences; it throws otherwise); it
// composites surface hits (SurfaceScene's, the same query) in t order with
// the pieces; shadows come from the light volume's own lookup.
//
// For one renderer holding the whole volume. Slow (tests on small volumes);
// tests/farm/reference_march_test.cpp measures both widths against it.
#pragma once

#include "farm/image/image.h"
#include "farm/render/camera.h"
#include "farm/render/raycaster.h"
#include "farm/transfer/transfer_table.h"

namespace farm {

PartialImage marchInDouble(const FrameVolume& volume, const Camera& camera, const TransferTable& tf,
                           const RenderSettings& settings, const FrameEffects& effects = {});

}  // namespace farm
