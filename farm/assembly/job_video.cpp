#include "farm/assembly/job_video.h"

#include "farm/animation/subtitle_cues.h"

namespace farm {

void openJobVideo(VideoEncoder& encoder, const JobSpec& job, const std::string& output, VideoFileKind kind,
                  VideoEncoderOptions options) {
  const std::vector<SubtitleCue> cues = kind == VideoFileKind::Whole ? subtitleCues(job) : std::vector<SubtitleCue>{};
  options.subtitles = !cues.empty();  // no annotations: no subtitle stream at all
  options.lossless = kind == VideoFileKind::LosslessSegment;
  options.raw = kind == VideoFileKind::RawSegment;
  if (!options.lossless && !options.raw && options.threads == 0) options.threads = kJobVideoEncoderThreads;
  if (job.quality.estimate) options.reservedTags.push_back(kAccuracyTag);
  encoder.open(output, job.video.width, job.video.height, job.video.fps, job.video.bitrate, options);
  for (const SubtitleCue& c : cues) encoder.addSubtitle(c.start, c.end, c.text);
}

}  // namespace farm
