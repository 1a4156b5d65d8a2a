/// @file test_hash.cpp  Tests of hash.h: the permutations P against the spec's formulas, the chained hash and the registry.
#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/noise.h>

#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cctype>
#include <random>
#include <set>
#include <string>

using namespace voxnoise::noise;
using testref::specH;
using testref::specP;

namespace {

template <class HashT>
void expectPermMatchesSpec(Hash h)
{
    std::mt19937_64 rng(3);
    for (uint32_t k = 0; k < 70000; ++k) ASSERT_EQ(int64_t(HashT::perm(k)), specP(h, k)) << HashT::kName << " k=" << k;
    for (int i = 0; i < 100000; ++i) {
        const uint32_t k = uint32_t(rng());
        ASSERT_EQ(int64_t(HashT::perm(k)), specP(h, k)) << HashT::kName << " k=" << k;
        ASSERT_LT(HashT::perm(k), HashT::kRange);
    }
}

template <class HashT, int N>
void expectChainMatchesSpec(Hash h)
{
    // The library hashes lattice coordinates already reduced into the hash's ring (lattice.h);
    // the spec hashes the integers themselves, negative ones included.
    std::mt19937_64 rng(4 + N);
    std::uniform_int_distribution<int64_t> u(-3000000000LL, 3000000000LL);
    for (int i = 0; i < 20000; ++i) {
        int64_t K[4];
        uint32_t k[4];
        for (int a = 0; a < N; ++a) {
            K[a] = u(rng);
            k[a] = uint32_t(testref::posMod(K[a], int64_t(HashT::kRing)));
        }
        ASSERT_EQ(int64_t(chainHash<HashT, N>(k)), specH(h, K, N)) << HashT::kName << " " << N << "D";
    }
}

}  // namespace

TEST(Hash, PermutationsMatchTheSpecFormulas)
{
    forEachHash([](auto h) { expectPermMatchesSpec<decltype(h)>(decltype(h)::kId); });
}

TEST(Hash, ChainedHashIsLastAxisInnermost)
{
    forEachHash([](auto h) {
        using HashT = decltype(h);
        expectChainMatchesSpec<HashT, 1>(HashT::kId);
        expectChainMatchesSpec<HashT, 2>(HashT::kId);
        expectChainMatchesSpec<HashT, 3>(HashT::kId);
        expectChainMatchesSpec<HashT, 4>(HashT::kId);
    });
    // The factorisation identities of the spec: H3(X,Y,Z) = H2(X, Y + P(Z)), H4 = H3(X, Y, Z + P(W)).
    for (uint32_t x = 0; x < 61; x += 7)
        for (uint32_t y = 0; y < 61; y += 5)
            for (uint32_t z = 0; z < 61; z += 3)
                for (uint32_t w = 0; w < 61; w += 11) {
                    const uint32_t k4[4] = {x, y, z, w}, k3[3] = {x, y, z + HashBbs61::perm(w)};
                    const uint32_t k3b[3] = {x, y, z}, k2[2] = {x, y + HashBbs61::perm(z)};
                    EXPECT_EQ((chainHash<HashBbs61, 4>(k4)), (chainHash<HashBbs61, 3>(k3)));
                    EXPECT_EQ((chainHash<HashBbs61, 3>(k3b)), (chainHash<HashBbs61, 2>(k2)));
                }
}

