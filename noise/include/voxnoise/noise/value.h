/// @file value.h  Value noise on the modified-noise hash: lattice values 2H/(R-1) - 1, multilinear blend.
#pragma once

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>
#include <voxnoise/noise/modified.h>

namespace voxnoise::noise {

/// Value noise in [-1, 1].  @a CubicT selects the quintic fade s(t) (the spec's "value-cubic"
/// interpolates with s(t)) instead of plain t ("value-linear").
template <class RealT, class HashT, int N, bool CubicT>
inline RealT valueNoise(const AxisSplit* split)
{
    RealT s[N], v[1 << N];
    for (int a = 0; a < N; ++a) {
        const RealT f = static_cast<RealT>(split[a].f);
        s[a] = CubicT ? fadeQuintic(f) : f;
    }
    const RealT scale = RealT(2) / RealT(HashT::kRange - 1);
    for (int c = 0; c < (1 << N); ++c) {
        uint32_t k[N];
        for (int a = 0; a < N; ++a) k[a] = ((c >> a) & 1) ? split[a].i1 : split[a].i0;
        v[c] = RealT(chainHash<HashT, N>(k)) * scale - RealT(1);
    }
    // Bug fix (tests/noise/test_value.cpp, Value.RangeWithinMinusOneOne): in float, the Horner
    // form of s(t) overshoots 1 by up to ~5e-7 near t = 1 (t (6t - 15) + 10 cancels from 10 to 1),
    // so a blend towards a corner value of +-1 left [-1, 1] (measured 1.0000006).  Clamping
    // changes only such out-of-range results.
    const RealT r = detail::nestedLerp<RealT, N>(v, s);
    return r > RealT(1) ? RealT(1) : (r < RealT(-1) ? RealT(-1) : r);
}

}  // namespace voxnoise::noise
