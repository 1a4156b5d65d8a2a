/// @file test_image.cpp  Tests of io/image.h: libpng round trips, other PNG kinds, damaged files refused.
#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/io/image.h>

#include <gtest/gtest.h>

#include <png.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;
using namespace voxnoise::io;

namespace {

Image gradient(int w, int h)
{
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(size_t(w) * size_t(h) * 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            uint8_t* p = &img.rgba[(size_t(y) * size_t(w) + size_t(x)) * 4];
            p[0] = uint8_t(x * 7);
            p[1] = uint8_t(y * 13);
            p[2] = uint8_t(x ^ y);
            p[3] = uint8_t(255 - x);
        }
    return img;
}

/// A PNG of another kind, written with libpng's simplified API (independent of encodePng).
std::string otherPng(png_uint_32 format, int w, int h, std::vector<uint8_t>& pixels)
{
    png_image im{};
    im.version = PNG_IMAGE_VERSION;
    im.width = png_uint_32(w);
    im.height = png_uint_32(h);
    im.format = format;
    pixels.resize(PNG_IMAGE_SIZE(im));
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = uint8_t(i * 31 + 7);
    png_alloc_size_t size = 0;
    EXPECT_TRUE(png_image_write_get_memory_size(im, size, 0, pixels.data(), 0, nullptr));
    std::string out(size, '\0');
    EXPECT_TRUE(png_image_write_to_memory(&im, &out[0], &size, 0, pixels.data(), 0, nullptr));
    out.resize(size);
    return out;
}

}  // namespace

TEST(Image, WriteAndReadGiveBackEveryPixel)
{
    const std::string path = (fs::temp_directory_path() / ("vn_image_" + std::to_string(::getpid()) + ".png")).string();
    const Image img = gradient(37, 21);
    writePng(path, img);
    const Image back = readPng(path);
    EXPECT_EQ(back.width, 37);
    EXPECT_EQ(back.height, 21);
    EXPECT_EQ(back.rgba, img.rgba);
    fs::remove(path);
}

TEST(Image, GreyAndRgbFilesAreReadAsOpaqueRgba)
{
    std::vector<uint8_t> px;
    const Image g = decodePng(otherPng(PNG_FORMAT_GRAY, 5, 3, px));
    ASSERT_EQ(g.rgba.size(), 5u * 3u * 4u);
    for (size_t i = 0; i < 15; ++i) {
        EXPECT_EQ(g.rgba[4 * i], px[i]);
        EXPECT_EQ(g.rgba[4 * i + 2], px[i]);
        EXPECT_EQ(g.rgba[4 * i + 3], 255);
    }
    const Image c = decodePng(otherPng(PNG_FORMAT_RGB, 4, 4, px));
    for (size_t i = 0; i < 16; ++i) {
        EXPECT_EQ(c.rgba[4 * i + 1], px[3 * i + 1]);
        EXPECT_EQ(c.rgba[4 * i + 3], 255);
    }
}

TEST(Image, DamagedTruncatedAndForeignBytesAreInputErrorsNamingTheSource)
{
    const std::string good = encodePng(gradient(64, 64));
    EXPECT_THROW(decodePng("", "x.png"), InputError);
    EXPECT_THROW(decodePng("GIF89a and then some", "x.png"), InputError);
    for (size_t cut : {size_t(8), size_t(20), size_t(40), good.size() / 2, good.size() - 13}) {
        try {
            decodePng(good.substr(0, cut), "cut.png");
            ADD_FAILURE() << "a file cut at " << cut << " of " << good.size() << " bytes was read";
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("cut.png"), std::string::npos) << e.what();
        }
    }
    std::mt19937 rng(7);
    int refused = 0;
    for (int k = 0; k < 64; ++k) {  // byte flips: refused (CRC) or decoded, never a crash
        std::string bad = good;
        bad[8 + rng() % (bad.size() - 8)] ^= char(1 + rng() % 255);
        try {
            const Image img = decodePng(bad, "flip.png");
            EXPECT_EQ(img.rgba.size(), size_t(img.width) * size_t(img.height) * 4);
        } catch (const InputError&) {
            ++refused;
        }
    }
    EXPECT_GT(refused, 32);
    EXPECT_THROW(readPng("/nonexistent/folder/x.png"), InputError);
}

TEST(Image, ASizeThatDoesNotMatchThePixelsIsRefused)
{
    Image img = gradient(4, 4);
    img.rgba.pop_back();
    EXPECT_THROW(encodePng(img), std::invalid_argument);
    EXPECT_THROW(encodePng(Image{}), std::invalid_argument);
}

TEST(Image, AnUnwritableTargetIsAnIoErrorAndLeavesNothing)
{
    try {
        writePng("/nonexistent/folder/x.png", gradient(2, 2));
        FAIL() << "no exception";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/folder/x.png"), std::string::npos);
    }
}
