/// @file lattice.h  Fade curves, lerp and the split of a coordinate into lattice cell and fraction.
#pragma once

#include <cmath>
#include <cstdint>

namespace voxnoise::noise {

/// Quintic fade s(t) = t^3 (t (6t - 15) + 10) (Perlin 2002, "Improving noise", section 4).
template <class RealT>
inline RealT fadeQuintic(RealT t)
{
    return t * t * t * (t * (t * RealT(6) - RealT(15)) + RealT(10));
}

/// Cubic fade 3t^2 - 2t^3 of Perlin 1985 ("An image synthesizer").
template <class RealT>
inline RealT fadeCubic(RealT t)
{
    return t * t * (RealT(3) - RealT(2) * t);
}

/// lerp(t, a, b) = a + t (b - a), the argument order of Perlin's reference code.
template <class RealT>
inline RealT lerp(RealT t, RealT a, RealT b)
{
    return a + t * (b - a);
}

/// One axis of a point split into its lattice cell and fraction.
///
/// i0 is floor(p) reduced modulo the axis modulus and then into the hash's ring, i1 is the
/// next lattice coordinate reduced the same way, f = p - floor(p) in [0, 1).  The split is done
/// in double and the reduction on integers (or, beyond 2^62, with an exact fmod), so that no
/// 32-bit float ever holds a lattice coordinate (spec "Common conventions").
struct AxisSplit {
    uint32_t i0 = 0;
    uint32_t i1 = 0;
    double f = 0.0;
};

namespace detail {

/// Non-negative remainder of the integer-valued double @a fl modulo @a m (m >= 1, m <= 2^53).
inline uint64_t floorMod(double fl, uint64_t m)
{
    if (std::fabs(fl) < 4.6e18) {
        const int64_t i = static_cast<int64_t>(fl);
        if ((m & (m - 1)) == 0) return static_cast<uint64_t>(i) & (m - 1);  // 2^k, two's complement
        int64_t r = i % static_cast<int64_t>(m);
        if (r < 0) r += static_cast<int64_t>(m);
        return static_cast<uint64_t>(r);
    }
    // Beyond int64: fmod of doubles is exact (IEEE 754 remainder of representable values).
    double r = std::fmod(fl, static_cast<double>(m));
    if (r < 0) r += static_cast<double>(m);
    return static_cast<uint64_t>(r);
}

}  // namespace detail

/// Split @a p on one axis.
/// @param period  the axis period K (0 = none); the lattice coordinate is reduced modulo K first.
/// @param ring    the hash's own modulus (61, 289, 256 or 2^32); coordinates are then reduced
///                into it, which changes no hash value because the hash depends only on k mod ring.
inline AxisSplit splitAxis(double p, uint64_t period, uint64_t ring)
{
    AxisSplit s;
    double fl = std::floor(p);
    s.f = p - fl;  // exact in double for |p| < 2^52; 0 beyond, where every double is an integer
    // p = -tiny (|p| < 2^-54): p - floor(p) = 1 - tiny rounds to 1.  The nearest representable
    // split is the lattice point fl + 1 with f = 0 (bug fix: this used to keep cell fl with f = 0,
    // a whole unit away, which value noise showed as a jump; tests/noise/test_lattice.cpp).
    if (s.f >= 1.0) {
        s.f = 0.0;
        fl += 1.0;
    }
    if (period != 0) {
        const uint64_t a = detail::floorMod(fl, period);
        const uint64_t b = (a + 1 == period) ? 0 : a + 1;
        s.i0 = static_cast<uint32_t>(a % ring);
        s.i1 = static_cast<uint32_t>(b % ring);
    } else {
        const uint64_t a = detail::floorMod(fl, ring);
        s.i0 = static_cast<uint32_t>(a);
        s.i1 = static_cast<uint32_t>((a + 1) % ring);
    }
    return s;
}

}  // namespace voxnoise::noise
