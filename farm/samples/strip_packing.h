// Packing per-curve maps into RGB strips (thesis 6.4.3): the N greyscale maps of
// a ring's views go three per RGB image (curve 3g -> R, 3g+1 -> G, 3g+2 -> B of
// group g; a missing channel stays 0), and the views of the ring sit side by
// side in azimuth order (SampleLayout::viewRect). The bytes are codes
// (map_coding.h): today's sets store each curve's optical depth; put() of an
// opacity map stores the opacity itself, quantised to 8 bits with rounding.
#pragma once

#include <cstdint>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/image/image.h"

namespace farm {

inline uint8_t quantiseOpacity(float a) { return uint8_t(clamp01(a) * 255.0f + 0.5f); }

class PackedStrips {
 public:
  PackedStrips(int curves, int views, int viewWidth, int viewHeight);

  // View v's opacity map of curve c from a rendered frame: its alpha channel
  // is the accumulated opacity.
  void put(int view, int curve, const PartialImage& opacityMap);
  // Every curve's map of one view (maps[c] of curve c), the curves in parallel.
  void put(int view, const std::vector<PartialImage>& opacityMaps);
  // The same from plain opacities, row-major viewWidth x viewHeight.
  void put(int view, int curve, const std::vector<float>& opacity);
  // Codes as they are, row-major viewWidth x viewHeight.
  void putCodes(int view, int curve, const std::vector<uint8_t>& codes);

  // One RGB strip per channel group (channelGroups(curves) of them).
  const std::vector<ImageRGB8>& strips() const { return strips_; }
  int curves() const { return curves_; }

 private:
  uint8_t& at(int view, int curve, int x, int y);
  int curves_, views_, w_, h_;
  std::vector<ImageRGB8> strips_;
};

// The opacity (0..1) of curve c at strip pixel (x, y), as a viewer reads it.
float packedOpacity(const std::vector<ImageRGB8>& strips, int curve, int x, int y);

// An RGB strip of `views` views (colour strips), black.
ImageRGB8 makeStrip(int views, int viewWidth, int viewHeight);
// Copies a view into its rectangle of a strip.
void blitView(ImageRGB8& strip, const Rect2i& rect, const ImageRGB8& view);
// The view in rectangle `rect` of a strip, as an image of its own.
ImageRGB8 copyView(const ImageRGB8& strip, const Rect2i& rect);

}  // namespace farm
