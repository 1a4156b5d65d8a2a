/// @file kernels_grid.inc  Grid kernels of the batch API: the yz plane set up once per chunk, x rows from the cached
/// corner hashes, modes direct and rows (a part of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

// ---- Grids: the yz plane (the lanes) is set up once per chunk with the partial chain
// t = P(y + P(z (+ P(w)))) per corner.  Each x row then needs only the last permutation, and
// consecutive rows in the same x cell (same corners x0, x1) share every corner hash: the
// hashes' sign masks and the signed y, z (, w) terms are cached per lane and reused, so such
// a row costs one xor and N - 1 adds per corner plus the lerps (PERFORMANCE-NOTES.md, "hash
// once per lattice cell").  The values are the same as recomputing: only integer results and
// exact sign flips are cached.

#if defined(__AVX512F__)
/// The rows i .. i + R - 1 of a grid chunk in the cached x cell (gridDirect): per corner c the
/// cached factor sigma_c = +-1 (cXm), signed y, z (, w) terms; dot = ((sigma dx + t_y) + t_z)
/// (+ t_w), the x term by FMA (exact product, one rounding: the add's bits), then the nested lerps.
template <int N, int R>
inline __attribute__((always_inline)) void cachedRows(const GridJob& job, size_t i, size_t plane, size_t m0, size_t len, size_t padded,
                                                      float sw, const uint32_t* cXm, const float* cTy, const float* cTz,
                                                      const float* cTw, const float* sSy, const float* sSz)
{
    const AxisData& X = job.axis[0];
    __m512 dx[R][2], sx[R];
    float* row[R];
    for (int r = 0; r < R; ++r) {
        dx[r][0] = _mm512_set1_ps(X.f[i + size_t(r)]);
        dx[r][1] = _mm512_set1_ps(X.fm1[i + size_t(r)]);
        sx[r] = _mm512_set1_ps(X.s[i + size_t(r)]);
        row[r] = job.out + (i + size_t(r)) * plane + m0;
    }
    const __m512 half = _mm512_set1_ps(2.0f / float(N)), swv = _mm512_set1_ps(sw);
    // a + b as fma(a, 1, b) (exact product: the add's one rounding) moves adds to the FMA ports;
    // the asm keeps the compiler from folding the 1 back into an add.
    __m512 one = _mm512_set1_ps(1.0f);
    __asm__("" : "+v"(one));
    (void)swv;
    auto lerp = [](__m512 s, __m512 a, __m512 b) { return _mm512_add_ps(a, _mm512_mul_ps(s, _mm512_sub_ps(b, a))); };
    for (size_t l = 0; l < padded; l += kLanes) {
        const __m512 sy = _mm512_loadu_ps(sSy + l), sz = _mm512_loadu_ps(sSz + l);
        __m512 xl[R][1 << (N - 1)];
#pragma GCC unroll 8
        for (int p = 0; p < (1 << (N - 1)); ++p) {
            const size_t o0 = size_t(2 * p) * kArrayStride + l, o1 = o0 + kArrayStride;
            const __m512 g0 = _mm512_loadu_ps(reinterpret_cast<const float*>(cXm + o0));
            const __m512 g1 = _mm512_loadu_ps(reinterpret_cast<const float*>(cXm + o1));
            const __m512 y0 = _mm512_loadu_ps(cTy + o0), y1 = _mm512_loadu_ps(cTy + o1);
            const __m512 z0 = _mm512_loadu_ps(cTz + o0), z1 = _mm512_loadu_ps(cTz + o1);
            __m512 w0 = z0, w1 = z1;
            if constexpr (N == 4) {
                w0 = _mm512_loadu_ps(cTw + o0);
                w1 = _mm512_loadu_ps(cTw + o1);
            }
#pragma GCC unroll 2
            for (int r = 0; r < R; ++r) {
                __m512 d0 = _mm512_fmadd_ps(_mm512_fmadd_ps(g0, dx[r][0], y0), one, z0);
                __m512 d1 = _mm512_fmadd_ps(_mm512_fmadd_ps(g1, dx[r][1], y1), one, z1);
                if constexpr (N == 4) {
                    d0 = _mm512_add_ps(d0, w0);
                    d1 = _mm512_add_ps(d1, w1);
                }
                xl[r][p] = lerp(sx[r], d0, d1);
            }
        }
#pragma GCC unroll 2
        for (int r = 0; r < R; ++r) {
            __m512 yl[1 << (N - 2)];
#pragma GCC unroll 4
            for (int q = 0; q < (1 << (N - 2)); ++q) yl[q] = lerp(sy, xl[r][2 * q], xl[r][2 * q + 1]);
            __m512 val;
            if constexpr (N == 4) val = lerp(swv, lerp(sz, yl[0], yl[1]), lerp(sz, yl[2], yl[3]));
            else val = lerp(sz, yl[0], yl[1]);
            val = _mm512_mul_ps(half, val);
            if (l + kLanes <= len) {
                _mm512_storeu_ps(row[r] + l, val);
            } else {
                _mm512_mask_storeu_ps(row[r] + l, __mmask16((1u << (len - l)) - 1u), val);
            }
        }
    }
}
#endif

