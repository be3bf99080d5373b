// The manifest of a sample-image set: everything a viewer needs to find and
// recolour any view of any time step, and nothing it must guess.
//
// One file, manifest.json, written and read with nlohmann-json
// (manifest_json.cpp): the explorer page, farm-recolor and the assembly of a
// chunked samples job all read this one.
//
// Version 2 (today's): the maps store each curve's optical depth at peak
// opacity 0.5 (map_coding.h) and depth layers are five kinds of JPEG strips
// (depth_layers.h). Version 1 (sets written before): the maps store opacity
// at peak 1 and depth layers are one 16-bit PNG per curve; such sets still
// read, and viewers recolour them from what they hold (their manifest.xml
// twin, if any, is ignored).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "farm/core/bounds.h"
#include "farm/job/job_spec.h"
#include "farm/samples/manifest_accuracy.h"
#include "farm/samples/sample_layout.h"
#include "farm/volume/brick_volume.h"

namespace farm {

struct ManifestFiles {     // the files of one ring at one time step
  int timestep = 0;
  std::vector<std::string> curveGroups;  // one per channel group
  std::string color;                     // "" without colour strips
  std::vector<std::string> depth;        // version 1: one per curve, empty without depth layers
  std::vector<std::vector<std::string>> layers;  // version 2: per layer kind, one per channel group; empty without
  std::vector<std::string> allFiles() const;
  std::optional<StripAccuracy> accuracy; // the strips' estimated error (jobs with the estimate)
};

struct ManifestRing {
  int index = 0;
  float zenith = 0;
  std::vector<float> azimuths;
  std::vector<Rect2i> views;  // pixel rectangle of each view in the ring's strips
  int stripWidth = 0, stripHeight = 0;
  std::vector<ManifestFiles> files;  // in the order of SampleManifest::timesteps
};

struct SampleManifest {
  static constexpr int kVersion = 2;
  int version = kVersion;  // of the set as read (1 or 2)
  std::string job;
  // dataset
  std::string datasetName, datasetSource, datasetPath, datasetGrid;
  Vec3i dims;
  Vec3f spacing;
  float valueMin = 0, valueMax = 1;
  int datasetTimesteps = 1;
  // camera (farm/render/camera.h): orbit around the volume's centre
  float fovDegrees = 30, zoom = 1;
  // images
  int width = 0, height = 0, jpegQuality = 0;
  int mapQuality = 0;  // of the maps' strips (map_coding.h mapJpegQuality); sets before it: jpegQuality
  std::string chromaSubsampling = "4:4:4";
  std::string colorTransform;  // of the packed strips: "RGB" (none) or "YCbCr" (packed_jpeg.h)
  // layout
  int zenithSteps = 0, azimuthSteps = 0;
  bool poleAware = false;
  int views = 0;
  int64_t pixelsPerTimestep = 0, fullLayoutPixels = 0;
  // curves
  int curves = 0;
  float sigma = 0;
  float peakOpacity = 0.5f;  // of each curve alone in its map (version 1: 1)
  bool opticalDepthMaps = true;  // maps hold OpticalDepthCode (version 1: opacity, byte / 255)
  double tau0 = 0.02, tauMax = 300;
  std::vector<float> centres;
  std::vector<int> timesteps;
  std::vector<ManifestRing> rings;
  bool colorStrips = false;
  std::vector<RangeSpec> colorRanges;  // one per curve when colorStrips
  bool depthLayers = false;  // version 1: files.depth; version 2: files.layers
  double runOpacity = 0;     // version 2's layers: a run's per-voxel opacity
  // What the values and steps mean (optional: sets written before them lack
  // them; the reader then fills the variable "" and the axis from the value range).
  std::string variable;             // the grid's name, or what a generator's values are
  std::string units;                // of the values ("" = not given)
  float axisMin = 0, axisMax = 1;   // data values at the transfer function's x = 0 and x = 1
  bool hasTime = false;             // the job gave a physical time per step
  double timeStart = 0, timePerStep = 1;
  std::string timeUnits;

  const ManifestRing& ring(int index) const;
  // Position of a dataset time step in `timesteps` (throws when absent).
  int timestepSlot(int timestep) const;
};

SampleManifest makeSampleManifest(const JobSpec& job, const VolumeInfo& info, const SampleLayout& layout);

// The manifest as JSON text (format "volfarm-samples", version 2; docs/explorer.md).
std::string manifestJson(const SampleManifest& m);
// Writes manifest.json into `dir` atomically; returns its bytes.
uint64_t writeManifest(const std::string& dir, const SampleManifest& m);

// "What is wrong, in which file" for a manifest that cannot be read.
class ManifestError : public std::runtime_error {
 public:
  ManifestError(const std::string& file, const std::string& what) : std::runtime_error(file + ": " + what) {}
};
// Parses manifest JSON text; `file` names it in errors.
SampleManifest parseManifestJson(const std::string& text, const std::string& file);
// Reads manifest.json: given it, its folder, or the manifest.xml of an older
// set (then the manifest.json beside it).
SampleManifest readManifest(const std::string& path);

}  // namespace farm
