/// @file kernels_fractal.inc  Fractal sums of one octave's values, in double, in fractal.cpp's order of operations (a part
/// of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

// ---- Fractal sums, in double, in fractal.cpp's order of operations.

typedef uint64_t VecU64 __attribute__((vector_size(64)));
/// std::fabs: clear the sign bit (so -0 gives +0, as fabs does).
inline VecD8 absD(VecD8 x) { return VecD8(VecU64(x) & 0x7fffffffffffffffull); }

/// One octave's term added in fractal.cpp's order; the sum starts at 0.0 as there (0 + -0 = +0).
template <int KindT, bool InitT, bool OutT>
void accumulateT(const AccumJob& job)
{
    size_t i = 0;
    const VecD8 w = {job.weight, job.weight, job.weight, job.weight, job.weight, job.weight, job.weight, job.weight};
    for (; i + 8 <= job.n; i += 8) {
        VecF8 vf;
        std::memcpy(&vf, job.v + i, sizeof vf);
        const VecD8 v = __builtin_convertvector(vf, VecD8);
        VecD8 sum = VecD8{};
        if constexpr (!InitT) std::memcpy(&sum, job.sum + i, sizeof sum);
        if constexpr (KindT == 0) {
            sum = sum + w * v;
        } else if constexpr (KindT == 1) {
            sum = sum + w * absD(v);
        } else {
            VecD8 weight = VecD8{} + 1.0;
            if (!job.first) {
                VecD8 prev;
                std::memcpy(&prev, job.prev + i, sizeof prev);
                weight = prev * job.ridgeGain;
                weight = weight < 0.0 ? VecD8{} : weight;  // std::clamp(x, 0, 1)
                weight = weight > 1.0 ? VecD8{} + 1.0 : weight;
            }
            VecD8 signal = job.ridgeOffset - absD(v);
            signal = signal * signal;
            std::memcpy(job.prev + i, &signal, sizeof signal);
            sum = sum + ((w * signal) * weight) * job.ridgeNorm;
        }
        if constexpr (OutT) {
            const VecF8 f = __builtin_convertvector(sum, VecF8);
            std::memcpy(job.out + i, &f, sizeof f);
        } else {
            std::memcpy(job.sum + i, &sum, sizeof sum);
        }
    }
    for (; i < job.n; ++i) {
        const double v = double(job.v[i]);
        double sum = InitT ? 0.0 : job.sum[i];
        if constexpr (KindT == 0) {
            sum += job.weight * v;
        } else if constexpr (KindT == 1) {
            sum += job.weight * __builtin_fabs(v);
        } else {
            double weight = 1.0;
            if (!job.first) {
                weight = job.prev[i] * job.ridgeGain;
                weight = weight < 0.0 ? 0.0 : (weight > 1.0 ? 1.0 : weight);
            }
            double signal = job.ridgeOffset - __builtin_fabs(v);
            signal *= signal;
            job.prev[i] = signal;
            sum += job.weight * signal * weight * job.ridgeNorm;
        }
        if constexpr (OutT) job.out[i] = float(sum);
        else job.sum[i] = sum;
    }
}

template <int KindT>
void accumulateKind(const AccumJob& job)
{
    if (job.init) {
        if (job.out) accumulateT<KindT, true, true>(job);
        else accumulateT<KindT, true, false>(job);
    } else {
        if (job.out) accumulateT<KindT, false, true>(job);
        else accumulateT<KindT, false, false>(job);
    }
}

void accumulateEntry(const AccumJob& job)
{
    if (job.kind == 0) accumulateKind<0>(job);
    else if (job.kind == 1) accumulateKind<1>(job);
    else accumulateKind<2>(job);
}
