/// @file kernels_gradients_fused.inc  Point kernels with the gradient straight from interleaved coordinates (a part of
/// batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

// ---- Points with the gradient straight from interleaved coordinates: the fused split above
// (fusedBlockFast's steps, the same cells and fractions) feeding pointsGradCore() (mode rows:
// pointsGradRowsCore()); blocks with a
// lane off the fast path take splitAxis() lane by lane (fusedBlockExact's way).

template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT>
inline bool gradFusedBlockFast(const PointsGradFusedJob& job, const double* p, VecF& value, VecF* grad)
{
    VecU k[N][2];
    VecF d[N][2], s[N];
    VecL8 ok = VecL8{} - 1;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        VecD8 q[2] = {axisOf8<N>(p, a), axisOf8<N>(p + 8 * N, a)};
        if constexpr (TransformT)
            for (VecD8& x : q) x = x * job.freq + job.off[a];
        VecD8 f[2];
        VecI8 c[2];
        ok &= splitFast8<RingT>(q[0], f[0], c[0]);
        ok &= splitFast8<RingT>(q[1], f[1], c[1]);
        const VecF ff = joinF(__builtin_convertvector(f[0], VecF8), __builtin_convertvector(f[1], VecF8));
        const VecU i0 = VecU(joinI(c[0], c[1]));
        k[a][0] = i0;
        if constexpr (RingT == (uint64_t(1) << 32)) k[a][1] = i0 + 1u;
        else k[a][1] = i0 + 1u == uint32_t(RingT) ? VecU{} : i0 + 1u;
        d[a][0] = ff;
        d[a][1] = ff - 1.0f;
        s[a] = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
    }
    bool all = true;
    for (int l = 0; l < 8; ++l) all = all && ok[l] != 0;
    if (!all) return false;
    if constexpr (RowsT) pointsGradRowsCore<HashT, N>(k, d, s, value, grad);
    else pointsGradCore<HashT, N>(k, d, s, value, grad);
    return true;
}

template <class HashT, int N, uint64_t RingT, bool RowsT>
__attribute__((noinline, flatten)) void gradFusedBlockExact(const PointsGradFusedJob& job, const double* p, VecF& value,
                                                            VecF* grad)
{
    alignas(64) uint32_t i0[N][kLanes], i1[N][kLanes];
    alignas(64) float f[N][kLanes], fm1[N][kLanes], s[N][kLanes];
    bool zero[kLanes] = {};
    for (int l = 0; l < kLanes; ++l)
        for (int a = 0; a < N; ++a) {
            double q = p[l * N + a];
            if (job.transform) q = q * job.freq + job.off[a];
            if (!(q - q == 0.0)) {  // not finite: the point evaluator's 0 and zero gradient
                zero[l] = true;
                q = 0.0;
            }
            const AxisSplit sp = splitAxis(q, 0, RingT);
            const float ff = static_cast<float>(sp.f);
            i0[a][l] = sp.i0;
            i1[a][l] = sp.i1;
            f[a][l] = ff;
            fm1[a][l] = ff - 1.0f;
            s[a][l] = fadeQuintic(ff);
        }
    AxisData ax[N];
    for (int a = 0; a < N; ++a) ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    pointsGradBlock<HashT, N, RowsT>(ax, 0, value, grad);
    for (int l = 0; l < kLanes; ++l)
        if (zero[l]) {
            value[l] = 0.0f;
            for (int a = 0; a < N; ++a) grad[a][l] = 0.0f;
        }
}

template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT>
void pointsGradFusedRun(const PointsGradFusedJob& job)
{
    size_t i = 0;
    VecF value, grad[N];
    for (; i + kLanes <= job.n; i += kLanes) {
        const double* p = job.pts + i * N;
        if (!gradFusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, p, value, grad))
            gradFusedBlockExact<HashT, N, RingT, RowsT>(job, p, value, grad);
        storeF(job.value + i, value);
        for (int a = 0; a < N; ++a) storeF(job.grad[a] + i, grad[a]);
    }
    if (i == job.n) return;
    double pad[kLanes * N];  // the remaining points padded with copies of the last one
    for (int l = 0; l < kLanes; ++l) {
        const size_t src = (i + size_t(l) < job.n) ? i + size_t(l) : job.n - 1;
        for (int a = 0; a < N; ++a) pad[l * N + a] = job.pts[src * N + size_t(a)];
    }
    if (!gradFusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, pad, value, grad))
        gradFusedBlockExact<HashT, N, RingT, RowsT>(job, pad, value, grad);
    float tmp[kLanes];
    const size_t rest = job.n - i;
    storeF(tmp, value);
    std::memcpy(job.value + i, tmp, rest * sizeof(float));
    for (int a = 0; a < N; ++a) {
        storeF(tmp, grad[a]);
        std::memcpy(job.grad[a] + i, tmp, rest * sizeof(float));
    }
}

template <class HashT, int N, uint64_t RingT>
void pointsGradFusedT(const PointsGradFusedJob& job)
{
    if (job.rows) {
        if (job.transform) pointsGradFusedRun<HashT, N, RingT, true, true>(job);
        else pointsGradFusedRun<HashT, N, RingT, false, true>(job);
        return;
    }
    if (job.transform) pointsGradFusedRun<HashT, N, RingT, true, false>(job);
    else pointsGradFusedRun<HashT, N, RingT, false, false>(job);
}

__attribute__((flatten)) void pointsGradFusedEntry(const PointsGradFusedJob& job)
{
    byHash(job.hash, [&](auto h) {
        using HashT = decltype(h);
        using LanesT = typename LanesOf<HashT>::type;
        if (job.dims == 3) pointsGradFusedT<LanesT, 3, HashT::kRing>(job);
        else pointsGradFusedT<LanesT, 4, HashT::kRing>(job);
    });
}
