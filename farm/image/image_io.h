// Image files: 8-bit PNG (libpng), JPEG through TurboJPEG, and raw float RGBA
// (premultiplied, for tests). Every writer is atomic (core/atomic_file.h).
#pragma once

#include <string>
#include <vector>

#include "farm/image/image.h"

namespace farm {

void writePng(const std::string& path, const ImageRGB8& img);
// The same PNG in memory (a live preview on the wire).
std::vector<unsigned char> encodePng(const ImageRGB8& img);
// 16-bit greyscale PNG (depth layers).
void writePngGray16(const std::string& path, int width, int height, const std::vector<uint16_t>& gray);
// quality 1..100; 4:2:0 subsampling below 90, 4:4:4 from 90 up.
void writeJpeg(const std::string& path, const ImageRGB8& img, int quality);
std::vector<unsigned char> encodeJpeg(const ImageRGB8& img, int quality);
ImageRGB8 decodeJpeg(const std::string& path);
ImageRGB8 readPng(const std::string& path);
// A 16-bit greyscale PNG as it is stored (no gamma or other transform): depth layers.
std::vector<uint16_t> readPngGray16(const std::string& path, int& width, int& height);

// "VFRGBA32F <width> <height>\n" then width*height*4 little-endian floats, top row first.
void writeRawRGBA(const std::string& path, const PartialImage& img);
PartialImage readRawRGBA(const std::string& path);

}  // namespace farm
