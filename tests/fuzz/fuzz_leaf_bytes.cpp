/// @file fuzz_leaf_bytes.cpp  libFuzzer target for the fast writing back-end's leaf bytes
/// (volumes/src/vdb_serialize.h, leaf_blosc.h), which the ASan + UBSan suite does not build (its
/// tree has VOXNOISE_FAST_IO off, to test the fallback): leaves made from the input, written by
/// serializeVdb (the project's serialiser) and by io::Archive, must give the same bytes but the
/// UUID, with Blosc and with no codec; each leaf's active values framed here must be Blosc's own
/// bytes (blosc_compress_ctx) and decompress to the values.
///
/// Input: per leaf, 8 words of value mask, then floats for its active voxels, reused cyclically
/// (so values repeat, as LZ4 needs to find matches); up to 4 leaves.
#include "leaf_blosc.h"
#include "vdb_serialize.h"

#include "vdb_bytes.h"

#include <openvdb/io/Archive.h>
#include <openvdb/openvdb.h>

#include <blosc.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace io = openvdb::io;

std::string archiveBytes(const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression)
{
    struct Writer : io::Archive {
        void writeTo(std::ostream& os, const openvdb::GridCPtrVec& g, const openvdb::MetaMap& m) const { write(os, g, true, m); }
    } archive;
    archive.setCompression(compression);
    std::ostringstream os(std::ios::binary);
    archive.writeTo(os, grids, meta);
    return os.str();
}

void check(bool ok, const char* what)
{
    if (!ok) {
        std::fprintf(stderr, "fuzz_leaf_bytes: %s\n", what);
        std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const bool init = (openvdb::initialize(), true);
    (void)init;
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    size_t at = 0;
    for (int l = 0; l < 4 && size - at >= 64 + 4; ++l) {
        uint64_t mask[8];
        std::memcpy(mask, data + at, 64);
        at += 64;
        const size_t nf = std::min<size_t>((size - at) / 4, 512);
        std::vector<float> pool(nf);
        std::memcpy(pool.data(), data + at, nf * 4);
        at += nf * 4;
        std::vector<float> values(512, 0.0f), active;
        auto* leaf = grid->tree().touchLeaf(openvdb::Coord(8 * l, 0, -8 * l));
        for (int i = 0, k = 0; i < 512; ++i)
            if (mask[i / 64] >> (i % 64) & 1) {
                float v = pool[size_t(k++) % nf];
                if (!std::isfinite(v)) v = 0.5f;  // the grid statistics of NaN differ by design
                values[size_t(i)] = v;
                active.push_back(v);
                leaf->setValueOn(openvdb::Index(i), v);
            }
        if (active.empty()) continue;
        // Blosc's bytes, framed here where the build and the libraries allow (else the library's).
        std::vector<char> here(active.size() * 4 + BLOSC_MAX_OVERHEAD), lib(here.size());
        const int a = voxnoise::volumes::bloscLeaf(active.data(), active.size(), here.data());
        const int b = voxnoise::volumes::bloscLeafByLibrary(active.data(), active.size(), lib.data());
        check(a == b && a > 0 && std::memcmp(here.data(), lib.data(), size_t(a)) == 0, "bloscLeaf differs from blosc_compress_ctx");
        std::vector<float> back(active.size());
        check(blosc_decompress_ctx(here.data(), back.data(), back.size() * 4, 1) == int(back.size() * 4) &&
                  std::memcmp(back.data(), active.data(), back.size() * 4) == 0,
              "the leaf's Blosc bytes do not give its values back");
        // One leaf's bytes as the fill makes them, into a buffer of exactly the bound.
        for (const uint32_t c : {uint32_t(io::COMPRESS_BLOSC | io::COMPRESS_ACTIVE_MASK), uint32_t(io::COMPRESS_ACTIVE_MASK)}) {
            if (!voxnoise::volumes::leafBytesAhead(c)) continue;
            std::vector<char> out(voxnoise::volumes::kMaxLeafBytes);
            check(voxnoise::volumes::serializeActiveValues(mask, values.data(), c, out.data()) <= out.size(), "a leaf's bytes beyond the bound");
        }
    }
    if (grid->tree().leafCount() == 0) return 0;
    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("fuzz_leaf_bytes"));
    const openvdb::GridCPtrVec grids{grid};
    for (const uint32_t c : {uint32_t(io::COMPRESS_BLOSC | io::COMPRESS_ACTIVE_MASK), uint32_t(io::COMPRESS_NONE)}) {
        voxnoise::volumes::VdbScratch scratch;
        voxnoise::volumes::serializeVdb(scratch, grids, meta, c);
        check(vtest::vdbDifference(std::string(scratch.file.data(), scratch.file.size()), archiveBytes(grids, meta, c)).empty(),
              "serializeVdb differs from io::Archive");
    }
    return 0;
}
