/// @file hash.h  The permutations P of modified noise as policies, and the chained lattice hash.
///
/// Layered as in OSL's oslnoise.h: a hash is a policy type with `perm()`, so a new hash is a
/// new policy and not a copy of the kernels.
#pragma once

#include <cstdint>

namespace voxnoise::noise {

/// Olano 2005, section 3: "square and mod" with the Blum-Blum-Shub modulus 61.
struct HashBbs61 {
    static constexpr uint64_t kRing = 61;     ///< lattice coordinates may be reduced mod this
    static constexpr uint32_t kRange = 61;    ///< P takes values in [0, kRange)
    static constexpr const char* kName = "bbs61";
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
    static constexpr const char* kName = "perm289";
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
    static constexpr const char* kName = "pcg";
    static constexpr uint32_t perm(uint32_t v)
    {
        const uint32_t state = v * 747796405u + 2891336453u;
        const uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
        return ((word >> 22u) ^ word) >> 16u;
    }
};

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
