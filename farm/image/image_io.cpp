#include "farm/image/image_io.h"

#include <png.h>
#include <turbojpeg.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "farm/core/atomic_file.h"

namespace farm {

namespace {

struct FileCloser {
  void operator()(FILE* f) const { if (f) std::fclose(f); }
};
using FilePtr = std::unique_ptr<FILE, FileCloser>;

FilePtr openOrThrow(const std::string& path, const char* mode) {
  FilePtr f(std::fopen(path.c_str(), mode));
  if (!f) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  return f;
}

// The error names the user's path first; the temporary only in passing.
FilePtr openTemporary(const AtomicFile& out) {
  FilePtr f(std::fopen(out.tempPath().c_str(), "wb"));
  if (!f)
    throw std::runtime_error("cannot write " + out.finalPath() + ": " + std::strerror(errno) + " (creating its temporary " +
                             out.tempPath() + ")");
  return f;
}

void writePngRows(const std::string& path, int w, int h, int colorType, int bitDepth,
                  const std::vector<png_bytep>& rows) {
  AtomicFile out(path);
  {
    FilePtr f = openTemporary(out);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) throw std::runtime_error("libpng: out of memory writing " + path);
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw std::runtime_error("libpng failed writing " + path);
    }
    png_init_io(png, f.get());
    png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), bitDepth, colorType, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (bitDepth == 16) png_set_swap(png);  // our 16-bit rows are little-endian in memory
    png_write_image(png, const_cast<png_bytepp>(rows.data()));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fflush(f.get()) != 0) throw std::runtime_error("cannot write " + path);
  }
  out.commit();
}

}  // namespace

void writePng(const std::string& path, const ImageRGB8& img) {
  std::vector<png_bytep> rows(static_cast<size_t>(img.height));
  for (int y = 0; y < img.height; ++y)
    rows[size_t(y)] = const_cast<png_bytep>(&img.rgb[size_t(y) * img.width * 3]);
  writePngRows(path, img.width, img.height, PNG_COLOR_TYPE_RGB, 8, rows);
}

std::vector<unsigned char> encodePng(const ImageRGB8& img) {
  std::vector<unsigned char> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error("libpng: out of memory encoding a PNG");
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("libpng failed encoding a PNG");
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, png_size_t n) {
        auto* o = static_cast<std::vector<unsigned char>*>(png_get_io_ptr(p));
        o->insert(o->end(), data, data + n);
      },
      nullptr);
  // Speed over size: a preview is sent once and replaced a second later.
  // zlib level 1 and the Sub filter against libpng's defaults, 320x180 frames
  // (bench_preview, docs/benchmarks/history/bench_preview.md): 1.9 against
  // 23.8 ms, 31 against 24 kB.
  png_set_compression_level(png, 1);
  png_set_filter(png, 0, PNG_FILTER_SUB);
  png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y) png_write_row(png, const_cast<png_bytep>(&img.rgb[size_t(y) * img.width * 3]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void writePngGray16(const std::string& path, int w, int h, const std::vector<uint16_t>& gray) {
  std::vector<png_bytep> rows(static_cast<size_t>(h));
  for (int y = 0; y < h; ++y) rows[size_t(y)] = (png_bytep)(&gray[size_t(y) * w]);
  writePngRows(path, w, h, PNG_COLOR_TYPE_GRAY, 16, rows);
}

ImageRGB8 readPng(const std::string& path) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw std::runtime_error("cannot read PNG " + path + ": " + image.message);
  image.format = PNG_FORMAT_RGB;
  ImageRGB8 out;
  out.width = int(image.width);
  out.height = int(image.height);
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr))
    throw std::runtime_error("cannot decode PNG " + path + ": " + image.message);
  return out;
}

