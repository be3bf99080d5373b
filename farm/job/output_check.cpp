#include "farm/job/output_check.h"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace farm {

namespace fs = std::filesystem;

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

[[noreturn]] void refuse(const std::string& output, const std::string& what) {
  throw std::runtime_error("output " + output + ": " + what);
}

// Creates and removes a file in `dir`: the only sure test of "may write here"
// (root passes access(2) on a folder that a read-only mount or /proc refuses).
// "" when it worked, else why not.
std::string cannotCreateFilesIn(const fs::path& dir) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path probe = dir / (".volfarm-probe-" + std::to_string(::getpid()) + "-" + std::to_string(attempt));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd >= 0) {
      ::close(fd);
      ::unlink(probe.c_str());
      return "";
    }
    if (errno != EEXIST) return std::strerror(errno);
  }
  return "no free name for a probe file";
}

// The folder a file output goes into must exist and take new files.
void checkFolderOf(const std::string& output) {
  const fs::path parent = fs::path(output).parent_path().empty() ? fs::path(".") : fs::path(output).parent_path();
  std::error_code ec;
  const fs::file_status st = fs::status(parent, ec);
  if (!fs::exists(st)) refuse(output, "the folder " + parent.string() + " does not exist");
  if (!fs::is_directory(st)) refuse(output, parent.string() + " is not a folder");
  const std::string why = cannotCreateFilesIn(parent);
  if (!why.empty()) refuse(output, "cannot create files in " + parent.string() + " (" + why + ")");
  if (fs::is_directory(output, ec)) refuse(output, "is a folder; name the file to write in it");
}

void checkImageOutput(const JobSpec& job, const std::string& output) {
  const std::string ext = lowerExtension(output);
  const std::optional<ImageFormat> f = imageFormatOfPath(output);
  if (!f)
    refuse(output, "an image job writes .png, .jpg/.jpeg or .raw/.rgba files, not " +
                       (ext.empty() ? std::string("a name without extension") : ext));
  if (job.image.formatLine > 0 && *f != job.image.format)
    refuse(output, "names a " + ext + " file, but the job asks for format=\"" +
                       toString(job.image.format) + "\" (" + job.sourceFile + ":" + std::to_string(job.image.formatLine) +
                       "); change the extension or the format");
  checkFolderOf(output);
}

void checkVideoOutput(const JobSpec& job, const std::string& output) {
  const std::string ext = lowerExtension(output), want = "." + job.video.container;
  if (ext != want)
    refuse(output, "a video job with container=\"" + job.video.container + "\" writes a " + want + " file, not " +
                       (ext.empty() ? std::string("a name without extension") : ext));
  checkFolderOf(output);
}

// A samples job writes a new folder; missing parent folders are made.
void checkSamplesOutput(const std::string& output) {
  std::error_code ec;
  const fs::path out(output);
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) refuse(output, "exists and is not a folder (a samples job writes a folder)");
    if (!fs::is_empty(out, ec))
      refuse(output, "is not empty: a samples job never overwrites or mixes with earlier output; "
                     "choose a new folder or empty this one");
  } else {
    const std::string ext = lowerExtension(output);
    if (imageFormatOfPath(output) || ext == ".mkv" || ext == ".mp4")
      refuse(output, "a samples job writes a folder of strips and a manifest, not a " + ext + " file; name a folder");
  }
  // The nearest folder that exists must take new entries.
  fs::path existing = fs::absolute(out, ec).parent_path();
  while (!existing.empty() && !fs::exists(existing, ec) && existing != existing.root_path()) existing = existing.parent_path();
  if (!fs::is_directory(existing, ec)) refuse(output, existing.string() + " is not a folder");
  const std::string why = cannotCreateFilesIn(existing);
  if (!why.empty()) refuse(output, "cannot create files in " + existing.string() + " (" + why + ")");
}

}  // namespace

std::optional<ImageFormat> imageFormatOfPath(const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".png") return ImageFormat::Png;
  if (ext == ".jpg" || ext == ".jpeg") return ImageFormat::Jpeg;
  if (ext == ".raw" || ext == ".rgba") return ImageFormat::Raw;
  return std::nullopt;
}

void checkOutput(const JobSpec& job, const std::string& output) {
  if (output.empty()) throw std::runtime_error("output: the path is empty");
  switch (job.kind) {
    case JobKind::Image: return checkImageOutput(job, output);
    case JobKind::Video: return checkVideoOutput(job, output);
    case JobKind::Samples: return checkSamplesOutput(output);
  }
}

}  // namespace farm
