/// @file hash.h  The permutations P of modified noise as policies, the hash registry, and the chained lattice hash.
///
/// Layered as in OSL's oslnoise.h: a hash is a policy type with `perm()`, so a new hash is a
/// new policy and not a copy of the kernels.  A new hash is: its policy below (perm, ring,
/// range, period, name, the name of its GLSL twin), a value of `Hash`, its entry in
/// `HashPolicies`, and its GLSL twin in gpu/shaders/hash.glsl.  Every list of hashes (parsers,
/// help texts, the scene schema, reports, the kernel dispatch, the GLSL selection, tests that
/// cover every hash) is read from the registry.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxnoise::noise {

/// The lattice hashes, in the order of the registry (HashPolicies).
enum class Hash { Bbs61, Perm289, Pcg };

/// Olano 2005, section 3: "square and mod" with the Blum-Blum-Shub modulus 61.
struct HashBbs61 {
    static constexpr uint64_t kRing = 61;     ///< lattice coordinates may be reduced mod this
    static constexpr uint32_t kRange = 61;    ///< P takes values in [0, kRange)
    static constexpr uint64_t kPeriod = 61;   ///< the noise repeats with this period on every axis
    static constexpr const char* kName = "bbs61";
    static constexpr const char* kGlsl = "vn_permBbs61";  ///< the twin of perm() in gpu/shaders/hash.glsl
    static constexpr Hash kId = Hash::Bbs61;
    static constexpr uint32_t perm(uint32_t k)
    {
        const uint32_t m = k % 61u;
        return (m * m) % 61u;
    }
};

/// McEwan, Sheets, Gustavson, Richardson, "Efficient computational noise in GLSL" (JGT 2012):
/// the permutation polynomial (34 k + 10) k mod 289.
struct HashPerm289 {
    static constexpr uint64_t kRing = 289;
    static constexpr uint32_t kRange = 289;
    static constexpr uint64_t kPeriod = 289;
    static constexpr const char* kName = "perm289";
    static constexpr const char* kGlsl = "vn_permPerm289";
    static constexpr Hash kId = Hash::Perm289;
    static constexpr uint32_t perm(uint32_t k)
    {
        const uint32_t m = k % 289u;
        return ((34u * m + 10u) * m) % 289u;
    }
};

/// Jarzynski & Olano, "Hash Functions for GPU Rendering" (JCGT 2020), PCG (the 32-bit RXS-M-XS
/// output), keeping the top 16 bits so that P has range 65536 as the spec fixes.
struct HashPcg {
    static constexpr uint64_t kRing = uint64_t(1) << 32;
    static constexpr uint32_t kRange = 65536;
    static constexpr uint64_t kPeriod = 0;    ///< 2^32 is treated as none
    static constexpr const char* kName = "pcg";
    static constexpr const char* kGlsl = "vn_permPcg";
    static constexpr Hash kId = Hash::Pcg;
    static constexpr uint32_t perm(uint32_t v)
    {
        const uint32_t state = v * 747796405u + 2891336453u;
        const uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
        return ((word >> 22u) ^ word) >> 16u;
    }
};

/// A list of hash policies.
template <class... HashTs>
struct HashList {};

/// The registry: every hash the library knows, in the order of `Hash`.
using HashPolicies = HashList<HashBbs61, HashPerm289, HashPcg>;

/// One row of the registry, read from a policy: what names, parses, validates and picks a hash.
struct HashInfo {
    Hash hash;
    const char* name;   ///< as in scenes, --hash and Python's hash=
    uint64_t ring;      ///< lattice coordinates are reduced mod this (2^32: the uint32 wrap)
    uint32_t range;     ///< P takes values in [0, range)
    uint64_t period;    ///< the noise's own period on every axis; 0 = none
    const char* glsl;   ///< the GLSL twin of perm() (gpu/shaders/hash.glsl)
    /// A periodic hash has a period of its own, and so a table (mode `table`).
    constexpr bool periodic() const { return period != 0; }
};

namespace detail {
template <class HashT>
constexpr HashInfo hashRow()
{
    return {HashT::kId, HashT::kName, HashT::kRing, HashT::kRange, HashT::kPeriod, HashT::kGlsl};
}
template <class... HashTs>
constexpr std::array<HashInfo, sizeof...(HashTs)> hashRows(HashList<HashTs...>)
{
    return {hashRow<HashTs>()...};
}
template <class... HashTs, class FnT>
constexpr bool withHashIn(HashList<HashTs...>, Hash h, FnT& fn)
{
    return ((HashTs::kId == h ? (fn(HashTs{}), true) : false) || ...);
}
template <class... HashTs, class FnT>
constexpr void forEachHashIn(HashList<HashTs...>, FnT& fn)
{
    (fn(HashTs{}), ...);
}
template <size_t I, size_t N>
constexpr bool registryInEnumOrder(const std::array<HashInfo, N>& rows)
{
    if constexpr (I == N) return true;
    else return rows[I].hash == Hash(I) && registryInEnumOrder<I + 1, N>(rows);
}
}  // namespace detail

/// The registry's rows, in the order of `Hash`.
inline constexpr auto kHashRegistry =
    detail::hashRows(HashPolicies{});
static_assert(detail::registryInEnumOrder<0>(kHashRegistry), "HashPolicies must list the hashes in the order of Hash");

/// Calls fn(HashT{}) with the policy of @a h; false (fn not called) where no row has @a h.
template <class FnT>
constexpr bool withHash(Hash h, FnT&& fn)
{
    return detail::withHashIn(HashPolicies{}, h, fn);
}

/// Calls fn(HashT{}) with every policy of the registry, in its order.
template <class FnT>
constexpr void forEachHash(FnT&& fn)
{
    detail::forEachHashIn(HashPolicies{}, fn);
}

/// The row of @a h; throws std::invalid_argument for a value with no row.
inline const HashInfo& hashInfo(Hash h)
{
    for (const HashInfo& info : kHashRegistry)
        if (info.hash == h) return info;
    throw std::invalid_argument("hash " + std::to_string(int(h)) + " has no row in the hash registry (hash.h)");
}

/// The registry's hashes in its order; @a periodicOnly: those with a period (and so a table).
inline std::vector<Hash> hashList(bool periodicOnly = false)
{
    std::vector<Hash> r;
    for (const HashInfo& info : kHashRegistry)
        if (!periodicOnly || info.periodic()) r.push_back(info.hash);
    return r;
}

/// The chained hash H_n with the last axis innermost:
/// H4(X,Y,Z,W) = P(X + P(Y + P(Z + P(W)))).  @a k holds the n lattice coordinates.
/// Sums wrap as uint32, which is what pcg asks and harmless for the small rings.
template <class HashT, int N>
inline uint32_t chainHash(const uint32_t* k)
{
    uint32_t h = HashT::perm(k[N - 1]);
    for (int a = N - 2; a >= 0; --a) h = HashT::perm(k[a] + h);
    return h;
}

}  // namespace voxnoise::noise
