/// @file kernels_gradients.inc  Point kernels with the gradient on per-axis arrays: values and sign vectors through the
/// nested lerps, modes direct and rows (a part of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

// ---- Points with the gradient: modifiedRawDirectGrad() (derivative.h) on lanes.  Each corner
// carries its value and its sign vector (+-1 per axis, an exact sign flip of 1.0f), and the
// nested lerps carry the gradient by the product rule, lerpAxisV repeating derivative.h's
// lerpAxis() operation for operation.

template <int N>
struct DualV {
    VecF v;
    VecF d[N];
};

template <int N>
inline DualV<N> lerpAxisV(VecF s, VecF ds, int axis, const DualV<N>& A, const DualV<N>& B)
{
    DualV<N> r;
    const VecF diff = B.v - A.v;
    r.v = A.v + s * diff;
#pragma GCC unroll 4
    for (int k = 0; k < N; ++k) r.d[k] = A.d[k] + s * (B.d[k] - A.d[k]);
    r.d[axis] = r.d[axis] + ds * diff;
    return r;
}

/// Value and gradient from the lanes' cells k and fractions d[a] = {f, f - 1}, fades s.
template <class HashT, int N>
inline void pointsGradCore(const VecU (&k)[N][2], const VecF (&d)[N][2], const VecF* s, VecF& value, VecF* grad)
{
    VecF ds[N];
    for (int a = 0; a < N; ++a) ds[a] = splatF(30.0f) * d[a][0] * d[a][0] * d[a][1] * d[a][1];  // fadeQuinticDeriv
    VecU part[1 << N];  // the chain hash per corner
    cornerHashes<HashT, N>(k, part);
    const VecU one = VecU(splatF(1.0f));
    DualV<N> v[1 << N];
#pragma GCC unroll 16
    for (int c = 0; c < (1 << N); ++c) {
        const VecU nh = ~part[c];
        VecF dot = signedTerm<0>(nh, d[0][c & 1]);
        dot = dot + signedTerm<1>(nh, d[1][(c >> 1) & 1]);
        dot = dot + signedTerm<2>(nh, d[2][(c >> 2) & 1]);
        if constexpr (N == 4) dot = dot + signedTerm<3>(nh, d[3][(c >> 3) & 1]);
        v[c].v = dot;
        v[c].d[0] = VecF(one ^ (nh << 31));  // gradBit: +1, or -1 where the bit is clear
        v[c].d[1] = VecF(one ^ ((nh << 30) & 0x80000000u));
        v[c].d[2] = VecF(one ^ ((nh << 29) & 0x80000000u));
        if constexpr (N == 4) v[c].d[3] = VecF(one ^ ((nh << 28) & 0x80000000u));
    }
    int width = 1 << N;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        width >>= 1;
#pragma GCC unroll 8
        for (int j = 0; j < width; ++j) v[j] = lerpAxisV<N>(s[a], ds[a], a, v[2 * j], v[2 * j + 1]);
    }
    const VecF scale = splatF(2.0f / float(N));
    value = scale * v[0].v;
    for (int a = 0; a < N; ++a) grad[a] = scale * v[0].d[a];
}

/// derivative.h's detail::FwdReal on lanes: every operation's value is the plain one and the
/// derivatives follow its sum and product rules in its order, zeros and their signs included, so
/// that modifiedRawRowsGrad()'s operations give its bits (pointsGradRowsCore).
template <int N>
struct FwdV {
    VecF v;
    VecF d[N];
};

template <int N>
inline FwdV<N> fwdConst(VecF c)
{
    FwdV<N> r;
    r.v = c;
    for (int k = 0; k < N; ++k) r.d[k] = splatF(0.0f);
    return r;
}

template <int N>
inline FwdV<N> fwdAdd(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v + b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] + b.d[k];
    return r;
}

template <int N>
inline FwdV<N> fwdSub(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v - b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] - b.d[k];
    return r;
}

template <int N>
inline FwdV<N> fwdMul(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v * b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    return r;
}

/// signedTerm on a forward number: where the bit is clear, value and derivatives flip sign.
template <int N>
inline FwdV<N> fwdFlip(const FwdV<N>& a, VecU signMask)
{
    FwdV<N> r;
    r.v = VecF(VecU(a.v) ^ signMask);
    for (int k = 0; k < N; ++k) r.d[k] = VecF(VecU(a.d[k]) ^ signMask);
    return r;
}

/// lerp(t, a, b) = a + t (b - a) on forward numbers (lattice.h's lerp, run on FwdReal).
template <int N>
inline FwdV<N> fwdLerp(const FwdV<N>& t, const FwdV<N>& a, const FwdV<N>& b)
{
    return fwdAdd<N>(a, fwdMul<N>(t, fwdSub<N>(b, a)));
}

