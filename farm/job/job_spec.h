// The job model: what a job XML says, as plain values. The thin client, the
// scheduler and farm-render all parse the same XML into this (job_parser.h);
// docs/job-format.md is its user-facing description.
//
// Effects are opt-in: every field of EffectsSpec defaults to "off", and the
// render pipeline of a frame is built only from what is switched on here.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "farm/core/vec.h"
#include "farm/job/scene_spec.h"

namespace farm {

enum class JobKind { Image, Video, Samples };
enum class DatasetSource { MarschnerLobb, TaylorGreen, SphereShells, Vdb };
enum class Interpolation { Trilinear, Nearest };
enum class Classification { Point, PreIntegrated };
enum class Shading { None, Phong };
// How shading takes the gradient (docs/rendering.md, "Gradients"): central
// differences of the reconstruction, the same from a gradient channel built
// once per step (precomputed), or the trilinear cell's own slopes (trilinear).
// EffectsSpec's default is every path's (job files, RenderSettings).
enum class Gradient { CentralDifferences, Precomputed, Trilinear };
enum class ImageFormat { Png, Jpeg, Raw };
enum class KeyframeEasing { Linear, Smooth, Spline };
enum class TransferKind { Gaussian, Piecewise };
// Sort-last compositing (docs/compositing.md): auto chooses by the ranks'
// nodes and the cost model; the others name one strategy of worker/compositing.
enum class Compositing { Auto, BinarySwap, RadixK, DirectSend, SharedMemory };
// A render group's data-parallel boxes: split again per view from the bricks'
// cost (View), or the one split of the whole volume (Static).
enum class Balance { View, Static };

struct DatasetSpec {
  DatasetSource source = DatasetSource::MarschnerLobb;
  std::string path;                // vdb: a file, a glob, or a ';'-separated list
  std::vector<std::string> files;  // vdb: the time steps, resolved and sorted
  std::string grid;                // vdb: grid name ("" = the first float grid)
  int resolution = 64;             // generators: voxels per axis
  int timesteps = 1;               // generators: number of time steps
  bool prefetch = true;            // load the next time step while a frame renders (memory permitting)
  // What the values and steps mean, for people (the explorer page, the time
  // label); nothing renders differently.
  std::string units;                  // of the values, e.g. "1/s" ("" = not given)
  std::optional<double> timePerStep;  // physical time between steps (none = not given)
  double timeStart = 0;               // physical time of step 0 (with timePerStep)
  std::string timeUnits;              // of the physical time, e.g. "s" (with timePerStep)
};

struct QualitySpec {
  float step = 0.5f;               // in voxels (of the smallest spacing)
  // Accumulated opacity that ends a ray. It changes a pixel by at most 1 - value,
  // and so does sort-last compositing against one rank: the default keeps that
  // below 1/255.
  float earlyTermination = 0.998f;
  Interpolation interpolation = Interpolation::Trilinear;
  Classification classification = Classification::Point;
  // Accuracy on request (docs/accuracy.md): the PSNR in dB the job accepts
  // against its converged render; the farm then chooses step, classification
  // and termination, except those the job file sets itself (the *Given flags).
  std::optional<float> targetPsnr;
  bool stepGiven = false, classificationGiven = false, terminationGiven = false;
  // Estimate every frame's or view's error as it renders (a few percent of the
  // render time) and report it; false: no estimate, no statistics line.
  bool estimate = true;
  int line = 0;  // of <quality> in the job file, 0 when absent
};

struct EffectsSpec {
  Shading shading = Shading::None;
  // The channel: the central-difference image within 8 bits (>= 66 dB) at a
  // fraction of its time (docs/benchmarks.md, "Gradients").
  Gradient gradient = Gradient::Precomputed;
  bool timeBlend = false;
};

struct TransferPoint {
  float value = 0;  // normalised, [0, 1]
  Color color;
  float alpha = 0;
};

struct TransferSpec {
  TransferKind kind = TransferKind::Gaussian;
  int curves = 6;
  float sigma = 0.04f;
  std::vector<TransferPoint> points;  // piecewise only
};

struct ImageSpec {
  int width = 512, height = 512;
  ImageFormat format = ImageFormat::Png;
  int formatLine = 0;  // line of <image format="..."> in the job file, 0 when not given (then -o decides)
  int jpegQuality = 90;
  Color background{0, 0, 0};
};

struct VideoSpec {
  int width = 640, height = 360;
  double fps = 25;
  double duration = 4;       // seconds
  int64_t bitrate = 4000000;  // bits per second
  std::string codec = "h264";
  std::string container = "mkv";
  Color background{0, 0, 0};
};

struct SamplesSpec {
  int zenithSteps = 5, azimuthSteps = 18;
  int width = 256, height = 256;
  int jpegQuality = 60;
  int firstTimestep = 0, lastTimestep = -1;  // -1: the last one ("all")
  bool poleAware = false;
  bool depth = true;  // depth layers (farm/samples/depth_layers.h)
};

// One subrange of the Gaussian transfer function, per keyframe.
struct RangeSpec {
  int index = 0;
  Color color{1, 1, 1};
  float alpha = 1;
};

struct Keyframe {
  float azimuth = 0, zenith = 90, zoom = 1;  // degrees, degrees, 1 = volume fits
  float roll = 0;                            // degrees about the viewing direction (camera.h)
  float time = 0;                            // fractional time step
  std::vector<RangeSpec> ranges;             // one per curve after parsing (defaults filled)
  std::string annotation;                    // UTF-8, may be empty
  double hold = 0;                           // seconds to pause on this keyframe
  std::optional<double> transition;          // seconds of the segment that leaves it
  KeyframeEasing easing = KeyframeEasing::Linear;
  int line = 0;                              // where it stood in the job file
};

struct JobSpec {
  JobKind kind = JobKind::Image;
  std::string name;
  std::string sourceFile;  // the job XML ("" when parsed from a string)
  DatasetSpec dataset;
  QualitySpec quality;
  EffectsSpec effects;
  TransferSpec transfer;
  ImageSpec image;
  VideoSpec video;
  SamplesSpec samples;
  std::vector<Keyframe> keyframes;  // after <repeat> expansion
  SceneSpec scene;                  // <scene>: surfaces, light, shadows, clipping (scene_spec.h)
  OverlaySpec overlays;             // <overlays>: title, time label, legend burned into frames
  Compositing compositing = Compositing::Auto;
  int compositingLine = 0;           // line of <compositing> in the job file (0: not there, or overridden)
  int radixK = 4;
  int groupSize = 0;                 // 0: chosen from data size and memory
  bool float16Wire = false;
  uint64_t memoryPerRank = 0;        // bytes a rank may hold; 0: the node's MemAvailable over its ranks (farm-render --memory-per-rank)
  std::vector<std::string> warnings; // "file:line: message": accepted, but worth telling the user (a gap in a time series)
  Balance balance = Balance::View;
  std::string marcher;               // the inner loop's width: "" best, scalar|SSE4|AVX2|AVX3 (farm-render --marcher)
};

const char* toString(JobKind k);
const char* toString(Gradient g);
const char* toString(DatasetSource s);
const char* toString(Interpolation i);
const char* toString(Classification c);
const char* toString(Shading s);
const char* toString(ImageFormat f);
const char* toString(Compositing c);  // as in job files: "auto", "binary-swap", ...
const char* toString(Balance b);

// Every value by its name (toString's), for the job parser and farm-render's flags.
const std::map<std::string, Compositing>& compositingByName();
const std::map<std::string, Balance>& balanceByName();

}  // namespace farm
