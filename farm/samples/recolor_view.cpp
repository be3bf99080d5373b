#include "farm/samples/recolor_view.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "farm/samples/depth_layers.h"   // decodeDepth
#include "farm/samples/recolor.h"
#include "farm/samples/sample_layout.h"
#include "farm/samples/strip_packing.h"  // packedOpacity

namespace farm {

namespace {

void checkView(const std::vector<ImageRGB8>& strips, const Rect2i& rect, const std::vector<Color>& colors,
               const std::vector<float>& alphas) {
  const int curves = int(colors.size());
  if (curves < 1 || alphas.size() != colors.size())
    throw std::invalid_argument("recolorView: need one colour and one opacity per curve");
  if (int(strips.size()) != channelGroups(curves))
    throw std::invalid_argument("recolorView: " + std::to_string(curves) + " curves need " +
                                std::to_string(channelGroups(curves)) + " packed strips, got " +
                                std::to_string(strips.size()));
  for (const ImageRGB8& s : strips)
    if (rect.empty() || rect.x0 < 0 || rect.y0 < 0 || rect.x1 > s.width || rect.y1 > s.height)
      throw std::invalid_argument("recolorView: view " + rect.toString() + " lies outside a " +
                                  std::to_string(s.width) + "x" + std::to_string(s.height) + " strip");
}

// Calls pixel(x, y, intensities) for every pixel of the view, which returns its colour.
template <class PixelColor>
ImageRGB8 eachPixel(const std::vector<ImageRGB8>& strips, const Rect2i& rect, int curves, PixelColor pixel) {
  ImageRGB8 out;
  out.width = rect.width();
  out.height = rect.height();
  out.rgb.resize(size_t(out.width) * size_t(out.height) * 3);
  auto byte = [](float v) { return uint8_t(std::lround(clamp01(v) * 255.0f)); };  // as toRGB8
  std::vector<float> intensity(static_cast<size_t>(curves));
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      for (int c = 0; c < curves; ++c) intensity[size_t(c)] = packedOpacity(strips, c, rect.x0 + x, rect.y0 + y);
      const Color col = pixel(rect.x0 + x, rect.y0 + y, intensity.data());
      uint8_t* p = &out.rgb[(size_t(y) * out.width + x) * 3];
      p[0] = byte(col.r);
      p[1] = byte(col.g);
      p[2] = byte(col.b);
    }
  return out;
}

}  // namespace

ImageRGB8 recolorView(const std::vector<ImageRGB8>& strips, const Rect2i& rect, const std::vector<Color>& colors,
                      const std::vector<float>& alphas) {
  checkView(strips, rect, colors, alphas);
  return eachPixel(strips, rect, int(colors.size()),
                   [&](int, int, const float* intensity) { return recolorPixel(intensity, colors, alphas); });
}

ImageRGB8 recolorViewInDepthOrder(const std::vector<ImageRGB8>& strips, const std::vector<DepthStripImage>& depth,
                                  const Rect2i& rect, const std::vector<Color>& colors,
                                  const std::vector<float>& alphas) {
  checkView(strips, rect, colors, alphas);
  if (depth.size() != colors.size())
    throw std::invalid_argument("recolorViewInDepthOrder: need one depth strip per curve, got " +
                                std::to_string(depth.size()) + " for " + std::to_string(colors.size()));
  for (const DepthStripImage& d : depth)
    if (rect.x1 > d.width || rect.y1 > d.height || d.codes.size() != size_t(d.width) * size_t(d.height))
      throw std::invalid_argument("recolorViewInDepthOrder: view " + rect.toString() + " lies outside a " +
                                  std::to_string(d.width) + "x" + std::to_string(d.height) + " depth strip");
  std::vector<float> depths(colors.size());
  return eachPixel(strips, rect, int(colors.size()), [&](int x, int y, const float* intensity) {
    for (size_t c = 0; c < depth.size(); ++c)
      depths[c] = decodeDepth(depth[c].codes[size_t(y) * size_t(depth[c].width) + size_t(x)]);
    return recolorPixelInDepthOrder(intensity, depths.data(), colors, alphas);
  });
}

}  // namespace farm
