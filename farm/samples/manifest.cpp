#include "farm/samples/manifest.h"

#include "farm/render/camera.h"
#include "farm/samples/depth_layers.h"
#include "farm/samples/map_coding.h"
#include "farm/samples/packed_jpeg.h"
#include "farm/transfer/transfer_function.h"
#include "farm/volume/generators.h"

namespace farm {

std::vector<std::string> ManifestFiles::allFiles() const {
  std::vector<std::string> names = curveGroups;
  if (!color.empty()) names.push_back(color);
  names.insert(names.end(), depth.begin(), depth.end());
  for (const std::vector<std::string>& kind : layers) names.insert(names.end(), kind.begin(), kind.end());
  return names;
}

const ManifestRing& SampleManifest::ring(int index) const {
  for (const ManifestRing& r : rings)
    if (r.index == index) return r;
  throw std::out_of_range("no ring " + std::to_string(index) + " (the manifest has " + std::to_string(rings.size()) +
                          ")");
}

int SampleManifest::timestepSlot(int t) const {
  for (size_t i = 0; i < timesteps.size(); ++i)
    if (timesteps[i] == t) return int(i);
  std::string have;
  for (int s : timesteps) have += (have.empty() ? "" : " ") + std::to_string(s);
  throw std::out_of_range("no time step " + std::to_string(t) + " (the manifest has: " + have + ")");
}

namespace {

// The variable, its units and the transfer function's axis in data values,
// and the steps' physical time: what a viewer shows beside the pictures.
void describeValues(const DatasetSpec& d, const VolumeInfo& info, SampleManifest& m) {
  if (d.source == DatasetSource::Vdb) {
    const size_t colon = info.name.rfind(':');  // "file.vdb:grid" (vdb_file.cpp)
    m.variable = colon == std::string::npos ? d.grid : info.name.substr(colon + 1);
  } else {
    m.variable = generatorQuantity(d.source);
  }
  m.units = d.units;
  // The value range, or a flat range widened as the renderer widens it (brick_volume.h).
  const Normalisation n = info.normalisation();
  const bool flat = !(info.valueMax > info.valueMin);
  m.axisMin = flat ? n.lo : info.valueMin;
  m.axisMax = flat ? float(double(n.lo) + 1.0 / double(n.invSpan)) : info.valueMax;
  m.hasTime = d.timePerStep.has_value();
  m.timeStart = d.timeStart;
  m.timePerStep = d.timePerStep.value_or(1);
  m.timeUnits = d.timeUnits;
}

}  // namespace

SampleManifest makeSampleManifest(const JobSpec& job, const VolumeInfo& info, const SampleLayout& l) {
  SampleManifest m;
  m.job = job.name;
  m.datasetName = info.name;
  m.datasetSource = toString(job.dataset.source);
  m.datasetPath = job.dataset.path;
  m.datasetGrid = job.dataset.grid;
  m.dims = info.dims;
  m.spacing = info.spacing;
  m.valueMin = info.valueMin;
  m.valueMax = info.valueMax;
  m.datasetTimesteps = job.dataset.source == DatasetSource::Vdb ? int(job.dataset.files.size()) : job.dataset.timesteps;
  m.fovDegrees = Camera::kFovDegrees;
  m.zoom = 1;
  m.width = l.width;
  m.height = l.height;
  m.jpegQuality = job.samples.jpegQuality;
  m.mapQuality = mapJpegQuality(job.samples.jpegQuality);
  m.colorTransform = stripJpegColorTransform();
  m.zenithSteps = l.zenithSteps;
  m.azimuthSteps = l.azimuthSteps;
  m.poleAware = l.poleAware;
  m.views = l.views();
  m.pixelsPerTimestep = l.pixelsPerTimestep();
  m.fullLayoutPixels = l.fullLayoutPixels();
  m.curves = l.curves;
  m.sigma = job.transfer.sigma;
  m.peakOpacity = kMapPeakOpacity;
  m.opticalDepthMaps = true;
  m.tau0 = kOpticalDepthCode.tau0;
  m.tauMax = kOpticalDepthCode.tauMax;
  for (int i = 0; i < l.curves; ++i) m.centres.push_back(GaussianTransfer::center(i, l.curves));
  m.timesteps = l.timesteps;
  m.colorStrips = l.colorStrips;
  if (m.colorStrips) {
    for (int i = 0; i < l.curves; ++i) m.colorRanges.push_back({i, defaultCurveColor(i, l.curves), 0.0f});
    for (const RangeSpec& r : job.keyframes.front().ranges)
      if (r.index >= 0 && r.index < l.curves) m.colorRanges[size_t(r.index)] = r;
  }
  m.depthLayers = l.depthLayers;
  m.runOpacity = kRunVoxelOpacity;
  describeValues(job.dataset, info, m);
  for (size_t ri = 0; ri < l.rings.size(); ++ri) {
    const SampleRing& sr = l.rings[ri];
    ManifestRing r;
    r.index = sr.index;
    r.zenith = sr.zenith;
    r.azimuths = sr.azimuths;
    for (int v = 0; v < sr.views(); ++v) r.views.push_back(l.viewRect(int(ri), v));
    r.stripWidth = l.stripWidth(int(ri));
    r.stripHeight = l.height;
    for (int t : l.timesteps) {
      ManifestFiles f;
      f.timestep = t;
      for (int g = 0; g < channelGroups(l.curves); ++g) f.curveGroups.push_back(curveStripName(t, sr.index, g, l.curves));
      if (l.colorStrips) f.color = colorStripName(t, sr.index);
      if (l.depthLayers)
        for (int k = 0; k < kLayerKinds; ++k) {
          std::vector<std::string>& names = f.layers.emplace_back();
          for (int g = 0; g < channelGroups(l.curves); ++g)
            names.push_back(layerStripName(t, sr.index, layerKindName(layerKind(k)), g, l.curves));
        }
      r.files.push_back(std::move(f));
    }
    m.rings.push_back(std::move(r));
  }
  return m;
}

}  // namespace farm
