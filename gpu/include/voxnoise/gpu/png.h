/// @file png.h  A tiny PNG writer (8-bit RGBA, filter 0, one zlib IDAT) and a reader for what it writes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::gpu {

/// An 8-bit RGBA image, rows top to bottom.
struct Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgba;
};

/// Writes @a img as PNG (ISO/IEC 15948: signature, IHDR, IDAT = zlib of filter-0 rows, IEND, CRC-32
/// per chunk).  Throws std::runtime_error naming the file when it cannot be written.
void writePng(const std::string& path, const Image& img);

/// Reads an 8-bit RGBA, non-interlaced PNG with filters 0-4 (enough for writePng's files and most others).
Image readPng(const std::string& path);

}  // namespace voxnoise::gpu