/// The scratch arrays of a grid chunk (gridDirect, gridRows), kArrayStride words apart.
struct GridScratch {
    float *sFy, *sFy1, *sSy, *sFz, *sFz1, *sSz;
    uint32_t *sY0, *sY1, *sZ0, *sZ1;
    uint32_t* sT;   ///< kTerms arrays of the partial chain hash, term index = (c >> 1)
    uint32_t* cXm;  ///< gridDirect: per corner the sign of the x term; gridRows: G_0, R_0, G_1, R_1
    float *cTy, *cTz, *cTw;
    explicit GridScratch(uint32_t* scratch, int corners)
    {
        sFy = reinterpret_cast<float*>(scratch);
        sFy1 = sFy + kArrayStride;
        sSy = sFy1 + kArrayStride;
        sFz = sSy + kArrayStride;
        sFz1 = sFz + kArrayStride;
        sSz = sFz1 + kArrayStride;
        sY0 = scratch + 6 * kArrayStride;
        sY1 = sY0 + kArrayStride;
        sZ0 = sY1 + kArrayStride;
        sZ1 = sZ0 + kArrayStride;
        sT = sZ1 + kArrayStride;
        cXm = sT + 8 * kArrayStride;
        cTy = reinterpret_cast<float*>(cXm + size_t(corners) * kArrayStride);  // signed y term
        cTz = cTy + size_t(corners) * kArrayStride;                              // signed z term
        cTw = cTz + size_t(corners) * kArrayStride;                              // signed w term (4D)
    }
};

/// The time slice of a 4D grid: P of its two lattice rows, f, f - 1 and the fade.
struct GridTime {
    uint32_t pw[2] = {0, 0};
    float fw[2] = {0, 0};
    float sw = 0;
};

template <class HashT, int N>
inline GridTime gridTime(const GridJob& job)
{
    GridTime t;
    if constexpr (N == 4) {
        t.pw[0] = HashT::perm(job.axis[3].i0[0]);
        t.pw[1] = HashT::perm(job.axis[3].i1[0]);
        t.fw[0] = job.axis[3].f[0];
        t.fw[1] = job.axis[3].fm1[0];
        t.sw = job.axis[3].s[0];
    }
    return t;
}

