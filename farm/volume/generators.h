// Built-in datasets, so the demo and the tests need no download. Each is a
// closed-form field, evaluated only over the region asked for.
#pragma once

#include <memory>
#include <string>

#include "farm/volume/volume_source.h"

namespace farm {

// Marschner & Lobb (1994), "An evaluation of reconstruction filters for volume
// rendering": on [-1, 1]^3, f_M = 6, alpha = 0.25, values in [0, 1].
struct MarschnerLobb {
  static constexpr double kFm = 6.0, kAlpha = 0.25;
  static double value(double x, double y, double z) { return combine(zTerm(z), rho(x, y)); }
  // value() in separable parts (the generator tabulates them per axis and per
  // (x, y), so every voxel costs a sum, and equals value() bit for bit).
  static double rho(double x, double y);
  static double zTerm(double z);
  static double combine(double zTerm, double rho) { return (1.0 - zTerm + kAlpha * (1.0 + rho)) / (2.0 * (1.0 + kAlpha)); }
};

// Vorticity magnitude of the Taylor-Green vortex u = (sin x cos y cos z,
// -cos x sin y cos z, 0) on [0, 2pi]^3, decaying viscously as exp(-3 nu t):
// |w| = F(t) sqrt(cos^2x sin^2y sin^2z + sin^2x cos^2y sin^2z + 4 sin^2x sin^2y cos^2z).
struct TaylorGreen {
  static constexpr double kNu = 0.05;       // viscosity
  static constexpr double kStepTime = 1.0;  // time between steps
  static double value(double x, double y, double z, double t);
  static double maxValue() { return 2.0; }  // at t = 0, e.g. (pi/2, pi/2, 0)
  // value() from the sines and cosines of x, y, z (tabulated per axis).
  static double decay(double t);
  static double fromTrig(double sx, double cx, double sy, double cy, double sz, double cz, double decay);
};

// Four nested spherical shells with sharp edges (values 0.25, 0.5, 0.75, 1 on
// background 0) on [-1, 1]^3; their radii breathe by 5% over the time steps.
struct SphereShells {
  static double value(double x, double y, double z, int step, int steps) {
    return fromSquares(x * x + y * y + z * z, breathe(step, steps));
  }
  static double breathe(int step, int steps);
  static double fromSquares(double r2, double breathe);
};

// resolution voxels per axis, `timesteps` steps.
std::unique_ptr<VolumeSource> makeMarschnerLobb(int resolution);
std::unique_ptr<VolumeSource> makeTaylorGreen(int resolution, int timesteps);
std::unique_ptr<VolumeSource> makeSphereShells(int resolution, int timesteps);

}  // namespace farm

namespace farm {
struct DatasetSpec;
enum class DatasetSource;
// The generator a dataset names (source gen:*); throws for source="vdb".
std::unique_ptr<VolumeSource> makeGenerator(const DatasetSpec& spec);
// What a generator's values are, for people ("vorticity magnitude"); "" for source="vdb".
const char* generatorQuantity(DatasetSource source);
}  // namespace farm
