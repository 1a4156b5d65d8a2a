/// @file image.h  8-bit RGBA images and their PNG files, through libpng and AtomicFile.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::io {

/// An 8-bit RGBA image, rows top to bottom, 4 bytes a pixel.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
};

/// The largest side readPng accepts (and writePng writes): 32768 pixels, so that a damaged or
/// hostile header cannot ask for gigabytes.
constexpr int kMaxImageSide = 1 << 15;

/// The PNG bytes of @a img (libpng, colour type RGBA, 8 bits, default compression).
/// Throws std::invalid_argument when the size does not match the pixels.
std::string encodePng(const Image& img);

/// Writes @a img as a PNG file through an AtomicFile: @a path is complete or absent afterwards.
/// Throws IoError naming @a path and the cause (full disk, file size limit, read-only folder).
void writePng(const std::string& path, const Image& img);

/// Decodes PNG bytes of any colour type and bit depth (palette, grey, 16-bit, interlaced) into
/// 8-bit RGBA (opaque where the file has no alpha).  Throws InputError naming @a name when the
/// bytes are not a PNG, are damaged or truncated, or the image is larger than kMaxImageSide.
Image decodePng(const std::string& bytes, const std::string& name = "PNG data");

/// Reads a PNG file (readFile + decodePng).  Throws InputError naming @a path.
Image readPng(const std::string& path);

}  // namespace voxnoise::io