std::vector<uint16_t> readPngGray16(const std::string& path, int& width, int& height) {
  // The low-level API: the simplified one turns 16-bit data into linear light.
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw std::runtime_error("cannot read PNG " + path + ": " + std::strerror(errno));
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw std::runtime_error("libpng: out of memory reading " + path);
  std::vector<uint16_t> out;  // declared before setjmp: a longjmp skips no destructor
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error("cannot decode PNG " + path);
  }
  png_init_io(png, f.get());
  png_read_info(png, info);
  if (png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY ||
      png_get_interlace_type(png, info) != PNG_INTERLACE_NONE) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw std::runtime_error(path + ": not a 16-bit greyscale PNG");
  }
  width = int(png_get_image_width(png, info));
  height = int(png_get_image_height(png, info));
  png_set_swap(png);  // to little-endian, as in memory
  out.resize(size_t(width) * size_t(height));
  rows.resize(size_t(height));
  for (int y = 0; y < height; ++y) rows[size_t(y)] = reinterpret_cast<png_bytep>(&out[size_t(y) * size_t(width)]);
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

std::vector<unsigned char> encodeJpeg(const ImageRGB8& img, int quality) {
  tjhandle tj = tjInitCompress();
  if (!tj) throw std::runtime_error("TurboJPEG: cannot initialise the compressor");
  unsigned char* buf = nullptr;
  unsigned long size = 0;
  const int subsamp = quality >= 90 ? TJSAMP_444 : TJSAMP_420;
  const int rc = tjCompress2(tj, img.rgb.data(), img.width, 0, img.height, TJPF_RGB, &buf, &size, subsamp, quality,
                             TJFLAG_ACCURATEDCT);
  std::string err = rc ? tjGetErrorStr2(tj) : "";
  tjDestroy(tj);
  if (rc) {
    tjFree(buf);
    throw std::runtime_error("TurboJPEG: " + err);
  }
  std::vector<unsigned char> out(buf, buf + size);
  tjFree(buf);
  return out;
}

void writeJpeg(const std::string& path, const ImageRGB8& img, int quality) {
  const std::vector<unsigned char> data = encodeJpeg(img, quality);
  AtomicFile out(path);
  {
    FilePtr f = openTemporary(out);
    if (std::fwrite(data.data(), 1, data.size(), f.get()) != data.size() || std::fflush(f.get()) != 0)
      throw std::runtime_error("cannot write " + path);
  }
  out.commit();
}

ImageRGB8 decodeJpeg(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::vector<unsigned char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  tjhandle tj = tjInitDecompress();
  int w = 0, h = 0, subsamp = 0, cs = 0;
  if (tjDecompressHeader3(tj, data.data(), data.size(), &w, &h, &subsamp, &cs) != 0) {
    tjDestroy(tj);
    throw std::runtime_error("not a JPEG: " + path);
  }
  ImageRGB8 out;
  out.width = w;
  out.height = h;
  out.rgb.resize(size_t(w) * h * 3);
  const int rc = tjDecompress2(tj, data.data(), data.size(), out.rgb.data(), w, 0, h, TJPF_RGB, TJFLAG_ACCURATEDCT);
  tjDestroy(tj);
  if (rc != 0) throw std::runtime_error("cannot decode JPEG " + path);
  return out;
}

void writeRawRGBA(const std::string& path, const PartialImage& img) {
  AtomicFile out(path);
  {
    FilePtr f = openTemporary(out);
    std::fprintf(f.get(), "VFRGBA32F %d %d\n", img.width(), img.height());
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) {
        const RGBA p = img.get(x, y);
        const float v[4] = {p.r, p.g, p.b, p.a};
        std::fwrite(v, sizeof(float), 4, f.get());
      }
    if (std::fflush(f.get()) != 0) throw std::runtime_error("cannot write " + path);
  }
  out.commit();
}

PartialImage readRawRGBA(const std::string& path) {
  FilePtr f = openOrThrow(path, "rb");
  int w = 0, h = 0;
  if (std::fscanf(f.get(), "VFRGBA32F %d %d", &w, &h) != 2 || std::fgetc(f.get()) != '\n' || w <= 0 || h <= 0)
    throw std::runtime_error("not a VFRGBA32F file: " + path);
  PartialImage img = PartialImage::full(w, h);
  if (std::fread(img.pixels().data(), sizeof(float) * 4, img.pixels().size(), f.get()) != img.pixels().size())
    throw std::runtime_error("truncated VFRGBA32F file: " + path);
  return img;
}

}  // namespace farm
