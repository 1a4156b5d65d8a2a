/// @file test_serialize.cpp  vdb_serialize.cpp against io::Archive on grids no cloud makes: every
/// mask-compression case of OpenVDB's Compression.h, every codec, half floats, a grid type without
/// the parallel path, and grids whose names Archive has to make unique.
#include "vdb_serialize.h"

#include "cli_test_util.h"

#include <gtest/gtest.h>

#include <openvdb/io/Archive.h>
#include <openvdb/openvdb.h>

#include <cstring>
#include <sstream>
#include <string>
#include <vector>

using namespace voxnoise;

namespace {

namespace io = openvdb::io;

std::string archiveBytes(const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression)
{
    struct Writer : io::Archive {
        void writeTo(std::ostream& os, const openvdb::GridCPtrVec& g, const openvdb::MetaMap& m) const
        {
            write(os, g, /*seekable=*/true, m);
        }
    } archive;
    archive.setCompression(compression);
    std::ostringstream os(std::ios::binary);
    archive.writeTo(os, grids, meta);
    return os.str();
}

/// Fills leaf @a l of @a grid with active values on a pattern and the given inactive values.
void makeLeaf(openvdb::FloatGrid& grid, int l, const std::vector<float>& inactive, int activeEvery)
{
    auto* leaf = grid.tree().touchLeaf(openvdb::Coord(8 * l, -8 * (l % 3), 16 * (l % 2)));
    for (openvdb::Index i = 0; i < 512; ++i) {
        const bool active = activeEvery > 0 && i % openvdb::Index(activeEvery) == 0;
        if (active) {
            leaf->setValueOn(i, 0.001f * float((i * 37 + openvdb::Index(l) * 11) % 1000));
        } else {
            leaf->setValueOff(i, inactive.empty() ? grid.background() : inactive[i % inactive.size()]);
        }
    }
}

}  // namespace

