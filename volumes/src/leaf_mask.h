/// @file leaf_mask.h  A leaf's 512 flags as its value mask's 8 words (volumes-internal).
#pragma once

#include <cstdint>
#include <cstring>

namespace voxnoise::volumes {

/// 64 flags (bytes 0 or 1) as the bits of a word, flag b at bit b: for 8 bytes at a time the
/// multiply by 0x0102040810204080 moves byte i's low bit to bit 56 + i, with no two partial
/// products on the same bit (8i + 56 - 7j is distinct for each i, j in 0..7), so no carries.
inline uint64_t packFlags(const uint8_t* flags)
{
    uint64_t bits = 0;
    for (int b = 0; b < 64; b += 8) {
        uint64_t x;
        std::memcpy(&x, flags + b, 8);  // little-endian: byte i of x is flags[b + i]
        bits |= ((x * 0x0102040810204080ULL) >> 56) << b;
    }
    return bits;
}

}  // namespace voxnoise::volumes
