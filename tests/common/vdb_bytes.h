/// @file vdb_bytes.h  Comparing .vdb files' bytes: the header's UUID left out, the head padding taken out
/// (the tests and the fuzz targets use it; no OpenVDB needed).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

namespace vtest {

/// Where two .vdb files' bytes differ, leaving out the header's random UUID (Archive::writeHeader:
/// 36 characters after the magic, the versions and the offsets flag); empty when they do not.
inline std::string vdbDifference(const std::string& a, const std::string& b)
{
    constexpr size_t kUuidAt = 8 + 4 + 4 + 4 + 1, kUuidBytes = 36;
    if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    if (a.size() < kUuidAt + kUuidBytes) return "shorter than a header: " + std::to_string(a.size()) + " bytes";
    for (size_t i = 0; i < a.size(); ++i) {
        if (i == kUuidAt) i += kUuidBytes;
        if (a[i] != b[i]) return "first differing byte at offset " + std::to_string(i) + " of " + std::to_string(a.size());
    }
    return "";
}

/// A .vdb's bytes without its head padding entry ("zz_block_padding", volumes/src/vdb_serialize.h):
/// the file metadata's count one less, the entry gone and every grid's three stream offsets moved
/// back, so that files written with and without it (or padded to another length) compare; the
/// bytes as they are where there is no such entry.
inline std::string unpaddedVdb(const std::string& data)
{
    auto i32 = [&](size_t at) { int32_t v; std::memcpy(&v, data.data() + at, 4); return v; };
    constexpr size_t kMetaAt = 57;  // magic, versions, has-offsets, UUID
    if (data.size() < kMetaAt + 4) return data;
    const int32_t count = i32(kMetaAt);
    size_t p = kMetaAt + 4;
    for (int32_t i = 0; i < count && p < data.size(); ++i) {
        const size_t start = p;
        const int32_t nameBytes = i32(p);
        const std::string name = data.substr(p + 4, size_t(nameBytes));
        p += 4 + size_t(nameBytes);
        p += 4 + size_t(i32(p));  // type name
        p += 4 + size_t(i32(p));  // value
        if (name != "zz_block_padding") continue;
        const int64_t cut = int64_t(p - start);
        std::string out = data.substr(0, start) + data.substr(p);
        const int32_t less = count - 1;
        std::memcpy(&out[kMetaAt], &less, 4);
        int32_t grids;
        std::memcpy(&grids, out.data() + start, 4);
        size_t q = start + 4;  // the descriptors: three strings, then the grid, block and end offsets
        for (int32_t g = 0; g < grids; ++g) {
            for (int k = 0; k < 3; ++k) {
                int32_t n;
                std::memcpy(&n, out.data() + q, 4);
                q += 4 + size_t(n);
            }
            int64_t end = 0;
            for (int k = 0; k < 3; ++k) {
                int64_t v;
                std::memcpy(&v, out.data() + q + 8 * size_t(k), 8);
                v -= cut;
                std::memcpy(&out[q + 8 * size_t(k)], &v, 8);
                end = v;
            }
            q = size_t(end);  // the next descriptor
        }
        return out;
    }
    return data;
}

}  // namespace vtest
