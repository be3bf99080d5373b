#include "farm/samples/packed_jpeg.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "farm/core/atomic_file.h"

#include <csetjmp>
#include <jpeglib.h>

namespace farm {

namespace {
struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
}  // namespace

namespace {
struct JpegFailure {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};
void onJpegError(j_common_ptr cinfo) {
  JpegFailure* f = reinterpret_cast<JpegFailure*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, f->message);
  std::longjmp(f->jump, 1);
}
}  // namespace

const char* stripJpegColorTransform() { return "RGB"; }

std::vector<unsigned char> encodeStripJpeg(const ImageRGB8& img, int quality) {
  if (quality < 1 || quality > 100) throw std::invalid_argument("JPEG quality must be 1..100");
  jpeg_compress_struct cinfo;
  JpegFailure failure;
  cinfo.err = jpeg_std_error(&failure.mgr);
  failure.mgr.error_exit = onJpegError;
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  if (setjmp(failure.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::free(buf);
    throw std::runtime_error(std::string("libjpeg: ") + failure.message);
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &buf, &size);
  cinfo.image_width = JDIMENSION(img.width);
  cinfo.image_height = JDIMENSION(img.height);
  cinfo.input_components = 3;
  cinfo.in_color_space = JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_colorspace(&cinfo, JCS_RGB);  // no transform; all components 1x1 on quantisation table 0
  jpeg_set_quality(&cinfo, quality, TRUE);
  cinfo.dct_method = JDCT_ISLOW;  // the accurate DCT, as TJFLAG_ACCURATEDCT
  cinfo.optimize_coding = TRUE;
  jpeg_start_compress(&cinfo, TRUE);
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(&img.rgb[size_t(cinfo.next_scanline) * size_t(img.width) * 3]);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::vector<unsigned char> out(buf, buf + size);
  std::free(buf);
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
