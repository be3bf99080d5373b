#include "farm/samples/packed_jpeg.h"

#include <turbojpeg.h>

#include <cstdio>
#include <memory>
#include <stdexcept>

#include "farm/core/atomic_file.h"

namespace farm {

namespace {
struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
}  // namespace

std::vector<unsigned char> encodeStripJpeg(const ImageRGB8& img, int quality) {
  if (quality < 1 || quality > 100) throw std::invalid_argument("JPEG quality must be 1..100");
  tjhandle tj = tjInitCompress();
  if (!tj) throw std::runtime_error("TurboJPEG: cannot initialise the compressor");
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const int rc = tjCompress2(tj, img.rgb.data(), img.width, 0, img.height, TJPF_RGB, &buf, &size, TJSAMP_444, quality,
                             TJFLAG_ACCURATEDCT);
  const std::string err = rc ? tjGetErrorStr2(tj) : "";
  tjDestroy(tj);
  if (rc) {
    tjFree(buf);
    throw std::runtime_error("TurboJPEG: " + err);
  }
  std::vector<unsigned char> out(buf, buf + size);
  tjFree(buf);
  return out;
}

size_t writeStripJpeg(const std::string& path, const ImageRGB8& strip, int quality) {
  const std::vector<unsigned char> data = encodeStripJpeg(strip, quality);
  AtomicFile out(path);
  {
    std::unique_ptr<FILE, FileCloser> f(std::fopen(out.tempPath().c_str(), "wb"));
    if (!f) throw std::runtime_error("cannot open " + out.tempPath() + " for writing");
    if (std::fwrite(data.data(), 1, data.size(), f.get()) != data.size() || std::fflush(f.get()) != 0)
      throw std::runtime_error("cannot write " + path);
  }
  out.commit();
  return data.size();
}

}  // namespace farm
