/// @file label.h  Text on the reports' RGBA images (titles, column and row names), through FreeType.
#pragma once

#include <voxnoise/io/image.h>

#include <cstdint>
#include <string>

namespace voxnoise::report {

/// The font of the labels: $VOXNOISE_FONT where set, else DejaVu Sans (Debian's fonts-dejavu-core);
/// "" when neither is readable.
std::string labelFont();

/// Draws @a text (ASCII) in @a rgb over @a img, its top-left corner at (@a x, @a y) and its capital
/// letters about @a pixels high, anti-aliased (FreeType's grey bitmaps as coverage), clipped to the
/// image.  Returns the width drawn; throws std::runtime_error naming the font where none is found
/// or FreeType cannot read it.
int drawLabel(io::Image& img, int x, int y, const std::string& text, int pixels, const uint8_t rgb[3]);

}  // namespace voxnoise::report
