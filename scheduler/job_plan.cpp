#include "scheduler/job_plan.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "farm/animation/keyframe_timeline.h"
#include "farm/samples/sample_layout.h"

namespace scheduler {

namespace {

// Voxels per axis: the generators say; a .vdb file is guessed from its size
// (4 bytes a voxel).
double resolutionOf(const farm::DatasetSpec& d) {
  if (d.source != farm::DatasetSource::Vdb || d.files.empty()) return d.resolution;
  std::error_code ec;
  const double bytes = double(std::filesystem::file_size(d.files.front(), ec));
  return ec ? 128.0 : std::max(8.0, std::cbrt(bytes / 4));
}

int datasetTimesteps(const farm::DatasetSpec& d) {
  return d.source == farm::DatasetSource::Vdb && !d.files.empty() ? int(d.files.size()) : d.timesteps;
}

std::string numbered(const char* prefix, int i, const char* suffix) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "tasks/%s-%04d%s", prefix, i, suffix);
  return buf;
}

}  // namespace

std::string safeName(const std::string& name) {
  std::string s;
  for (char c : name)
    if (std::isalnum((unsigned char)c) || c == '-' || c == '_' || c == '.') s += c;
    else if (!s.empty() && s.back() != '_') s += '_';
  while (!s.empty() && (s.front() == '.' || s.front() == '_')) s.erase(s.begin());
  if (s.size() > 64) s.resize(64);
  return s.empty() ? "job" : s;
}

double samplesPerImage(const farm::JobSpec& job, int width, int height) {
  double samples = double(width) * height * 0.25 * resolutionOf(job.dataset) / std::max(0.05f, job.quality.step);
  if (job.effects.timeBlend) samples *= 2;
  if (job.effects.shading != farm::Shading::None) samples *= 2;
  return samples;
}

int automaticChunk(double samplesPerItem, const PlanSettings& s, int items) {
  const double perTask = s.taskSeconds * s.samplesPerSecond * std::max(1, s.ranks);
  const int chunk = int(std::lround(perTask / std::max(1.0, samplesPerItem)));
  return std::clamp(chunk, 1, std::max(1, items));
}

JobPlan planEstimate(const farm::JobSpec& job, const PlanSettings& s, bool json) {
  JobPlan plan;
  plan.kind = "estimate";
  plan.unit = "estimates";
  plan.total = 1;
  plan.chunk = 1;
  plan.result = safeName(job.name) + (json ? "-estimate.json" : "-estimate.txt");
  NewTask t;
  t.ranks = s.ranks;
  t.output = plan.result;
  plan.tasks.push_back(t);
  return plan;
}

JobPlan planJob(const farm::JobSpec& job, const PlanSettings& s) {
  JobPlan plan;
  const std::string name = safeName(job.name);
  auto addChunks = [&](int first, int last, int chunk, int perItem, const char* prefix, const char* suffix) {
    const int count = (last - first) / chunk + 1;
    for (int a = first, i = 0; a <= last; a += chunk, ++i) {
      const int b = std::min(last, a + chunk - 1);
      NewTask t;
      t.first = a;
      t.last = b;
      t.total = (b - a + 1) * perItem;
      t.ranks = s.ranks;
      t.output = count == 1 ? plan.result : numbered(prefix, i, suffix);
      plan.tasks.push_back(t);
    }
    if (count > 1) {
      NewTask assemble;
      assemble.kind = TaskKind::Assemble;
      assemble.total = plan.total;
      assemble.ranks = 1;
      assemble.output = plan.result;
      plan.tasks.push_back(assemble);
    }
  };
  switch (job.kind) {
    case farm::JobKind::Image: {
      plan.kind = "image";
      plan.unit = "images";
      plan.total = 1;
      plan.chunk = 1;
      const char* ext = job.image.format == farm::ImageFormat::Jpeg ? ".jpg"
                        : job.image.format == farm::ImageFormat::Raw ? ".raw"
                                                                      : ".png";
      plan.result = name + ext;
      NewTask t;
      t.ranks = s.ranks;
      t.output = plan.result;
      plan.tasks.push_back(t);
      break;
    }
    case farm::JobKind::Video: {
      plan.kind = "video";
      plan.unit = "frames";
      plan.total = farm::videoFrameCount(job.video);
      plan.result = name + ".mkv";
      plan.chunk = s.chunk > 0 ? std::min(s.chunk, plan.total)
                               : automaticChunk(samplesPerImage(job, job.video.width, job.video.height), s, plan.total);
      addChunks(0, plan.total - 1, plan.chunk, 1, "segment", ".mkv");
      break;
    }
    case farm::JobKind::Samples: {
      plan.kind = "samples";
      plan.unit = "views";
      const farm::SampleLayout layout = farm::makeSampleLayout(job, datasetTimesteps(job.dataset));
      const int steps = int(layout.timesteps.size());
      plan.total = layout.views() * steps;
      plan.result = name;
      const double perStep = samplesPerImage(job, layout.width, layout.height) * layout.views() *
                             (layout.curves + (layout.colorStrips ? 1 : 0));
      plan.chunk = s.chunk > 0 ? std::min(s.chunk, steps) : automaticChunk(perStep, s, steps);
      // Step numbers are contiguous (first..last of the job).
      addChunks(layout.timesteps.front(), layout.timesteps.back(), plan.chunk, layout.views(), "steps", "");
      break;
    }
  }
  return plan;
}

}  // namespace scheduler
