/// @file kernels_points.inc  Point kernels on per-axis arrays (the split done by the caller): the whole chain on lanes,
/// modes direct and rows (a part of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

// ---- Points: every lane has its own cell, so the whole chain runs on lanes.
/// (2/N) raw_N of mode rows from the corner hashes h[c]: modifiedRawRows() (modified.h) on lanes,
/// operation for operation.
template <int N>
inline VecF rowsFromHashes(const VecU* h, const LaneFrac<N>& fr)
{
    constexpr int kFace = 1 << (N - 1);
    VecF face[2][2];
#pragma GCC unroll 2
    for (int o = 0; o < 2; ++o) {
        VecU nh[kFace];
#pragma GCC unroll 8
        for (int t = 0; t < kFace; ++t) nh[t] = ~h[o | (t << 1)];
        rowsFace<N>(nh, fr.d, fr.s + 1, face[o][0], face[o][1]);
    }
    const VecF a0 = fr.d[0][0] * face[0][0] + face[0][1];
    const VecF a1 = fr.d[0][1] * face[1][0] + face[1][1];
    return splatF(2.0f / float(N)) * lerpV(fr.s[0], a0, a1);
}


/// The lanes' 2^N corner hashes from their cells k[a] = {i0, i1}.  chainHash: H = P(k0 + P(k1 +
/// P(k2 (+ P(k3))))), last axis innermost; part[c] holds the hash of the trailing axes for the
/// corner bits c of those axes, so that at the end part's index has bit a = the offset on axis a
/// (axis a's bit is shifted up once per later level): modifiedRawDirect()'s corner numbering.
template <class HashT, int N>
inline void cornerHashes(const VecU (&k)[N][2], VecU (&part)[1 << N])
{
    part[0] = HashT::perm(k[N - 1][0]);
    part[1] = HashT::perm(k[N - 1][1]);
    int count = 2;
    for (int a = N - 2; a >= 0; --a) {
        VecU next[1 << N];
        for (int c = 0; c < count; ++c) {
            next[2 * c] = HashT::perm(k[a][0] + part[c]);
            next[2 * c + 1] = HashT::perm(k[a][1] + part[c]);
        }
        count *= 2;
        for (int c = 0; c < count; ++c) part[c] = next[c];
    }
}

template <class HashT, int N, bool RowsT = false>
inline VecF pointsBlock(const AxisData* ax, size_t p0)
{
    LaneFrac<N> fr;
    VecU k[N][2];
    for (int a = 0; a < N; ++a) {
        k[a][0] = loadU(ax[a].i0 + p0);
        k[a][1] = loadU(ax[a].i1 + p0);
        fr.d[a][0] = loadF(ax[a].f + p0);
        fr.d[a][1] = loadF(ax[a].fm1 + p0);
        fr.s[a] = loadF(ax[a].s + p0);
    }
    VecU part[1 << N];
    cornerHashes<HashT, N>(k, part);
    if constexpr (RowsT) return rowsFromHashes<N>(part, fr);
    else return directFromHashes<N>(part, fr);
}

/// job.n points of mode direct, or of mode rows where RowsT.
template <class HashT, int N, bool RowsT>
void pointsDirect(const PointJob& job)
{
    size_t p = 0;
    for (; p + kLanes <= job.n; p += kLanes) storeF(job.out + p, pointsBlock<HashT, N, RowsT>(job.axis, p));
    if (p == job.n) return;
    // Tail: copy the remaining points into padded lanes (padding repeats the last point).
    uint32_t i0[4][kLanes], i1[4][kLanes];
    float f[4][kLanes], fm1[4][kLanes], s[4][kLanes];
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
    float tmp[kLanes];
    storeF(tmp, pointsBlock<HashT, N, RowsT>(ax, 0));
    std::memcpy(job.out + p, tmp, (job.n - p) * sizeof(float));
}