TEST(Hash, PeriodsAndRanges)
{
    EXPECT_EQ(HashBbs61::kRange, 61u);
    EXPECT_EQ(HashPerm289::kRange, 289u);
    EXPECT_EQ(HashPcg::kRange, 65536u);
    EXPECT_EQ(hashPeriod(Hash::Bbs61), 61u);
    EXPECT_EQ(hashPeriod(Hash::Perm289), 289u);
    EXPECT_EQ(hashPeriod(Hash::Pcg), 0u);
    for (int64_t k = -1000; k < 1000; ++k) {
        EXPECT_EQ(specP(Hash::Bbs61, k), specP(Hash::Bbs61, k + 61));
        EXPECT_EQ(specP(Hash::Perm289, k), specP(Hash::Perm289, k + 289));
    }
    // (34k + 10)k mod 289 is a permutation polynomial (McEwan et al. 2012); k^2 mod 61 takes the
    // 31 quadratic residues (and 0) only, as Olano's section 3 accepts.
    std::set<uint32_t> p289, p61;
    for (uint32_t k = 0; k < 289; ++k) p289.insert(HashPerm289::perm(k));
    for (uint32_t k = 0; k < 61; ++k) p61.insert(HashBbs61::perm(k));
    EXPECT_EQ(p289.size(), 289u);
    EXPECT_EQ(p61.size(), 31u);
    // pcg's top 16 bits cover the whole range on a modest sample.
    std::set<uint32_t> pcg;
    for (uint32_t k = 0; k < 2000000 && pcg.size() < 65536; ++k) pcg.insert(HashPcg::perm(k));
    EXPECT_EQ(pcg.size(), 65536u);
}

// The registry (hash.h) is the one list of hashes: each row is read from its policy, in the order
// of Hash, and names, parses, periods and the table rule all follow it.
TEST(Hash, RegistryRowsFollowThePolicies)
{
    ASSERT_FALSE(kHashRegistry.empty());
    size_t index = 0, visited = 0;
    std::set<std::string> names;
    forEachHash([&](auto h) {
        using HashT = decltype(h);
        ++visited;
        const HashInfo& info = hashInfo(HashT::kId);
        EXPECT_EQ(&info, &kHashRegistry[index]) << HashT::kName;
        EXPECT_EQ(size_t(info.hash), index++);
        EXPECT_STREQ(info.name, HashT::kName);
        EXPECT_EQ(info.ring, HashT::kRing);
        EXPECT_EQ(info.range, HashT::kRange);
        EXPECT_EQ(info.period, HashT::kPeriod);
        EXPECT_EQ(info.glsl, std::string("vn_perm") + char(std::toupper(HashT::kName[0])) + (HashT::kName + 1))
            << "the GLSL twin's name mirrors the C++ name";
        EXPECT_TRUE(names.insert(info.name).second) << "two rows named " << info.name;
        EXPECT_EQ(toString(info.hash), std::string(info.name));
        ASSERT_TRUE(parseHash(info.name).has_value()) << info.name;
        EXPECT_EQ(*parseHash(info.name), info.hash);
        EXPECT_NE(hashNames().find(info.name), std::string::npos) << hashNames();
        EXPECT_EQ(hashNames(true).find(info.name) != std::string::npos, info.periodic()) << hashNames(true);
        EXPECT_EQ(hashPeriod(info.hash), info.period);
        // The spec's own statement of the hash has a row for it too (the range is its check).
        EXPECT_EQ(testref::specRange(info.hash), int64_t(info.range)) << info.name;
        // A period of its own: P repeats with it; none: the table is refused.
        if (info.periodic()) {
            EXPECT_EQ(info.period, info.ring);
            for (int64_t k = -500; k < 500; ++k) ASSERT_EQ(specP(info.hash, k), specP(info.hash, k + int64_t(info.period)));
        }
        NoiseSpec table;
        table.hash = info.hash;
        table.mode = Mode::Table;
        if (info.periodic()) EXPECT_NO_THROW(validate(table, 3)) << info.name;
        else EXPECT_THROW(validate(table, 3), std::invalid_argument) << info.name;
    });
    EXPECT_EQ(visited, kHashRegistry.size());
    EXPECT_EQ(hashList().size(), kHashRegistry.size());
    EXPECT_FALSE(parseHash("md5").has_value());
    // A value with no row is refused, not taken for another hash.
    EXPECT_THROW(hashInfo(Hash(int(kHashRegistry.size()))), std::invalid_argument);
    EXPECT_FALSE(withHash(Hash(int(kHashRegistry.size())), [](auto) {}));
}
