/// @file modified.h  Olano's modified noise (Graphics Hardware 2005): direct, by rows, factored and tabulated kernels.
///
/// Kernels take the per-axis lattice split (lattice.h) and return raw_n (before the 2/n scale).
/// Canonical evaluation order (the batch path reproduces it bit for bit):
///  - fractions f_a = RealT(split.f), fade weights s_a = fadeQuintic(f_a);
///  - corner c (bit a of c = offset o_a on axis a): hash h = chainHash(corner),
///    dot = sum over a = 0..n-1, in that order, of (bit a of h ? (f_a - o_a) : -(f_a - o_a));
///  - corners blended by nested lerps, axis 0 innermost: lerp(s_0, c0, c1) first, the last
///    axis outermost.  This equals the spec's sum of weight products (Olano eq. 1) up to rounding.
#pragma once

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace voxnoise::noise {

namespace detail {

template <class RealT>
inline RealT signedTerm(uint32_t h, int bit, RealT d)
{
    return ((h >> bit) & 1u) ? d : -d;
}

/// Gradient component +1/-1 from one hash bit.
template <class RealT>
inline RealT gradBit(uint32_t h, int bit)
{
    return ((h >> bit) & 1u) ? RealT(1) : RealT(-1);
}

/// Blend 2^N corner values in place by nested lerps, axis 0 innermost.
template <class RealT, int N>
inline RealT nestedLerp(RealT* v, const RealT* s)
{
    int count = 1 << N;
    for (int a = 0; a < N; ++a) {
        count >>= 1;
        for (int j = 0; j < count; ++j) v[j] = lerp(s[a], v[2 * j], v[2 * j + 1]);
    }
    return v[0];
}

}  // namespace detail

/// raw_n of modified noise, evaluated directly from the 2^n corner gradients.
template <class RealT, class HashT, int N>
inline RealT modifiedRawDirect(const AxisSplit* split)
{
    RealT f[N], s[N], v[1 << N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        s[a] = fadeQuintic(f[a]);
    }
    for (int c = 0; c < (1 << N); ++c) {
        uint32_t k[N];
        for (int a = 0; a < N; ++a) k[a] = ((c >> a) & 1) ? split[a].i1 : split[a].i0;
        const uint32_t h = chainHash<HashT, N>(k);
        RealT dot = detail::signedTerm(h, 0, f[0] - RealT((c >> 0) & 1));
        for (int a = 1; a < N; ++a) dot = dot + detail::signedTerm(h, a, f[a] - RealT((c >> a) & 1));
        v[c] = dot;
    }
    return detail::nestedLerp<RealT, N>(v, s);
}

namespace detail {

/// P(k) for every k below twice the ring, the largest sum the chain forms (a reduced lattice
/// coordinate plus a previous hash), built at compile time from HashT::perm itself.
template <class HashT>
struct PermLut {
    uint16_t v[2 * HashT::kRing];
    constexpr PermLut() : v()
    {
        for (uint32_t k = 0; k < 2 * HashT::kRing; ++k) v[k] = static_cast<uint16_t>(HashT::perm(k));
    }
};
template <class HashT>
inline constexpr PermLut<HashT> kPermLut{};

/// P(k) for a sum of the chain (k < 2 ring): one table load for the periodic hashes.
template <class HashT>
inline uint32_t permChain(uint32_t k)
{
    if constexpr (HashT::kRing <= 1024) return kPermLut<HashT>.v[k];
    else return HashT::perm(k);
}

}  // namespace detail

/// modifiedRawDirect() with the chained hashes of the 2^n corners computed as a tree, the
/// trailing axes' partial chains shared (3D: 14 permutations instead of 24, 4D: 30 instead of
/// 64), each one a table load for bbs61 and perm289.  The hashes are the same integers and the
/// float operations the same, in the same order, so the result is the same bits
/// (test_modified.cpp compares the two).  The point evaluator uses this one.
template <class RealT, class HashT, int N>
inline RealT modifiedRawDirectShared(const AxisSplit* split)
{
    RealT f[N], g[N], s[N], v[1 << N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        g[a] = f[a] - RealT(1);
        s[a] = fadeQuintic(f[a]);
    }
    // h[c]: c's bit a = offset on axis a, built from the last axis down (chainHash's order).
    uint32_t h[1 << N];
    h[0] = detail::permChain<HashT>(split[N - 1].i0);
    h[1] = detail::permChain<HashT>(split[N - 1].i1);
    int count = 2;
    for (int a = N - 2; a >= 0; --a) {
        for (int c = count - 1; c >= 0; --c) {  // in place, from the top: h[c] is read before it is overwritten
            const uint32_t t = h[c];
            h[2 * c] = detail::permChain<HashT>(split[a].i0 + t);
            h[2 * c + 1] = detail::permChain<HashT>(split[a].i1 + t);
        }
        count *= 2;
    }
    for (int c = 0; c < (1 << N); ++c) {
        // f - 0 is f itself, bit for bit, so offset 0 takes f and offset 1 takes f - 1.
        RealT dot = detail::signedTerm(h[c], 0, (c & 1) ? g[0] : f[0]);
        for (int a = 1; a < N; ++a) dot = dot + detail::signedTerm(h[c], a, ((c >> a) & 1) ? g[a] : f[a]);
        v[c] = dot;
    }
    // detail::nestedLerp, written out here so that it is inlined with the rest (out of line, its
    // loads of the just-stored corner values cost a third of the evaluation).
    int width = 1 << N;
    for (int a = 0; a < N; ++a) {
        width >>= 1;
        for (int j = 0; j < width; ++j) v[j] = lerp(s[a], v[2 * j], v[2 * j + 1]);
    }
    return v[0];
}

namespace detail {

/// modifiedRawRows() on given fractions f, f - 1 (g) and fades s, so that derivative.h can run it
/// on forward-mode numbers (modifiedRawRowsGrad): the same operations on the values.
template <class RealT, class HashT, int N>
inline RealT modifiedRawRowsCore(const AxisSplit* split, const RealT* f, const RealT* g, const RealT* s)
{
    constexpr int kFace = 1 << (N - 1);
    RealT face[2][2];  // [o][0] = G_o, [o][1] = R_o
    for (int o = 0; o < 2; ++o) {
        RealT gx[kFace], r[kFace];
        for (int t = 0; t < kFace; ++t) {
            const int c = o | (t << 1);
            uint32_t k[N];
            for (int a = 0; a < N; ++a) k[a] = ((c >> a) & 1) ? split[a].i1 : split[a].i0;
            const uint32_t h = chainHash<HashT, N>(k);
            gx[t] = gradBit<RealT>(h, 0);
            RealT d = signedTerm(h, 1, ((c >> 1) & 1) ? g[1] : f[1]);
            for (int a = 2; a < N; ++a) d = d + signedTerm(h, a, ((c >> a) & 1) ? g[a] : f[a]);
            r[t] = d;
        }
        face[o][0] = nestedLerp<RealT, N - 1>(gx, s + 1);
        face[o][1] = nestedLerp<RealT, N - 1>(r, s + 1);
    }
    const RealT a0 = f[0] * face[0][0] + face[0][1];
    const RealT a1 = g[0] * face[1][0] + face[1][1];
    return lerp(s[0], a0, a1);
}

}  // namespace detail

/// raw_n evaluated by x rows (mode `rows`, n = 2..4): the same function as modifiedRawDirect(),
/// summed in another order, so its last bits differ (within 2e-6 in float, 1e-12 in double,
/// test_modified.cpp).  Along x every factor of the spec's sum but f_x is fixed, so
///     raw_n = lerp(s_x, f_x G_0 + R_0, (f_x - 1) G_1 + R_1)
/// where, on the x face o of the cell (corners with offset o on x), G_o is the nested lerp
/// (axis 1 innermost, as modifiedRawDirect() blends) of the x gradient signs g_x = +-1 and R_o the
/// nested lerp of the corners' other terms ((t_y + t_z) + t_w), t_a = g_a (f_a - o_a).  It is
/// Olano's factorisation (the spec's "Factored evaluation", a lerp of T + f Gz) turned to the x
/// axis: a grid then computes G_0, R_0, G_1, R_1 once per lattice cell and x row of lanes, and each
/// voxel costs two products, two adds and a lerp (batch_kernels.inc, gridRows).
/// Order, operation for operation: f_a = RealT(split.f), s_a = fadeQuintic(f_a), f_a - 1; per
/// face the 2^(n-1) corners c = o + 2 t (t's bit a - 1 = offset on axis a); G_o, R_o by nested
/// lerps over axes 1..n-1; a_0 = f_0 G_0 + R_0 and a_1 = (f_0 - 1) G_1 + R_1 (product, then add:
/// no fused multiply-add); raw = lerp(s_0, a_0, a_1).
template <class RealT, class HashT, int N>
inline RealT modifiedRawRows(const AxisSplit* split)
{
    static_assert(N >= 2 && N <= 4, "evaluation by rows is defined for 2D to 4D");
    RealT f[N], g[N], s[N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        g[a] = f[a] - RealT(1);
        s[a] = fadeQuintic(f[a]);
    }
    return detail::modifiedRawRowsCore<RealT, HashT, N>(split, f, g, s);
}

/// The three 2D functions of the factorisation on one lattice cell with explicit corner rows:
/// t = raw_2 (bits 0, 1), gz and gw = fade-bilerp of the z (bit 2) and w (bit 3) gradient signs.
template <class RealT>
struct Factor2 {
    RealT t, gz, gw;
};

/// The 2D cell with x corners (x0, x1) and y corners (y0, y1), which may carry an offset P(Z).
template <class RealT, class HashT>
inline Factor2<RealT> modifiedFactor2(uint32_t x0, uint32_t x1, uint32_t y0, uint32_t y1, RealT fx,
                                      RealT fy, RealT sx, RealT sy)
{
    const uint32_t p0 = HashT::perm(y0), p1 = HashT::perm(y1);
    const uint32_t h00 = HashT::perm(x0 + p0), h10 = HashT::perm(x1 + p0);
    const uint32_t h01 = HashT::perm(x0 + p1), h11 = HashT::perm(x1 + p1);
    const RealT gx = fx - RealT(1), gy = fy - RealT(1);
    using detail::gradBit;
    using detail::signedTerm;
    Factor2<RealT> r;
    r.t = lerp(sy, lerp(sx, signedTerm(h00, 0, fx) + signedTerm(h00, 1, fy), signedTerm(h10, 0, gx) + signedTerm(h10, 1, fy)),
               lerp(sx, signedTerm(h01, 0, fx) + signedTerm(h01, 1, gy), signedTerm(h11, 0, gx) + signedTerm(h11, 1, gy)));
    r.gz = lerp(sy, lerp(sx, gradBit<RealT>(h00, 2), gradBit<RealT>(h10, 2)),
                lerp(sx, gradBit<RealT>(h01, 2), gradBit<RealT>(h11, 2)));
    r.gw = lerp(sy, lerp(sx, gradBit<RealT>(h00, 3), gradBit<RealT>(h10, 3)),
                lerp(sx, gradBit<RealT>(h01, 3), gradBit<RealT>(h11, 3)));
    return r;
}

namespace detail {

/// raw_3 from two 2D lookups, with the z lattice rows (z0, z1) given (they may carry P(W)).
/// Spec: raw_3 = lerp(s(fz), T(x, y+P(Z)) + fz Gz(..), T(x, y+P(Z+1)) + (fz-1) Gz(..)).
/// Also returns Gw3 = lerp(s(fz), Gw(x, y+P(Z)), Gw(x, y+P(Z+1))) for the 4D step.
template <class RealT, class LookupT>
inline RealT factoredRaw3(const LookupT& lookup, uint32_t z0, uint32_t z1, RealT fz, RealT sz, RealT* gw3)
{
    const Factor2<RealT> a = lookup(z0);
    const Factor2<RealT> b = lookup(z1);
    if (gw3) *gw3 = lerp(sz, a.gw, b.gw);
    return lerp(sz, a.t + fz * a.gz, b.t + (fz - RealT(1)) * b.gz);
}

template <class RealT, class LookupT>
inline RealT factoredRaw4(const LookupT& lookup, uint32_t z0, uint32_t z1, uint32_t w0, uint32_t w1,
                          RealT fz, RealT sz, RealT fw, RealT sw, uint32_t (*perm)(uint32_t))
{
    RealT gwa, gwb;
    const uint32_t pw0 = perm(w0), pw1 = perm(w1);
    const RealT ra = factoredRaw3<RealT>(lookup, z0 + pw0, z1 + pw0, fz, sz, &gwa);
    const RealT rb = factoredRaw3<RealT>(lookup, z0 + pw1, z1 + pw1, fz, sz, &gwb);
    return lerp(sw, ra + fw * gwa, rb + (fw - RealT(1)) * gwb);
}

}  // namespace detail

/// raw_n from 2D evaluations of the factorisation (n = 2, 3, 4): 3D from two, 4D from four.
template <class RealT, class HashT, int N>
inline RealT modifiedRawFactored(const AxisSplit* split)
{
    static_assert(N >= 2 && N <= 4, "factored evaluation is defined for 2D to 4D");
    RealT f[N], s[N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        s[a] = fadeQuintic(f[a]);
    }
    const uint32_t x0 = split[0].i0, x1 = split[0].i1, y0 = split[1].i0, y1 = split[1].i1;
    if constexpr (N == 2) {
        return modifiedFactor2<RealT, HashT>(x0, x1, y0, y1, f[0], f[1], s[0], s[1]).t;
    } else {
        // lookup(zc): the 2D functions at (x, y + P(zc)), the offset added to the integer rows.
        auto lookup = [&](uint32_t zc) {
            const uint32_t pz = HashT::perm(zc);
            return modifiedFactor2<RealT, HashT>(x0, x1, y0 + pz, y1 + pz, f[0], f[1], s[0], s[1]);
        };
        if constexpr (N == 3) {
            return detail::factoredRaw3<RealT>(lookup, split[2].i0, split[2].i1, f[2], s[2], nullptr);
        } else {
            return detail::factoredRaw4<RealT>(lookup, split[2].i0, split[2].i1, split[3].i0, split[3].i1,
                                               f[2], s[2], f[3], s[3], &HashT::perm);
        }
    }
}

/// The spec's 2D table of (T, Gz, Gw): W x W texels, W = R r, texel (i, j) holding the functions
/// at ((i + 0.5) / r, (j + 0.5) / r), stored as float RGBA (A = 0) exactly as the GPU texture
/// receives it.  Texel (i, j) is at index 4 (j W + i).
struct ModifiedTable {
    int res = 0;       ///< r, texels per lattice unit
    int period = 0;    ///< R, the hash's period
    int width = 0;     ///< W = R r
    std::vector<float> rgba;

    /// Build (in double, then rounded to float) for a periodic hash (HashT::kPeriod != 0).
    template <class HashT>
    static ModifiedTable build(int res);
};

/// One bilinear GL_LINEAR / GL_REPEAT fetch of the table at the 2D point whose lattice
/// coordinates are (xi, yi) (integers, any size: reduced mod R here) and fractions (fx, fy).
/// u = x r - 0.5 is split with the integer part kept exact: i0 = xi r + floor(fx r - 0.5).
template <class RealT>
inline Factor2<RealT> sampleTable(const ModifiedTable& tab, uint32_t xi, uint32_t yi, RealT fx, RealT fy)
{
    const int64_t r = tab.res, W = tab.width, R = tab.period;
    const RealT ux = fx * RealT(r) - RealT(0.5), uy = fy * RealT(r) - RealT(0.5);
    const RealT flx = std::floor(ux), fly = std::floor(uy);
    const RealT tx = ux - flx, ty = uy - fly;
    const int64_t ix = ((int64_t(xi % uint32_t(R)) * r + int64_t(flx)) % W + W) % W;
    const int64_t iy = ((int64_t(yi % uint32_t(R)) * r + int64_t(fly)) % W + W) % W;
    const int64_t ix1 = (ix + 1) % W, iy1 = (iy + 1) % W;
    const float* t00 = &tab.rgba[4 * (iy * W + ix)];
    const float* t10 = &tab.rgba[4 * (iy * W + ix1)];
    const float* t01 = &tab.rgba[4 * (iy1 * W + ix)];
    const float* t11 = &tab.rgba[4 * (iy1 * W + ix1)];
    RealT out[3];
    for (int c = 0; c < 3; ++c)
        out[c] = lerp(ty, lerp(tx, RealT(t00[c]), RealT(t10[c])), lerp(tx, RealT(t01[c]), RealT(t11[c])));
    return {out[0], out[1], out[2]};
}

/// raw_n from the table (n = 2, 3, 4); only lattice rows are offset by P, as in the factored form.
template <class RealT, class HashT, int N>
inline RealT modifiedRawTable(const ModifiedTable& tab, const AxisSplit* split)
{
    static_assert(N >= 2 && N <= 4, "tabulated evaluation is defined for 2D to 4D");
    RealT f[N], s[N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        s[a] = fadeQuintic(f[a]);
    }
    const uint32_t xi = split[0].i0, yi = split[1].i0;
    if constexpr (N == 2) {
        return sampleTable<RealT>(tab, xi, yi, f[0], f[1]).t;
    } else {
        auto lookup = [&](uint32_t zc) { return sampleTable<RealT>(tab, xi, yi + HashT::perm(zc), f[0], f[1]); };
        if constexpr (N == 3) {
            return detail::factoredRaw3<RealT>(lookup, split[2].i0, split[2].i1, f[2], s[2], nullptr);
        } else {
            return detail::factoredRaw4<RealT>(lookup, split[2].i0, split[2].i1, split[3].i0, split[3].i1,
                                               f[2], s[2], f[3], s[3], &HashT::perm);
        }
    }
}

template <class HashT>
ModifiedTable ModifiedTable::build(int res)
{
    static_assert(HashT::kPeriod != 0 && HashT::kRing < (uint64_t(1) << 16), "the table needs a periodic hash");
    ModifiedTable tab;
    tab.res = res;
    tab.period = static_cast<int>(HashT::kRing);
    tab.width = tab.period * res;
    const int W = tab.width, R = tab.period;
    tab.rgba.assign(size_t(W) * size_t(W) * 4, 0.0f);
    for (int j = 0; j < W; ++j) {
        const uint32_t y0 = uint32_t(j / res), y1 = uint32_t((j / res + 1) % R);
        const double fy = ((j % res) + 0.5) / res;
        for (int i = 0; i < W; ++i) {
            const uint32_t x0 = uint32_t(i / res), x1 = uint32_t((i / res + 1) % R);
            const double fx = ((i % res) + 0.5) / res;
            const Factor2<double> v =
                modifiedFactor2<double, HashT>(x0, x1, y0, y1, fx, fy, fadeQuintic(fx), fadeQuintic(fy));
            float* t = &tab.rgba[4 * (size_t(j) * W + i)];
            t[0] = float(v.t);
            t[1] = float(v.gz);
            t[2] = float(v.gw);
        }
    }
    return tab;
}

}  // namespace voxnoise::noise