/// Mode rows' value and gradient from the lanes' cells and fractions: modifiedRawRowsGrad()
/// (derivative.h, detail::modifiedRawRowsCore on FwdReal) operation for operation.
template <class HashT, int N>
inline void pointsGradRowsCore(const VecU (&k)[N][2], const VecF (&d)[N][2], const VecF* s, VecF& value, VecF* grad)
{
    FwdV<N> f[N], g[N], sf[N];
    for (int a = 0; a < N; ++a) {
        f[a] = fwdConst<N>(d[a][0]);
        f[a].d[a] = splatF(1.0f);
        g[a] = fwdSub<N>(f[a], fwdConst<N>(splatF(1.0f)));
        sf[a] = fwdConst<N>(s[a]);
        sf[a].d[a] = splatF(30.0f) * d[a][0] * d[a][0] * d[a][1] * d[a][1];  // fadeQuinticDeriv
    }
    VecU part[1 << N];  // the chain hash per corner
    cornerHashes<HashT, N>(k, part);
    constexpr int kFace = 1 << (N - 1);
    FwdV<N> face[2][2];
    for (int o = 0; o < 2; ++o) {
        FwdV<N> gx[kFace], r[kFace];
        for (int t = 0; t < kFace; ++t) {
            const int c = o | (t << 1);
            const VecU nh = ~part[c];
            gx[t] = fwdConst<N>(VecF(VecU(splatF(1.0f)) ^ (nh << 31)));  // gradBit: F(+-1)
            FwdV<N> dd = fwdFlip<N>(((c >> 1) & 1) ? g[1] : f[1], (nh << 30) & 0x80000000u);
            for (int a = 2; a < N; ++a)
                dd = fwdAdd<N>(dd, fwdFlip<N>(((c >> a) & 1) ? g[a] : f[a], (nh << (31 - a)) & 0x80000000u));
            r[t] = dd;
        }
        int width = kFace;
        for (int a = 1; a < N; ++a) {  // nestedLerp over axes 1 .. N - 1, axis 1 innermost
            width >>= 1;
            for (int j = 0; j < width; ++j) {
                gx[j] = fwdLerp<N>(sf[a], gx[2 * j], gx[2 * j + 1]);
                r[j] = fwdLerp<N>(sf[a], r[2 * j], r[2 * j + 1]);
            }
        }
        face[o][0] = gx[0];
        face[o][1] = r[0];
    }
    const FwdV<N> a0 = fwdAdd<N>(fwdMul<N>(f[0], face[0][0]), face[0][1]);
    const FwdV<N> a1 = fwdAdd<N>(fwdMul<N>(g[0], face[1][0]), face[1][1]);
    const FwdV<N> raw = fwdLerp<N>(sf[0], a0, a1);
    const VecF scale = splatF(2.0f / float(N));
    value = scale * raw.v;
    for (int a = 0; a < N; ++a) grad[a] = scale * raw.d[a];
}

/// Value and gradient of the 16 points at index p0 of the axis arrays.
template <class HashT, int N, bool RowsT>
inline void pointsGradBlock(const AxisData* ax, size_t p0, VecF& value, VecF* grad)
{
    VecU k[N][2];
    VecF d[N][2], s[N];
    for (int a = 0; a < N; ++a) {
        k[a][0] = loadU(ax[a].i0 + p0);
        k[a][1] = loadU(ax[a].i1 + p0);
        d[a][0] = loadF(ax[a].f + p0);
        d[a][1] = loadF(ax[a].fm1 + p0);
        s[a] = loadF(ax[a].s + p0);
    }
    if constexpr (RowsT) pointsGradRowsCore<HashT, N>(k, d, s, value, grad);
    else pointsGradCore<HashT, N>(k, d, s, value, grad);
}

/// Values and gradients of job.n points (mode direct, or rows where RowsT).
template <class HashT, int N, bool RowsT>
void pointsGradRun(const PointGradJob& job)
{
    size_t p = 0;
    VecF value, grad[N];
    for (; p + kLanes <= job.n; p += kLanes) {
        pointsGradBlock<HashT, N, RowsT>(job.axis, p, value, grad);
        storeF(job.value + p, value);
        for (int a = 0; a < N; ++a) storeF(job.grad[a] + p, grad[a]);
    }
    if (p == job.n) return;
    // Tail: the remaining points copied into padded lanes (padding repeats the last point).
    alignas(64) uint32_t i0[4][kLanes], i1[4][kLanes];
    alignas(64) float f[4][kLanes], fm1[4][kLanes], s[4][kLanes];
    AxisData ax[4];
    for (int a = 0; a < N; ++a) {
        for (int l = 0; l < kLanes; ++l) {
            const size_t q = (p + size_t(l) < job.n) ? p + size_t(l) : job.n - 1;
            i0[a][l] = job.axis[a].i0[q];
            i1[a][l] = job.axis[a].i1[q];
            f[a][l] = job.axis[a].f[q];
            fm1[a][l] = job.axis[a].fm1[q];
            s[a][l] = job.axis[a].s[q];
        }
        ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    }
    pointsGradBlock<HashT, N, RowsT>(ax, 0, value, grad);
    float tmp[kLanes];
    const size_t rest = job.n - p;
    storeF(tmp, value);
    std::memcpy(job.value + p, tmp, rest * sizeof(float));
    for (int a = 0; a < N; ++a) {
        storeF(tmp, grad[a]);
        std::memcpy(job.grad[a] + p, tmp, rest * sizeof(float));
    }
}
