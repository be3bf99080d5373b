#include "farm/accuracy/local_pilot.h"

#include <algorithm>
#include <chrono>

#include "farm/render/frame_setup.h"
#include "farm/render/raycaster.h"

namespace farm {

PilotRender renderLocal(const JobSpec& jobIn, const BrickVolume& volume, const LocalView& v,
                        const QualitySetting& setting, bool maps) {
  const JobSpec job = withSetting(jobIn, setting);
  const RenderSettings rs = RenderSettings::fromJob(job);
  const Camera cam = makeCamera(v.view, volume.info(), v.width, v.height);
  RenderStats stats;
  PilotRender out;
  const auto start = std::chrono::steady_clock::now();
  const double cpuStart = processCpuSeconds();
  if (maps) {
    std::vector<TransferTable> tables;
    for (int c = 0; c < job.transfer.curves; ++c) tables.push_back(makeCurveTable(job, c));
    const std::vector<PartialImage> m =
        renderMaps({&volume, nullptr, 0}, cam, tables, rs, {{0, 0, 0}, volume.info().brickGrid()}, stats);
    out.image = opacityChannels(m);
    out.opacity = out.image;
  } else {
    FrameEffects fx;
    fx.light = job.scene.light;
    const PartialImage img = render({&volume, nullptr, 0}, cam, makeTransferTable(job, v.ranges), rs, stats, fx);
    const Color bg = job.kind == JobKind::Video ? job.video.background : job.image.background;
    out.image = colourChannels(img, bg);
    out.opacity = {img.width(), img.height(), 1, std::vector<float>(size_t(img.width()) * size_t(img.height()))};
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x)
        out.opacity.values[size_t(y) * size_t(img.width()) + size_t(x)] = img.get(x, y).a;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.cpuSeconds = processCpuSeconds() - cpuStart;
  out.samples = stats.samples;
  return out;
}

LocalPilot::LocalPilot(const JobSpec& job, const BrickVolume& volume, std::vector<LocalView> views, bool maps)
    : job_(job), volume_(volume), views_(std::move(views)), maps_(maps) {}

std::pair<int, int> LocalPilot::size(int view) const {
  const LocalView& v = views_.at(size_t(view));
  return {v.width, v.height};
}

PilotRender LocalPilot::render(int view, int width, int height, const QualitySetting& setting) {
  LocalView v = views_.at(size_t(view));
  v.width = width;
  v.height = height;
  return renderLocal(job_, volume_, v, setting, maps_);
}

StepBound LocalPilot::stepBound(int view) {
  if (gradients_.empty()) gradients_ = brickGradients(volume_);
  StepBound b;
  if (maps_) {  // every curve's map: the narrowest of them
    b.transferWidth = std::numeric_limits<double>::infinity();
    for (int c = 0; c < job_.transfer.curves; ++c) {
      const TransferTable t = makeCurveTable(job_, c);
      b.transferWidth = std::min(b.transferWidth, transferWidth(t));
      b.gradient = std::max(b.gradient, largestGradient(volume_, gradients_, t));
    }
    return b;
  }
  const TransferTable t = makeTransferTable(job_, views_.at(size_t(view)).ranges);
  b.transferWidth = transferWidth(t);
  b.gradient = largestGradient(volume_, gradients_, t);
  return b;
}

}  // namespace farm
