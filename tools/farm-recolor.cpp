// farm-recolor: recolours one view of a sample-image set offline, as a viewer
// does, with the recolour formulas (farm/samples/recolor.h):
//   farm-recolor OUT/manifest.json --time 0 --ring 2 --view 5
//       --color 1=#3060c0 --alpha 1=0.5 --color 4=#f0a030 --alpha 4=1 -o view.png
// A curve without --color takes the default palette colour; a curve without
// --alpha has opacity 0 once any --alpha is given, else 1 (all curves on).
// --blend: depth (the subranges in depth order, for sets with depth layers),
// weighted (the subranges mixed evenly, whatever their depth), auto (depth
// when the set has layers).
// The explorer page recolours the same way (docs/explorer.md).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "farm/image/image_io.h"
#include "farm/samples/manifest.h"
#include "farm/samples/recolor_view.h"
#include "farm/transfer/transfer_function.h"

namespace {

// "i=value" -> (i, value); throws with the option's name on a bad form.
std::pair<int, std::string> indexed(const std::string& arg, const char* option, int curves) {
  const size_t eq = arg.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::runtime_error(std::string(option) + " " + arg + ": expected CURVE=VALUE");
  size_t used = 0;
  int i = -1;
  try {
    i = std::stoi(arg.substr(0, eq), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != eq || i < 0 || i >= curves)
    throw std::runtime_error(std::string(option) + " " + arg + ": curve must be 0.." + std::to_string(curves - 1));
  return {i, arg.substr(eq + 1)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Recolour one view of a sample-image set (volfarm samples job output)"};
  app.set_version_flag("--version", farm::versionLine("farm-recolor"));
  std::string manifestPath, output;
  int time = -1, ringIndex = 0, viewIndex = 0, quality = 90;
  std::vector<std::string> colorArgs, alphaArgs;
  app.add_option("manifest", manifestPath, "manifest.json or the sample set's folder")->required();
  app.add_option("--time,-t", time, "dataset time step (default: the first in the manifest)");
  app.add_option("--ring,-r", ringIndex, "ring index (0 = nearest the +z pole)");
  app.add_option("--view,-v", viewIndex, "view index in the ring (azimuth order)");
  app.add_option("--color,-c", colorArgs, "CURVE=#rrggbb, repeatable");
  app.add_option("--alpha,-a", alphaArgs, "CURVE=opacity (>= 0), repeatable");
  app.add_option("--quality", quality, "JPEG quality when -o ends in .jpg")->check(CLI::Range(1, 100));
  app.add_option("-o,--output", output, "output image (.png or .jpg)")->required();
  std::string blend = "auto";
  app.add_option("--blend", blend, "depth | weighted (mixed evenly) | auto (depth when the set has depth layers)")
      ->check(CLI::IsMember({"auto", "weighted", "depth"}));
  std::string logLevel = "info";
  app.add_option("--log-level", logLevel, "trace|debug|info|warn|error|off");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(logLevel));

  try {
    const farm::SampleManifest m = farm::readManifest(manifestPath);
    if (blend == "depth" && !m.depthLayers)
      throw std::runtime_error("--blend depth: this set has no depth layers (render it with <samples depth=\"true\">, the default)");
    const std::filesystem::path folder = std::filesystem::path(
        std::filesystem::is_directory(manifestPath) ? manifestPath + "/x" : manifestPath).parent_path();
    if (time < 0) time = m.timesteps.front();
    const int slot = m.timestepSlot(time);
    const farm::ManifestRing& ring = m.ring(ringIndex);
    if (viewIndex < 0 || viewIndex >= int(ring.views.size()))
      throw std::runtime_error("ring " + std::to_string(ringIndex) + " has views 0.." +
                               std::to_string(ring.views.size() - 1) + ", not " + std::to_string(viewIndex));

    std::vector<farm::Color> colors;
    for (int i = 0; i < m.curves; ++i) colors.push_back(farm::defaultCurveColor(i, m.curves));
    std::vector<float> alphas(size_t(m.curves), alphaArgs.empty() ? 1.0f : 0.0f);
    for (const std::string& a : colorArgs) {
      const auto [i, hex] = indexed(a, "--color", m.curves);
      if (!farm::Color::fromHex(hex, colors[size_t(i)]))
        throw std::runtime_error("--color " + a + ": colour must be #rrggbb");
    }
    for (const std::string& a : alphaArgs) {
      const auto [i, value] = indexed(a, "--alpha", m.curves);
      char* end = nullptr;
      const float v = std::strtof(value.c_str(), &end);
      if (value.empty() || *end != 0 || !(v >= 0)) throw std::runtime_error("--alpha " + a + ": opacity must be a number >= 0");
      alphas[size_t(i)] = v;
    }

    const bool depthOrder = blend == "depth" || (blend == "auto" && m.depthLayers);
    const farm::RingStrips strips = farm::readRingStrips(m, folder.string(), ring, slot);
    const farm::ImageRGB8 img = farm::recolorView(m, strips, ring.views[size_t(viewIndex)], colors, alphas,
                                                  depthOrder ? farm::RecolorBlend::DepthOrder : farm::RecolorBlend::Mix);
    std::string ext = std::filesystem::path(output).extension().string();
    for (char& ch : ext) ch = char(std::tolower((unsigned char)ch));
    if (ext == ".jpg" || ext == ".jpeg") farm::writeJpeg(output, img, quality);
    else if (ext == ".png") farm::writePng(output, img);
    else throw std::runtime_error("-o " + output + ": the output must end in .png or .jpg");
    spdlog::info("wrote {} ({}x{}): time step {}, ring {} (zenith {}), view {} (azimuth {}), {}", output, img.width,
                 img.height, time, ringIndex, ring.zenith, viewIndex, ring.azimuths[size_t(viewIndex)],
                 depthOrder ? "subranges in depth order" : "subranges mixed evenly");
  } catch (const std::exception& e) {
    spdlog::error("farm-recolor: {}", farm::boundedText(e.what()));
    return 1;
  }
  return 0;
}
