/// @file label.cpp  Text on RGBA images through FreeType (label.h).
#include "report/label.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>

namespace voxnoise::report {

std::string labelFont()
{
    const char* env = std::getenv("VOXNOISE_FONT");
    for (const std::string& f : {std::string(env ? env : ""), std::string("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")})
        if (!f.empty() && std::ifstream(f).good()) return f;
    return "";
}

int drawLabel(io::Image& img, int x, int y, const std::string& text, int pixels, const uint8_t rgb[3])
{
    const std::string font = labelFont();
    if (font.empty())
        throw std::runtime_error("no font for the figure's labels: install fonts-dejavu-core or set VOXNOISE_FONT to a .ttf file");
    FT_Library lib = nullptr;
    if (FT_Init_FreeType(&lib) != 0) throw std::runtime_error("FreeType did not start");
    std::unique_ptr<FT_LibraryRec_, decltype(&FT_Done_FreeType)> libGuard(lib, FT_Done_FreeType);
    FT_Face face = nullptr;
    if (FT_New_Face(lib, font.c_str(), 0, &face) != 0) throw std::runtime_error("FreeType cannot read the font '" + font + "'");
    std::unique_ptr<FT_FaceRec_, decltype(&FT_Done_Face)> faceGuard(face, FT_Done_Face);
    // Capital letters are about 0.73 em in DejaVu Sans: an em of pixels / 0.73 gives caps of @a pixels.
    FT_Set_Pixel_Sizes(face, 0, FT_UInt(std::max(1, int(pixels / 0.73 + 0.5))));
    const int baseline = y + int(face->size->metrics.ascender >> 6);
    int pen = x;
    for (const unsigned char c : text) {
        if (FT_Load_Char(face, c, FT_LOAD_RENDER) != 0) continue;
        const FT_GlyphSlot g = face->glyph;
        const FT_Bitmap& b = g->bitmap;
        for (int row = 0; row < int(b.rows); ++row)
            for (int col = 0; col < int(b.width); ++col) {
                const int px = pen + g->bitmap_left + col, py = baseline - g->bitmap_top + row;
                if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
                const unsigned a = b.buffer[row * b.pitch + col];
                uint8_t* p = &img.rgba[(size_t(py) * size_t(img.width) + size_t(px)) * 4];
                for (int k = 0; k < 3; ++k) p[k] = uint8_t((p[k] * (255 - a) + rgb[k] * a + 127) / 255);
            }
        pen += int(g->advance.x >> 6);
    }
    return pen - x;
}

}  // namespace voxnoise::report