TEST(Serialize, BytesOfArchiveForEveryMaskCaseAndCodec)
{
    openvdb::initialize();
    auto fog = openvdb::FloatGrid::create(0.0f);
    fog->setName("density");
    fog->setGridClass(openvdb::GRID_FOG_VOLUME);
    fog->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    makeLeaf(*fog, 0, {}, 3);              // inactive = background: NO_MASK_OR_INACTIVE_VALS
    makeLeaf(*fog, 1, {0.5f}, 5);          // NO_MASK_AND_ONE_INACTIVE_VAL
    makeLeaf(*fog, 2, {0.5f, 0.25f}, 7);   // MASK_AND_TWO_INACTIVE_VALS
    makeLeaf(*fog, 3, {0.0f, 0.5f}, 2);    // MASK_AND_ONE_INACTIVE_VAL
    makeLeaf(*fog, 4, {}, 1);              // every voxel active
    makeLeaf(*fog, 5, {0.1f, 0.2f, 0.3f}, 4);  // NO_MASK_AND_ALL_VALS
    makeLeaf(*fog, 6, {}, 0);              // no active voxel
    makeLeaf(*fog, 7, {-0.0f}, 9);         // -0 == background 0
    auto levelSet = openvdb::FloatGrid::create(0.3f);
    levelSet->setName("surface");
    levelSet->setGridClass(openvdb::GRID_LEVEL_SET);
    makeLeaf(*levelSet, 0, {-0.3f}, 6);        // NO_MASK_AND_MINUS_BG
    makeLeaf(*levelSet, 1, {0.3f, -0.3f}, 6);  // MASK_AND_NO_INACTIVE_VALS
    auto vectors = openvdb::Vec3SGrid::create();
    vectors->setName("velocity");
    vectors->tree().setValueOn(openvdb::Coord(3, 4, 5), openvdb::Vec3s(1, 2, 3));
    for (int l = 1; l <= 4; ++l) {  // inactive = background; all active; one other inactive value; two
        auto* leaf = vectors->tree().touchLeaf(openvdb::Coord(8 * l, 0, 0));
        for (openvdb::Index i = 0; i < 512; ++i) {
            const openvdb::Vec3s v(0.001f * float(i), -0.5f * float(l), float((i * 7) % 13));
            if (l == 2 || i % openvdb::Index(2 + l) == 0) leaf->setValueOn(i, v);
            else leaf->setValueOff(i, l == 3 ? openvdb::Vec3s(1, 0, 0) : l == 4 ? openvdb::Vec3s(float(i % 2), 0, 0) : openvdb::Vec3s(0.0f));
        }
    }

    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("test_serialize"));
    const uint32_t codecs[] = {io::COMPRESS_BLOSC | io::COMPRESS_ACTIVE_MASK, io::COMPRESS_NONE, io::COMPRESS_ACTIVE_MASK,
                               io::COMPRESS_ZIP | io::COMPRESS_ACTIVE_MASK, io::COMPRESS_BLOSC};
    for (const bool half : {false, true}) {
        fog->setSaveFloatAsHalf(half);
        const std::vector<openvdb::GridCPtrVec> sets = {
            {fog}, {fog, levelSet, vectors}, {levelSet, fog}, {fog, fog->deepCopy()} /* same name twice */};
        for (uint32_t c : codecs) {
            for (size_t k = 0; k < sets.size(); ++k) {
                SCOPED_TRACE("half " + std::to_string(half) + ", compression " + io::compressionToString(c) + ", set " +
                             std::to_string(k));
                volumes::VdbScratch scratch;
                volumes::serializeVdb(scratch, sets[k], meta, c);
                const std::string ours(scratch.file.data(), scratch.file.size());
                EXPECT_EQ(vtest::vdbDifference(ours, archiveBytes(sets[k], meta, c)), "");

                // With the leaves made ahead by serializeLeaf (PrecomputedLeaves), where it takes them.
                volumes::PrecomputedLeaves pre;
                pre.compression = c;
                std::vector<volumes::Bytes> made(64);
                size_t k2 = 0, taken = 0;
                for (auto leaf = fog->tree().cbeginLeaf(); leaf; ++leaf, ++k2) {
                    if (volumes::serializeLeaf(*leaf, fog->background(), c, made[k2])) {
                        pre.leaves.emplace(&*leaf, volumes::LeafBytes{made[k2].data(), made[k2].size()});
                        ++taken;
                    }
                }
                size_t vectorsTaken = 0;
                for (auto leaf = vectors->tree().cbeginLeaf(); leaf; ++leaf, ++k2) {
                    if (volumes::serializeLeaf(*leaf, vectors->background(), c, made[k2])) {
                        pre.leaves.emplace(&*leaf, volumes::LeafBytes{made[k2].data(), made[k2].size()});
                        ++vectorsTaken;
                    }
                }
                if (!volumes::fastVdbWriterAvailable()) {
                    EXPECT_EQ(taken + vectorsTaken, 0u);  // no fast writer built: serializeLeaf declines every leaf
                } else if ((c & io::COMPRESS_ACTIVE_MASK) && !(c & io::COMPRESS_ZIP)) {
                    EXPECT_EQ(taken, 3u);  // leaves 0 and 7 (inactive 0 and -0) and 4 (all active)
                    EXPECT_EQ(vectorsTaken, 3u);  // the single voxel's leaf, leaves 1 (inactive 0) and 2 (all active)
                } else {
                    EXPECT_EQ(taken + vectorsTaken, 0u);
                }
                volumes::VdbScratch withPre;
                volumes::serializeVdb(withPre, sets[k], meta, c, &pre);  // the vectors' made leaves too, in set 1
                EXPECT_EQ(vtest::vdbDifference(ours, std::string(withPre.file.data(), withPre.file.size())), "");

                // Written again into the same scratch (as each frame is): the same bytes.
                volumes::serializeVdb(scratch, sets[k], meta, c);
                EXPECT_EQ(vtest::vdbDifference(ours, std::string(scratch.file.data(), scratch.file.size())), "");
            }
        }
    }
}

#if VOXNOISE_FAST_IO
TEST(Serialize, GatherActiveGivesTheValuesOfTheOnBitsInOrder)
{
    // Both paths (AVX-512's compress where the CPU has it, and the portable loop) against the
    // plain definition, on masks of every density, whole words on and off, and single bits.
    uint64_t s = 0x2545f4914f6cdd1dULL;
    auto next = [&s] {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        return s;
    };
    float v[512];
    for (int i = 0; i < 512; ++i) v[i] = float(i) + 0.5f;
    for (int trial = 0; trial < 2000; ++trial) {
        uint64_t mask[8];
        for (int w = 0; w < 8; ++w) {
            switch ((trial + w) % 6) {
            case 0: mask[w] = 0; break;
            case 1: mask[w] = ~uint64_t(0); break;
            case 2: mask[w] = uint64_t(1) << (next() % 64); break;
            case 3: mask[w] = next() & next() & next(); break;  // sparse
            case 4: mask[w] = next() | next(); break;           // dense
            default: mask[w] = next(); break;
            }
        }
        std::vector<float> want;
        for (int i = 0; i < 512; ++i)
            if ((mask[i >> 6] >> (i & 63)) & 1) want.push_back(v[i]);
        for (const bool portable : {false, true}) {
            float out[512 + 16];
            const size_t n = volumes::gatherActive(mask, v, out, portable);
            ASSERT_EQ(n, want.size()) << "trial " << trial << (portable ? ", portable" : "");
            ASSERT_EQ(0, std::memcmp(out, want.data(), n * sizeof(float))) << "trial " << trial << (portable ? ", portable" : "");
        }
    }
}
#endif
