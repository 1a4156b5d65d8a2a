/// @file derivative.h  Value and analytic gradient in one pass: modified noise (direct, factored, rows) by forward-mode blends.
///
/// Each kernel here returns raw_n exactly as its value-only twin in modified.h computes it (the
/// same float operations on the same operands, in the same order; the build forbids FMA
/// contraction), and writes d raw_n / d f_a, a = 0..n-1, which is d raw_n / d p_a because the
/// lattice split f_a = p_a - floor(p_a) has slope 1 inside a cell.  docs/NOISE-SPEC.md,
/// "Analytic derivatives", gives the formulas.
///  - Fade: s(t) = 6t^5 - 15t^4 + 10t^3, s'(t) = 30 t^2 (t - 1)^2 (fadeQuinticDeriv).
///  - Corner c contributes the linear function dot_c = sum_a +-(f_a - o_a), whose gradient is
///    the corner's sign vector (+-1 per axis, the hash bits).
///  - The blend is the product rule over the nested lerps: lerp(s, A, B) = A + s (B - A) has
///    d/df_b = lerp(s, dA_b, dB_b) for every axis b, plus s'(f_a) (B - A) on the lerped axis a.
#pragma once

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>
#include <voxnoise/noise/modified.h>

#include <cstdint>

namespace voxnoise::noise {

/// s'(t) = 30 t^2 (t - 1)^2, the derivative of fadeQuintic (lattice.h), zero at both lattice ends.
template <class RealT>
inline RealT fadeQuinticDeriv(RealT t)
{
    return RealT(30) * t * t * (t - RealT(1)) * (t - RealT(1));
}

/// A value and its K partial derivatives.
template <class RealT, int K>
struct Dual {
    RealT v;
    RealT d[K];
};

/// lerp(s, A, B) with its gradient, s = s(f_axis) with slope @a ds along @a axis only.  r.v is
/// lerp(s, A.v, B.v) bit for bit; the SIMD kernel (simd/batch_kernels.inc, lerpAxisV) repeats
/// these operations in this order, so that its gradients are the same bits too.
template <class RealT, int K>
inline Dual<RealT, K> lerpAxis(RealT s, RealT ds, int axis, const Dual<RealT, K>& A, const Dual<RealT, K>& B)
{
    Dual<RealT, K> r;
    const RealT diff = B.v - A.v;
    r.v = A.v + s * diff;
    for (int k = 0; k < K; ++k) r.d[k] = A.d[k] + s * (B.d[k] - A.d[k]);
    r.d[axis] = r.d[axis] + ds * diff;
    return r;
}

/// Blend 2^N corners (corner c's bit a = offset on axis a) in place, axis 0 innermost, as
/// detail::nestedLerp and modifiedRawDirectShared do; returns the blended value and gradient.
template <class RealT, int N, int K>
inline Dual<RealT, K> nestedLerpGrad(Dual<RealT, K>* v, const RealT* s, const RealT* ds)
{
    int width = 1 << N;
    for (int a = 0; a < N; ++a) {
        width >>= 1;
        for (int j = 0; j < width; ++j) v[j] = lerpAxis<RealT, K>(s[a], ds[a], a, v[2 * j], v[2 * j + 1]);
    }
    return v[0];
}

/// raw_n of modified noise and its gradient, direct from the 2^n corner gradients: the value is
/// modifiedRawDirectShared()'s (and so modifiedRawDirect()'s) bit for bit.
template <class RealT, class HashT, int N>
inline RealT modifiedRawDirectGrad(const AxisSplit* split, RealT* grad)
{
    RealT f[N], g[N], s[N], ds[N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        g[a] = f[a] - RealT(1);
        s[a] = fadeQuintic(f[a]);
        ds[a] = fadeQuinticDeriv(f[a]);
    }
    // The corner hashes as a tree, exactly as modifiedRawDirectShared() forms them.
    uint32_t h[1 << N];
    h[0] = detail::permChain<HashT>(split[N - 1].i0);
    h[1] = detail::permChain<HashT>(split[N - 1].i1);
    int count = 2;
    for (int a = N - 2; a >= 0; --a) {
        for (int c = count - 1; c >= 0; --c) {
            const uint32_t t = h[c];
            h[2 * c] = detail::permChain<HashT>(split[a].i0 + t);
            h[2 * c + 1] = detail::permChain<HashT>(split[a].i1 + t);
        }
        count *= 2;
    }
    Dual<RealT, N> v[1 << N];
    for (int c = 0; c < (1 << N); ++c) {
        RealT dot = detail::signedTerm(h[c], 0, (c & 1) ? g[0] : f[0]);
        for (int a = 1; a < N; ++a) dot = dot + detail::signedTerm(h[c], a, ((c >> a) & 1) ? g[a] : f[a]);
        v[c].v = dot;
        for (int a = 0; a < N; ++a) v[c].d[a] = detail::gradBit<RealT>(h[c], a);
    }
    const Dual<RealT, N> r = nestedLerpGrad<RealT, N, N>(v, s, ds);
    for (int a = 0; a < N; ++a) grad[a] = r.d[a];
    return r.v;
}

namespace detail {

/// Forward-mode arithmetic for the factored kernels: the value of every operation is the plain
/// operation on the values (so modified.h's templates, run on this type, give their own bits),
/// and the derivatives follow the sum and product rules.
template <class RealT, int K>
struct FwdReal {
    RealT v{};
    RealT d[K]{};
    FwdReal() = default;
    explicit FwdReal(RealT c) : v(c) {}  ///< a constant
    static FwdReal seed(RealT x, int axis, RealT slope)
    {
        FwdReal r(x);
        r.d[axis] = slope;
        return r;
    }
    friend FwdReal operator+(const FwdReal& a, const FwdReal& b)
    {
        FwdReal r(a.v + b.v);
        for (int k = 0; k < K; ++k) r.d[k] = a.d[k] + b.d[k];
        return r;
    }
    friend FwdReal operator-(const FwdReal& a, const FwdReal& b)
    {
        FwdReal r(a.v - b.v);
        for (int k = 0; k < K; ++k) r.d[k] = a.d[k] - b.d[k];
        return r;
    }
    friend FwdReal operator-(const FwdReal& a)
    {
        FwdReal r(-a.v);
        for (int k = 0; k < K; ++k) r.d[k] = -a.d[k];
        return r;
    }
    friend FwdReal operator*(const FwdReal& a, const FwdReal& b)
    {
        FwdReal r(a.v * b.v);
        for (int k = 0; k < K; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
        return r;
    }
};

}  // namespace detail

/// raw_n of the factored form (n = 3, 4) and its gradient: modifiedRawFactored() run on
/// forward-mode numbers, so the value is that function's bit for bit.
template <class RealT, class HashT, int N>
inline RealT modifiedRawFactoredGrad(const AxisSplit* split, RealT* grad)
{
    static_assert(N >= 2 && N <= 4, "factored evaluation is defined for 2D to 4D");
    using F = detail::FwdReal<RealT, N>;
    F f[N], s[N];
    for (int a = 0; a < N; ++a) {
        const RealT fa = static_cast<RealT>(split[a].f);
        f[a] = F::seed(fa, a, RealT(1));
        s[a] = F::seed(fadeQuintic(fa), a, fadeQuinticDeriv(fa));
    }
    const uint32_t x0 = split[0].i0, x1 = split[0].i1, y0 = split[1].i0, y1 = split[1].i1;
    F r;
    if constexpr (N == 2) {
        r = modifiedFactor2<F, HashT>(x0, x1, y0, y1, f[0], f[1], s[0], s[1]).t;
    } else {
        auto lookup = [&](uint32_t zc) {
            const uint32_t pz = HashT::perm(zc);
            return modifiedFactor2<F, HashT>(x0, x1, y0 + pz, y1 + pz, f[0], f[1], s[0], s[1]);
        };
        if constexpr (N == 3) {
            r = detail::factoredRaw3<F>(lookup, split[2].i0, split[2].i1, f[2], s[2], nullptr);
        } else {
            r = detail::factoredRaw4<F>(lookup, split[2].i0, split[2].i1, split[3].i0, split[3].i1, f[2], s[2], f[3],
                                        s[3], &HashT::perm);
        }
    }
    for (int a = 0; a < N; ++a) grad[a] = r.d[a];
    return r.v;
}

/// raw_n by x rows (n = 2..4) and its gradient: modifiedRawRows() run on forward-mode numbers, so
/// the value is that function's bit for bit.
template <class RealT, class HashT, int N>
inline RealT modifiedRawRowsGrad(const AxisSplit* split, RealT* grad)
{
    static_assert(N >= 2 && N <= 4, "evaluation by rows is defined for 2D to 4D");
    using F = detail::FwdReal<RealT, N>;
    F f[N], g[N], s[N];
    for (int a = 0; a < N; ++a) {
        const RealT fa = static_cast<RealT>(split[a].f);
        f[a] = F::seed(fa, a, RealT(1));
        g[a] = f[a] - F(RealT(1));
        s[a] = F::seed(fadeQuintic(fa), a, fadeQuinticDeriv(fa));
    }
    const F r = detail::modifiedRawRowsCore<F, HashT, N>(split, f, g, s);
    for (int a = 0; a < N; ++a) grad[a] = r.d[a];
    return r.v;
}

}  // namespace voxnoise::noise
