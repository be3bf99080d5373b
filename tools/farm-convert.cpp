// farm-convert: imports a scan or simulation dump (raw, NRRD, NIfTI-1) into a
// sparse OpenVDB file that farm-render reads.
//
//   farm-convert INPUT -o OUT.vdb [--threshold T] [--grid NAME] [--format raw|nrrd|nifti]
//   raw input: --dims X,Y,Z --type uint8|uint16|int16|float32 --endian little|big
//              [--header-bytes N] [--spacing X,Y,Z]
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "farm/core/bounded_text.h"
#include "farm/core/version.h"
#include "farm/io/vdb_file.h"
#include "farm/io/volume_import.h"

namespace {

// "X,Y,Z" -> three numbers, or a message that says what was expected.
template <typename V, typename T>
V parseTriple(const std::string& text, const char* option) {
  std::istringstream in(text);
  V out;
  char comma;
  T a, b, c;
  if (!(in >> a >> comma >> b >> comma >> c) || !in.eof())
    throw std::runtime_error(std::string(option) + " expects X,Y,Z, got '" + text + "'");
  out[0] = a;
  out[1] = b;
  out[2] = c;
  return out;
}

double megabytes(uint64_t bytes) { return double(bytes) / (1024.0 * 1024.0); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Convert raw, NRRD and NIfTI-1 volumes to OpenVDB"};
  app.set_version_flag("--version", farm::versionLine("farm-convert"));
  std::string input, output, gridName = "density", format, dims, type = "uint8", endian = "little",
                             spacing, logLevel = "info";
  float threshold = -std::numeric_limits<float>::infinity();
  uint64_t headerBytes = 0;
  app.add_option("input", input, "Input volume (.raw .nrrd .nhdr .nii .nii.gz)")->required();
  app.add_option("-o,--output", output, "Output .vdb file")->required();
  app.add_option("--threshold", threshold,
                 "Voxels with value <= T become inactive: empty space in every render (the background is T); "
                 "default: only zeros are inactive, and read as the value 0");
  app.add_option("--grid", gridName, "Name of the grid in the output file")->capture_default_str();
  app.add_option("--format", format, "Input format, instead of the extension: raw|nrrd|nifti");
  app.add_option("--dims", dims, "Raw input: X,Y,Z voxels");
  app.add_option("--type", type, "Raw input: uint8|int8|uint16|int16|uint32|int32|float32|float64")
      ->capture_default_str();
  app.add_option("--endian", endian, "Raw input: little|big")->capture_default_str();
  app.add_option("--header-bytes", headerBytes, "Raw input: bytes to skip before the voxels");
  app.add_option("--spacing", spacing, "Raw input: X,Y,Z voxel size (default 1,1,1)");
  app.add_option("--log-level", logLevel, "trace|debug|info|warn|error|off")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  spdlog::set_level(spdlog::level::from_str(logLevel));
  try {
    const auto t0 = std::chrono::steady_clock::now();
    farm::VolumeFormat fmt;
    if (!format.empty()) {
      if (!farm::parseVolumeFormat(format, fmt))
        throw std::runtime_error("--format must be raw, nrrd or nifti, got '" + format + "'");
    } else {
      fmt = farm::detectVolumeFormat(input);
    }
    farm::RawLayout raw;
    if (fmt == farm::VolumeFormat::Raw) {
      if (dims.empty()) throw std::runtime_error(input + ": raw input needs --dims X,Y,Z");
      raw.dims = parseTriple<farm::Vec3i, int>(dims, "--dims");
      if (!farm::parseSampleType(type, raw.type)) throw std::runtime_error("--type: unknown sample type '" + type + "'");
      if (!farm::parseEndian(endian, raw.endian)) throw std::runtime_error("--endian must be little or big");
      raw.headerBytes = headerBytes;
      if (!spacing.empty()) raw.spacing = parseTriple<farm::Vec3f, float>(spacing, "--spacing");
    }

    spdlog::info("reading {} ({})", input, farm::volumeFormatName(fmt));
    const farm::DenseVolume volume = farm::importVolume(input, fmt, raw);
    const auto t1 = std::chrono::steady_clock::now();
    const farm::VdbWriteStats stats = farm::writeVdb(output, volume, threshold, gridName);
    const auto t2 = std::chrono::steady_clock::now();

    const double readS = std::chrono::duration<double>(t1 - t0).count();
    const double writeS = std::chrono::duration<double>(t2 - t1).count();
    spdlog::info("dims        {} x {} x {}", volume.dims.x, volume.dims.y, volume.dims.z);
    spdlog::info("spacing     {} x {} x {}", volume.spacing.x, volume.spacing.y, volume.spacing.z);
    spdlog::info("value range [{}, {}] (data voxels), background {}", stats.valueMin, stats.valueMax, stats.background);
    spdlog::info("active      {} / {} voxels ({:.1f}%), threshold {}", stats.activeVoxels, stats.totalVoxels,
                 100.0 * double(stats.activeVoxels) / double(stats.totalVoxels), threshold);
    if (stats.nonFiniteVoxels > 0)
      spdlog::warn("{}: {} NaN/Inf voxel{} (the first at {}) written as inactive background {}, outside the value range",
                   input, stats.nonFiniteVoxels, stats.nonFiniteVoxels == 1 ? "" : "s", stats.firstNonFinite.toString(),
                   stats.background);
    spdlog::info("input       {:.2f} MB as float, output {} {:.2f} MB (grid '{}')",
                 megabytes(stats.totalVoxels * sizeof(float)), output, megabytes(stats.fileBytes), gridName);
    spdlog::info("time        read {:.3f} s, write {:.3f} s", readS, writeS);
  } catch (const std::exception& e) {
    spdlog::error("{}", farm::boundedText(e.what()));
    return 1;
  }
  return 0;
}