/// Lanes m0 .. m0 + len of the yz plane into the scratch (padded to whole vectors with valid
/// lattice data, never stored), and per lane and yz(w) corner the partial chain P(y + P(z (+ P(w)))).
template <class HashT, int N>
inline void gridPlane(const GridJob& job, const GridScratch& g, const GridTime& tm, size_t m0, size_t len, size_t padded)
{
    constexpr int kTerms = 1 << (N - 1);
    const AxisData& Y = job.axis[1];
    const AxisData& Z = job.axis[2];
    const size_t nz = size_t(job.n[2]);
    // Lane l is plane index m0 + l = j nz + k: copy the z data in runs, the y data per run.
    size_t l = 0, j = m0 / nz, k = m0 % nz;
    if (nz == 8 && k == 0) {
        // A leaf's z rows (the fill's boxes): whole runs of 8, copied as 8-lane vectors.  (The loop
        // below with its run given as the constant 8 was measured 3-5% slower on fillbox octaves
        // 0-2, so this copy of its body stays.)
        for (; l + 8 <= len; l += 8, ++j) {
            std::memcpy(g.sFz + l, Z.f, 8 * sizeof(float));
            std::memcpy(g.sFz1 + l, Z.fm1, 8 * sizeof(float));
            std::memcpy(g.sSz + l, Z.s, 8 * sizeof(float));
            std::memcpy(g.sZ0 + l, Z.i0, 8 * sizeof(uint32_t));
            std::memcpy(g.sZ1 + l, Z.i1, 8 * sizeof(uint32_t));
            const float fy = Y.f[j], fy1 = Y.fm1[j], sy = Y.s[j];
            const uint32_t y0 = Y.i0[j], y1 = Y.i1[j];
            for (size_t r = 0; r < 8; ++r) {
                g.sFy[l + r] = fy;
                g.sFy1[l + r] = fy1;
                g.sSy[l + r] = sy;
                g.sY0[l + r] = y0;
                g.sY1[l + r] = y1;
            }
        }
    }
    while (l < len) {
        const size_t run = (nz - k < len - l) ? nz - k : len - l;
        const float fy = Y.f[j], fy1 = Y.fm1[j], sy = Y.s[j];
        const uint32_t y0 = Y.i0[j], y1 = Y.i1[j];
        for (size_t r = 0; r < run; ++r) {  // short runs: plain loops, not library calls
            g.sFz[l + r] = Z.f[k + r];
            g.sFz1[l + r] = Z.fm1[k + r];
            g.sSz[l + r] = Z.s[k + r];
            g.sZ0[l + r] = Z.i0[k + r];
            g.sZ1[l + r] = Z.i1[k + r];
            g.sFy[l + r] = fy;
            g.sFy1[l + r] = fy1;
            g.sSy[l + r] = sy;
            g.sY0[l + r] = y0;
            g.sY1[l + r] = y1;
        }
        l += run;
        k = 0;
        ++j;
    }
    for (; l < padded; ++l) {
        g.sFy[l] = g.sFy1[l] = g.sSy[l] = g.sFz[l] = g.sFz1[l] = g.sSz[l] = 0.0f;
        g.sY0[l] = g.sY1[l] = g.sZ0[l] = g.sZ1[l] = 0;
    }
    for (size_t v = 0; v < padded; v += kLanes) {
        const VecU y[2] = {loadU(g.sY0 + v), loadU(g.sY1 + v)};
        const VecU z[2] = {loadU(g.sZ0 + v), loadU(g.sZ1 + v)};
        if constexpr (N == 3) {
            const VecU pz[2] = {HashT::perm(z[0]), HashT::perm(z[1])};
            for (int t = 0; t < kTerms; ++t)  // t bit 0: y offset, bit 1: z offset
                storeU(g.sT + size_t(t) * kArrayStride + v, HashT::perm(y[t & 1] + pz[t >> 1]));
        } else {
            VecU pzw[4];
            for (int q = 0; q < 4; ++q) pzw[q] = HashT::perm(z[q & 1] + tm.pw[q >> 1]);
            for (int t = 0; t < kTerms; ++t)  // t bits: y, z, w offsets
                storeU(g.sT + size_t(t) * kArrayStride + v, HashT::perm(y[t & 1] + pzw[t >> 1]));
        }
    }
}

/// One x row of a chunk's values into the grid's output, the last vector cut to len lanes.
inline void storeRowVec(float* row, size_t l, size_t len, VecF val)
{
    if (l + kLanes <= len) {
        storeF(row + l, val);
    } else {
        float tmp[kLanes];
        storeF(tmp, val);
        std::memcpy(row + l, tmp, (len - l) * sizeof(float));
    }
}

