/// @file test_leaf_blosc.cpp  leaf_blosc.cpp's frame against blosc_compress_ctx, byte for byte: every
/// length of a leaf, buffers of every kind (copied, whole, split, compressible or not), long sequences
/// on one thread's LZ4 state (so that fastReset clears and re-uses its table), several threads at
/// once, and the leaves of a real cloud; and Blosc reads every frame back to its values.
#include "leaf_blosc.h"
#include "volumes_test_util.h"

#include <gtest/gtest.h>

#include <blosc.h>

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace voxnoise;

namespace {

/// Values of kind @a kind (0..7) for a buffer of @a n.
std::vector<float> values(int kind, size_t n, std::mt19937_64& rng)
{
    std::vector<float> v(n);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (size_t i = 0; i < n; ++i) {
        switch (kind) {
        case 0: v[i] = 0.0f; break;
        case 1: v[i] = 1.0f; break;
        case 2: v[i] = float(i) * 1e-3f; break;
        case 3: {
            const uint32_t bits = uint32_t(rng());
            std::memcpy(&v[i], &bits, 4);
            break;
        }
        case 4: v[i] = 0.3f + 0.5f * unit(rng); break;
        case 5: v[i] = (i / 9) % 2 ? 0.75f : unit(rng); break;
        case 6: v[i] = float(rng() % 3) * 0.5f; break;
        default: v[i] = std::ldexp(unit(rng), -int(rng() % 40)); break;
        }
    }
    return v;
}

/// The frame and the library's bytes for @a v: equal, and Blosc decompresses them to @a v.
void expectSameBytes(const std::vector<float>& v, const std::string& what)
{
    std::vector<char> here(v.size() * 4 + BLOSC_MAX_OVERHEAD), lib(here.size());
    const int a = volumes::bloscLeaf(v.data(), v.size(), here.data());
    const int b = volumes::bloscLeafByLibrary(v.data(), v.size(), lib.data());
    ASSERT_EQ(a, b) << what;
    ASSERT_GT(a, 0) << what;
    ASSERT_EQ(0, std::memcmp(here.data(), lib.data(), size_t(a))) << what;
    std::vector<float> back(v.size());
    ASSERT_EQ(int(v.size() * 4), blosc_decompress_ctx(here.data(), back.data(), back.size() * 4, 1)) << what;
    ASSERT_EQ(0, std::memcmp(back.data(), v.data(), v.size() * 4)) << what;
}

}  // namespace

TEST(LeafBlosc, FramedHereWhereTheBuildHasTheFastBackEnd)
{
    // VOXNOISE_FAST_IO: what volumes/CMakeLists.txt compiled, after it found the versions. Where it
    // did, the libraries this test runs with are those versions (one Debian 12 build), so the frame
    // must be active, or the suite would test only the fallback; where it did not, it is off.
#if VOXNOISE_FAST_IO
    EXPECT_TRUE(volumes::bloscLeafFramedHere())
        << "Blosc " << blosc_get_version_string()
        << ": the fast back-end is compiled, yet the leaf frame is off (another Blosc or LZ4 at run time, or its first-use check failed)";
#else
    EXPECT_FALSE(volumes::bloscLeafFramedHere()) << "built without the fast back-end, yet the leaf frame is on";
#endif
}

TEST(LeafBlosc, SameBytesAsBloscForEveryLengthAndKind)
{
    std::mt19937_64 rng(14);
    for (size_t n = 1; n <= 512; ++n) {
        for (int kind = 0; kind < 8; ++kind) {
            expectSameBytes(values(kind, n, rng), "n " + std::to_string(n) + ", kind " + std::to_string(kind));
        }
    }
}

TEST(LeafBlosc, SameBytesOnSeveralThreadsAtOnce)
{
    std::vector<std::thread> threads;
    std::vector<int> bad(4, 0);
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([t, &bad] {
            std::mt19937_64 rng(100 + uint64_t(t));
            for (int k = 0; k < 3000; ++k) {
                const size_t n = 1 + rng() % 512;
                const auto v = values(int(rng() % 8), n, rng);
                std::vector<char> here(n * 4 + BLOSC_MAX_OVERHEAD), lib(here.size());
                const int a = volumes::bloscLeaf(v.data(), n, here.data());
                const int b = volumes::bloscLeafByLibrary(v.data(), n, lib.data());
                if (a != b || a <= 0 || std::memcmp(here.data(), lib.data(), size_t(a)) != 0) ++bad[size_t(t)];
            }
        });
    }
    for (auto& th : threads) th.join();
    for (int t = 0; t < 4; ++t) EXPECT_EQ(0, bad[size_t(t)]) << "thread " << t;
}

TEST(LeafBlosc, SameBytesForTheLeavesOfACloud)
{
    // A cloud's own leaves: smooth densities and the shell's partial leaves, in tree order.
    const vntest::TempDir dir;
    const auto scene = volumes::parseScene(R"({"domain": {"voxelSize": 0.03}})", "cloud.json");
    volumes::writeFrame(scene, 1, dir / "cloud.vdb");
    const auto density = vntest::readVdb(dir / "cloud.vdb").density;
    ASSERT_TRUE(density);
    size_t leaves = 0, split = 0;
    for (auto leaf = density->tree().cbeginLeaf(); leaf; ++leaf) {
        std::vector<float> active;
        for (auto it = leaf->cbeginValueOn(); it; ++it) active.push_back(*it);
        if (active.empty()) continue;
        ++leaves;
        split += active.size() >= 128;
        std::ostringstream at;
        at << "leaf at " << leaf->origin();
        expectSameBytes(active, at.str());
    }
    EXPECT_GT(leaves, 500u);
    EXPECT_GT(split, 100u);
}
