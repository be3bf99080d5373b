#include "farm/samples/recolor_view.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "farm/samples/recolor.h"
#include "farm/samples/sample_layout.h"
#include "farm/samples/strip_packing.h"  // packedOpacity

namespace farm {

ImageRGB8 recolorView(const std::vector<ImageRGB8>& strips, const Rect2i& rect, const std::vector<Color>& colors,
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
  ImageRGB8 out;
  out.width = rect.width();
  out.height = rect.height();
  out.rgb.resize(size_t(out.width) * size_t(out.height) * 3);
  auto byte = [](float v) { return uint8_t(std::lround(clamp01(v) * 255.0f)); };  // as toRGB8
  std::vector<float> intensity(static_cast<size_t>(curves));
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      for (int c = 0; c < curves; ++c) intensity[size_t(c)] = packedOpacity(strips, c, rect.x0 + x, rect.y0 + y);
      const Color col = recolorPixel(intensity.data(), colors, alphas);
      uint8_t* p = &out.rgb[(size_t(y) * out.width + x) * 3];
      p[0] = byte(col.r);
      p[1] = byte(col.g);
      p[2] = byte(col.b);
    }
  return out;
}

}  // namespace farm