template <class HashT, int N>
void gridDirect(const GridJob& job)
{
    constexpr int kCorners = 1 << N;
    const AxisData& X = job.axis[0];
    const size_t nx = size_t(job.n[0]), ny = size_t(job.n[1]), nz = size_t(job.n[2]);
    const size_t plane = ny * nz;
    const GridScratch gs(job.scratch, kCorners);
    float* const sFy = gs.sFy;
    float* const sFy1 = gs.sFy1;
    float* const sSy = gs.sSy;
    float* const sFz = gs.sFz;
    float* const sFz1 = gs.sFz1;
    float* const sSz = gs.sSz;
    uint32_t* const sT = gs.sT;
    uint32_t* const cXm = gs.cXm;
    float* const cTy = gs.cTy;
    float* const cTz = gs.cTz;
    float* const cTw = gs.cTw;
    const GridTime tm = gridTime<HashT, N>(job);
    const float* const fw = tm.fw;
    const float sw = tm.sw;

    // 4D caches 64 arrays per lane: half the chunk keeps them in a 48 KiB L1.
    constexpr size_t kChunk = N == 4 ? kChunkLanes / 2 : kChunkLanes;
    for (size_t m0 = 0; m0 < plane; m0 += kChunk) {
        const size_t len = (plane - m0 < kChunk) ? plane - m0 : kChunk;
        const size_t padded = (len + kLanes - 1) / kLanes * kLanes;
        gridPlane<HashT, N>(job, gs, tm, m0, len, padded);
        bool cached = false;
        uint32_t cx0 = 0, cx1 = 0;
        for (size_t i = 0; i < nx; ++i) {
            const uint32_t x[2] = {X.i0[i], X.i1[i]};
            const bool hit = cached && x[0] == cx0 && x[1] == cx1;
            const bool reused = i + 1 < nx && X.i0[i + 1] == x[0] && X.i1[i + 1] == x[1];
            if (!hit && !reused) {
                // A row alone in its x cell: hash and sum directly, nothing worth caching.
                const VecF dx[2] = {splatF(X.f[i]), splatF(X.fm1[i])};
                const VecF dw[2] = {splatF(fw[0]), splatF(fw[1])};
                VecF s[N];
                s[0] = splatF(X.s[i]);
                if constexpr (N == 4) s[3] = splatF(sw);
                float* const row = job.out + i * plane + m0;
                for (size_t l = 0; l < padded; l += kLanes) {
                    const VecF dy[2] = {loadF(sFy + l), loadF(sFy1 + l)};
                    const VecF dz[2] = {loadF(sFz + l), loadF(sFz1 + l)};
                    s[1] = loadF(sSy + l);
                    s[2] = loadF(sSz + l);
                    VecF v[kCorners];
#pragma GCC unroll 16
                    for (int c = 0; c < kCorners; ++c) {
                        const VecU nh = lastNot<HashT>(loadU(sT + size_t(c >> 1) * kArrayStride + l), x[c & 1]);
                        VecF dot = signedTerm<0>(nh, dx[c & 1]) + signedTerm<1>(nh, dy[(c >> 1) & 1]);
                        dot = dot + signedTerm<2>(nh, dz[(c >> 2) & 1]);
                        if constexpr (N == 4) dot = dot + signedTerm<3>(nh, dw[(c >> 3) & 1]);
                        v[c] = dot;
                    }
                    const VecF val = splatF(2.0f / float(N)) * nestedLerp<N>(v, s);
                    storeRowVec(row, l, len, val);
                }
                continue;
            }
            if (!hit) {
                // A new x cell: the last permutation, then the per-corner sign masks and terms.
                const VecF dw[2] = {splatF(fw[0]), splatF(fw[1])};
                for (size_t l = 0; l < padded; l += kLanes) {
                    const VecF dy[2] = {loadF(sFy + l), loadF(sFy1 + l)};
                    const VecF dz[2] = {loadF(sFz + l), loadF(sFz1 + l)};
#pragma GCC unroll 16
                    for (int c = 0; c < kCorners; ++c) {
                        const VecU nh = lastNot<HashT>(loadU(sT + size_t(c >> 1) * kArrayStride + l), x[c & 1]);
                        const size_t o = size_t(c) * kArrayStride + l;
#if defined(__AVX512F__)
                        storeU(cXm + o, (nh << 31) ^ 0x3f800000u);  // +-1.0f: the x term's sign as a factor
#else
                        storeU(cXm + o, nh << 31);
#endif
                        storeF(cTy + o, signedTerm<1>(nh, dy[(c >> 1) & 1]));
                        storeF(cTz + o, signedTerm<2>(nh, dz[(c >> 2) & 1]));
                        if constexpr (N == 4) storeF(cTw + o, signedTerm<3>(nh, dw[(c >> 3) & 1]));
                    }
                }
                cached = true;
                cx0 = x[0];
                cx1 = x[1];
            }
#if defined(__AVX512F__)
            // Two rows of the cell at once where the next row shares it: each corner's cached
            // terms are loaded once for both.  The x term enters by an FMA, sigma dx + t_y with
            // sigma = +-1: the product is exact, so it is the one rounding of the add (the same
            // bits), and it runs on the FMA ports, beside the adds.
            const bool pair = i + 1 < nx && X.i0[i + 1] == x[0] && X.i1[i + 1] == x[1];
            if (pair) {
                cachedRows<N, 2>(job, i, plane, m0, len, padded, sw, cXm, cTy, cTz, cTw, sSy, sSz);
                ++i;
            } else {
                cachedRows<N, 1>(job, i, plane, m0, len, padded, sw, cXm, cTy, cTz, cTw, sSy, sSz);
            }
#else
            const VecF dx[2] = {splatF(X.f[i]), splatF(X.fm1[i])};
            VecF s[N];
            s[0] = splatF(X.s[i]);
            if constexpr (N == 4) s[3] = splatF(sw);
            float* const row = job.out + i * plane + m0;
            for (size_t l = 0; l < padded; l += kLanes) {
                s[1] = loadF(sSy + l);
                s[2] = loadF(sSz + l);
                VecF v[kCorners];
#pragma GCC unroll 16
                for (int c = 0; c < kCorners; ++c) {
                    const size_t o = size_t(c) * kArrayStride + l;
                    // dot = ((t_x + t_y) + t_z) (+ t_w), as modifiedRawDirect() sums it
                    VecF dot = VecF(VecU(dx[c & 1]) ^ loadU(cXm + o)) + loadF(cTy + o);
                    dot = dot + loadF(cTz + o);
                    if constexpr (N == 4) dot = dot + loadF(cTw + o);
                    v[c] = dot;
                }
                const VecF val = splatF(2.0f / float(N)) * nestedLerp<N>(v, s);
                storeRowVec(row, l, len, val);
            }
#endif
        }
    }
}

