#include "farm/io/dataset_source.h"

#include <algorithm>
#include <stdexcept>

#include "farm/io/vdb_file.h"
#include "farm/volume/generators.h"

namespace farm {

namespace {

// One .vdb file per time step. Every step must share dims and spacing; the
// value range is the union over the series, so colours mean the same value
// in every step.
class VdbSeriesSource final : public VolumeSource {
 public:
  VdbSeriesSource(std::vector<std::string> files, std::string grid) : files_(std::move(files)), grid_(std::move(grid)) {
    if (files_.empty()) throw std::invalid_argument("vdb dataset: no files");
    VdbGridInfo first = readVdbGridInfo(files_.front(), grid_);
    info_ = first.volume;
    warnings_ = std::move(first.warnings);
    for (size_t i = 1; i < files_.size(); ++i) {
      VdbGridInfo step = readVdbGridInfo(files_[i], grid_);
      for (std::string& w : step.warnings) warnings_.push_back(std::move(w));
      const VolumeInfo& s = step.volume;
      if (s.dims != info_.dims)
        throw std::runtime_error(files_[i] + ": time step " + std::to_string(i) + " has dims " + s.dims.toString() +
                                 ", step 0 (" + files_.front() + ") has " + info_.dims.toString());
      info_.valueMin = std::min(info_.valueMin, s.valueMin);
      info_.valueMax = std::max(info_.valueMax, s.valueMax);
    }
  }
  int timesteps() const override { return int(files_.size()); }
  std::vector<std::string> warnings() const override { return warnings_; }
  const VolumeInfo& info() const override { return info_; }
  std::shared_ptr<const BrickVolume> load(int step, const Bounds3i& region) const override {
    if (step < 0 || step >= timesteps())
      throw std::out_of_range("time step " + std::to_string(step) + " of " + std::to_string(timesteps()));
    return loadVdb(files_[size_t(step)], grid_, region, info_);
  }
  // Active voxels per brick of the first step, plus a floor: an empty brick still costs a little to cross.
  std::vector<float> brickWeights() const override {
    const Vec3i g = info_.brickGrid();
    std::vector<float> w(size_t(g.volume()), 1.0f);
    for (const BrickWeight& b : vdbBrickOccupancy(files_.front(), grid_, info_))
      w[(size_t(b.brick.z) * g.y + b.brick.y) * g.x + b.brick.x] += float(b.voxels);
    return w;
  }

 private:
  std::vector<std::string> files_;
  std::string grid_;
  VolumeInfo info_;
  std::vector<std::string> warnings_;
};

}  // namespace

std::shared_ptr<const VolumeSource> makeVolumeSource(const DatasetSpec& d) {
  if (d.source == DatasetSource::Vdb) return std::make_shared<VdbSeriesSource>(d.files, d.grid);
  return makeGenerator(d);
}

}  // namespace farm
