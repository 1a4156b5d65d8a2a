/// @file png.cpp  PNG (ISO/IEC 15948) writing and reading with zlib's compress/uncompress and crc32.
#include <voxnoise/gpu/png.h>

#include <zlib.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace voxnoise::gpu {

namespace {

void put32(std::vector<uint8_t>& b, uint32_t v)
{
    for (int s = 24; s >= 0; s -= 8) b.push_back(uint8_t(v >> s));
}

uint32_t get32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

void chunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& data)
{
    put32(out, uint32_t(data.size()));
    const size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data.begin(), data.end());
    // The CRC covers the type and the data, not the length (PNG spec, section 5.3).
    put32(out, uint32_t(crc32(0L, out.data() + start, uInt(out.size() - start))));
}

const uint8_t kSignature[8] = {137, 80, 78, 71, 13, 10, 26, 10};

}  // namespace

void writePng(const std::string& path, const Image& img)
{
    if (img.width < 1 || img.height < 1 || img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
        throw std::invalid_argument("writePng: image size does not match its pixels");
    std::vector<uint8_t> raw;
    const size_t rowBytes = size_t(img.width) * 4;
    raw.reserve((rowBytes + 1) * size_t(img.height));
    for (int y = 0; y < img.height; ++y) {
        raw.push_back(0);  // filter type 0 (None)
        raw.insert(raw.end(), img.rgba.begin() + long(rowBytes * size_t(y)), img.rgba.begin() + long(rowBytes * size_t(y + 1)));
    }
    uLongf zlen = compressBound(uLong(raw.size()));
    std::vector<uint8_t> z(zlen);
    if (compress2(z.data(), &zlen, raw.data(), uLong(raw.size()), 6) != Z_OK) throw std::runtime_error("zlib compress failed");
    z.resize(zlen);
    std::vector<uint8_t> out(kSignature, kSignature + 8);
    std::vector<uint8_t> ihdr;
    put32(ihdr, uint32_t(img.width));
    put32(ihdr, uint32_t(img.height));
    ihdr.insert(ihdr.end(), {8, 6, 0, 0, 0});  // 8 bits, colour type 6 (RGBA), deflate, filter 0, no interlace
    chunk(out, "IHDR", ihdr);
    chunk(out, "IDAT", z);
    chunk(out, "IEND", {});
    std::ofstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("cannot write PNG file '" + path + "' (does its folder exist?)");
    f.write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size()));
    if (!f) throw std::runtime_error("writing PNG file '" + path + "' failed");
}

Image readPng(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error("cannot open PNG file '" + path + "'");
    std::vector<uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (b.size() < 8 || std::memcmp(b.data(), kSignature, 8) != 0) throw std::runtime_error("'" + path + "' is not a PNG");
    Image img;
    std::vector<uint8_t> z;
    size_t pos = 8;
    while (pos + 12 <= b.size()) {
        const uint32_t len = get32(&b[pos]);
        if (pos + 12 + len > b.size()) throw std::runtime_error("'" + path + "': truncated chunk");
        const std::string type(reinterpret_cast<const char*>(&b[pos + 4]), 4);
        const uint8_t* d = &b[pos + 8];
        if (uint32_t(crc32(0L, &b[pos + 4], uInt(len + 4))) != get32(d + len))
            throw std::runtime_error("'" + path + "': CRC mismatch in chunk " + type);
        if (type == "IHDR") {
            img.width = int(get32(d));
            img.height = int(get32(d + 4));
            if (d[8] != 8 || d[9] != 6 || d[12] != 0)
                throw std::runtime_error("'" + path + "': only 8-bit RGBA non-interlaced PNGs are read here");
        } else if (type == "IDAT") {
            z.insert(z.end(), d, d + len);
        } else if (type == "IEND") {
            break;
        }
        pos += 12 + len;
    }
    const size_t rowBytes = size_t(img.width) * 4;
    std::vector<uint8_t> raw((rowBytes + 1) * size_t(img.height));
    uLongf rawLen = uLongf(raw.size());
    if (img.width < 1 || uncompress(raw.data(), &rawLen, z.data(), uLong(z.size())) != Z_OK || rawLen != raw.size())
        throw std::runtime_error("'" + path + "': bad image data");
    img.rgba.resize(rowBytes * size_t(img.height));
    for (int y = 0; y < img.height; ++y) {
        const uint8_t filter = raw[size_t(y) * (rowBytes + 1)];
        const uint8_t* src = &raw[size_t(y) * (rowBytes + 1) + 1];
        uint8_t* dst = &img.rgba[size_t(y) * rowBytes];
        const uint8_t* up = y > 0 ? dst - rowBytes : nullptr;
        for (size_t x = 0; x < rowBytes; ++x) {
            const int a = x >= 4 ? dst[x - 4] : 0, u = up ? up[x] : 0, c = (x >= 4 && up) ? up[x - 4] : 0;
            int pred = 0;
            switch (filter) {
                case 0: pred = 0; break;
                case 1: pred = a; break;
                case 2: pred = u; break;
                case 3: pred = (a + u) / 2; break;
                case 4: {  // Paeth (PNG spec, section 9.4)
                    const int p = a + u - c, pa = std::abs(p - a), pb = std::abs(p - u), pc = std::abs(p - c);
                    pred = (pa <= pb && pa <= pc) ? a : (pb <= pc ? u : c);
                    break;
                }
                default: throw std::runtime_error("'" + path + "': unknown PNG filter " + std::to_string(filter));
            }
            dst[x] = uint8_t(src[x] + pred);
        }
    }
    return img;
}

}  // namespace voxnoise::gpu