/// One x face of mode rows (modifiedRawRowsCore): from the face's corner hashes nh[t] = ~h of
/// corner c = o + 2 t, G = the nested lerp of the x gradient signs and R = that of the signed
/// y, z (, w) terms summed, over axes 1 .. N - 1 (axis 1 innermost).  d[a] = {f_a, f_a - 1} and
/// s[a - 1] = the fade of axis a, for a >= 1.
template <int N>
inline void rowsFace(const VecU* nh, const VecF (*d)[2], const VecF* s, VecF& G, VecF& R)
{
    constexpr int kFace = 1 << (N - 1);
    const VecF one = splatF(1.0f);
    VecF gx[kFace], r[kFace];
#pragma GCC unroll 8
    for (int t = 0; t < kFace; ++t) {
        gx[t] = signedTerm<0>(nh[t], one);
        VecF v = signedTerm<1>(nh[t], d[1][t & 1]);
        if constexpr (N >= 3) v = v + signedTerm<2>(nh[t], d[2][(t >> 1) & 1]);
        if constexpr (N == 4) v = v + signedTerm<3>(nh[t], d[3][(t >> 2) & 1]);
        r[t] = v;
    }
    G = nestedLerp<N - 1>(gx, s);
    R = nestedLerp<N - 1>(r, s);
}

