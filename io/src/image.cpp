/// @file image.cpp  PNG encoding and decoding with libpng, in memory; files through AtomicFile / readFile.
#include <voxnoise/io/image.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace voxnoise::io {

namespace {

// libpng reports errors through a callback that must not return: it longjmps back to the setjmp
// in encode / decode.  No C++ object with a destructor is created between a setjmp and its
// longjmp (the buffers live in the caller's Context), so the jump skips no destructor.
struct Context {
    char error[256] = {0};
    std::string* out = nullptr;       // encoding: the PNG bytes
    const std::string* in = nullptr;  // decoding: the PNG bytes
    size_t pos = 0;
    std::vector<png_bytep> rows;      // decoding: row pointers into the caller's image
};

extern "C" void onPngError(png_structp png, png_const_charp msg)
{
    auto* c = static_cast<Context*>(png_get_error_ptr(png));
    std::snprintf(c->error, sizeof c->error, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

extern "C" void onPngWarning(png_structp, png_const_charp) {}  // decoding goes on; nothing to tell

extern "C" void writeBytes(png_structp png, png_bytep data, png_size_t n)
{
    auto* c = static_cast<Context*>(png_get_io_ptr(png));
    c->out->append(reinterpret_cast<const char*>(data), n);
}

extern "C" void flushBytes(png_structp) {}

extern "C" void readBytes(png_structp png, png_bytep data, png_size_t n)
{
    auto* c = static_cast<Context*>(png_get_io_ptr(png));
    if (n > c->in->size() - c->pos) png_error(png, "the file ends early (truncated)");
    std::memcpy(data, c->in->data() + c->pos, n);
    c->pos += n;
}

/// False on a libpng error (its text in c.error); @a rows: one pointer a row into the pixels.
bool encode(Context& c, const Image& img, png_bytep* rows)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &c, onPngError, onPngWarning);
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, info ? &info : nullptr);
        return false;
    }
    png_set_write_fn(png, &c, writeBytes, flushBytes);
    png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    png_write_image(png, rows);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

/// The header, then the pixels into @a img (both owned by the caller, so a longjmp frees nothing).
bool decode(Context& c, Image& img)
{
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &c, onPngError, onPngWarning);
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
        return false;
    }
    png_set_read_fn(png, &c, readBytes);
    png_set_user_limits(png, kMaxImageSide, kMaxImageSide);
    png_set_chunk_malloc_max(png, 64 << 20);
    png_read_info(png, info);
    const png_byte type = png_get_color_type(png, info);
    png_set_expand(png);  // palette -> RGB, grey below 8 bits -> 8 bits, tRNS -> alpha
    png_set_strip_16(png);
    if (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
    if (!(type & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS)) png_set_filler(png, 0xff, PNG_FILLER_AFTER);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if (png_get_rowbytes(png, info) != size_t(w) * 4) png_error(png, "cannot convert this PNG to 8-bit RGBA");
    img.width = int(w);
    img.height = int(h);
    img.rgba.resize(size_t(w) * size_t(h) * 4);  // at most 4 GiB: the user limits above
    c.rows.resize(h);
    for (png_uint_32 y = 0; y < h; ++y) c.rows[y] = img.rgba.data() + size_t(y) * size_t(w) * 4;
    png_read_image(png, c.rows.data());
    png_read_end(png, nullptr);
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
}

}  // namespace

std::string encodePng(const Image& img)
{
    if (img.width < 1 || img.height < 1 || img.width > kMaxImageSide || img.height > kMaxImageSide ||
        img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
        throw std::invalid_argument("encodePng: an image of " + std::to_string(img.width) + " x " + std::to_string(img.height) +
                                    " pixels needs " + std::to_string(size_t(img.width) * size_t(img.height) * 4) +
                                    " bytes, has " + std::to_string(img.rgba.size()));
    std::vector<png_bytep> rows(size_t(img.height));
    for (int y = 0; y < img.height; ++y)
        rows[size_t(y)] = const_cast<png_bytep>(img.rgba.data() + size_t(y) * size_t(img.width) * 4);
    std::string out;
    out.reserve(img.rgba.size() / 2 + 1024);
    Context c;
    c.out = &out;
    if (!encode(c, img, rows.data())) throw IoError(std::string("PNG encoding failed: ") + (c.error[0] ? c.error : "out of memory"));
    return out;
}

void writePng(const std::string& path, const Image& img)
{
    const std::string bytes = encodePng(img);
    writeFileAtomically(path, bytes);
}

Image decodePng(const std::string& bytes, const std::string& name)
{
    static const unsigned char kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0)
        throw InputError(fileMessage(name, "is not a PNG file (no PNG signature)"));
    Context c;
    c.in = &bytes;
    Image img;
    if (!decode(c, img))
        throw InputError(fileMessage(name, std::string("is not a readable PNG: ") + (c.error[0] ? c.error : "out of memory")));
    return img;
}

Image readPng(const std::string& path) { return decodePng(readFile(path, size_t(1) << 31), path); }

}  // namespace voxnoise::io