/// Mode `rows` on a grid (modified.h's modifiedRawRows, operation for operation): per x lattice
/// cell and lane the face values G_0, R_0, G_1, R_1 (the corner hashes' last permutation, the
/// signed y, z (, w) terms summed and blended by nested lerps over y, z (, w)); then each x row
/// of the cell is lerp(s_x, f_x G_0 + R_0, (f_x - 1) G_1 + R_1) times 2/N: five products and adds
/// per voxel instead of the direct order's 16 dots and 15 lerps.
template <class HashT, int N>
void gridRows(const GridJob& job)
{
    constexpr int kTerms = 1 << (N - 1);
    const AxisData& X = job.axis[0];
    const size_t nx = size_t(job.n[0]), ny = size_t(job.n[1]), nz = size_t(job.n[2]);
    const size_t plane = ny * nz;
    const GridScratch gs(job.scratch, 1 << N);
    const GridTime tm = gridTime<HashT, N>(job);
    // Per lane the face values G_o, R_o of the cached x cell (fG[o], fR[o]).  A face depends only on
    // its lattice x (its corners' hashes) and the lane's y, z (, w) data, not on the offset o, so
    // the next cell's face 0 is this cell's face 1: the same operations on the same inputs, the
    // same bits.  Where a new cell starts at the last one's x1, the arrays swap and only face 1 is
    // computed.
    float* fG[2] = {reinterpret_cast<float*>(gs.cXm), reinterpret_cast<float*>(gs.cXm) + 2 * kArrayStride};
    float* fR[2] = {fG[0] + kArrayStride, fG[1] + kArrayStride};
    const VecF half = splatF(2.0f / float(N));
    for (size_t m0 = 0; m0 < plane; m0 += kChunkLanes) {
        const size_t len = (plane - m0 < kChunkLanes) ? plane - m0 : kChunkLanes;
        const size_t padded = (len + kLanes - 1) / kLanes * kLanes;
        gridPlane<HashT, N>(job, gs, tm, m0, len, padded);
        bool cached = false;
        uint32_t cx0 = 0, cx1 = 0;
        for (size_t i = 0; i < nx; ++i) {
            const uint32_t x[2] = {X.i0[i], X.i1[i]};
            if (!cached || x[0] != cx0 || x[1] != cx1) {
                const bool shifted = cached && x[0] == cx1;
                if (shifted) {
                    std::swap(fG[0], fG[1]);
                    std::swap(fR[0], fR[1]);
                }
                const int oFirst = shifted ? 1 : 0;
                for (size_t l = 0; l < padded; l += kLanes) {
                    // d[a] for axes 1 .. N - 1 (d[0] unused: x is per row), the fades of y, z (, w).
                    const VecF d[4][2] = {{},
                                          {loadF(gs.sFy + l), loadF(gs.sFy1 + l)},
                                          {loadF(gs.sFz + l), loadF(gs.sFz1 + l)},
                                          {splatF(tm.fw[0]), splatF(tm.fw[1])}};
                    const VecF s[3] = {loadF(gs.sSy + l), loadF(gs.sSz + l), splatF(tm.sw)};
                    for (int o = oFirst; o < 2; ++o) {
                        VecU nh[kTerms];
#pragma GCC unroll 8
                        for (int t = 0; t < kTerms; ++t)  // corner c = o + 2 t
                            nh[t] = lastNot<HashT>(loadU(gs.sT + size_t(t) * kArrayStride + l), x[o]);
                        VecF G, R;
                        rowsFace<N>(nh, d, s, G, R);
                        storeF(fG[o] + l, G);
                        storeF(fR[o] + l, R);
                    }
                }
                cached = true;
                cx0 = x[0];
                cx1 = x[1];
            }
            const VecF fx = splatF(X.f[i]), fx1 = splatF(X.fm1[i]), sx = splatF(X.s[i]);
            float* const row = job.out + i * plane + m0;
            const float *g0 = fG[0], *r0 = fR[0], *g1 = fG[1], *r1 = fR[1];
            for (size_t l = 0; l < padded; l += kLanes) {
                const VecF a0 = fx * loadF(g0 + l) + loadF(r0 + l);
                const VecF a1 = fx1 * loadF(g1 + l) + loadF(r1 + l);
                storeRowVec(row, l, len, half * lerpV(sx, a0, a1));
            }
        }
    }
}
