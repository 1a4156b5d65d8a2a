/// @file batch.cpp  Batch evaluation: dispatch to the SIMD kernels of this CPU, per-axis set-up, scalar fallback.
///
/// On a grid, the lattice split of p[a] = origin[a] + idx * step[a] (and of the octave's
/// octaveCoordinate()) depends on one coordinate only, so it runs once per row of each axis,
/// not per voxel, with the same arguments Noise::eval / Fractal::eval use, hence the same
/// corners and fractions.  The kernels (simd/batch_kernels.inc) then reproduce
/// modifiedRawDirect() on 16 lanes; docs/NOISE.md ("The batch API") describes them.
#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/debug.h>

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>

#include "fractal_grad.h"
#include "simd/batch_kernels.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>
#include <vector>

namespace voxnoise::noise {

namespace {

using simd::KernelTable;

const KernelTable kScalarTable = {"scalar", nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};

/// Targets this CPU runs, best first.
std::vector<const KernelTable*> supportedTables()
{
    std::vector<const KernelTable*> r;
#if defined(VOXNOISE_HAVE_X86_SIMD)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl")) {
        if (__builtin_cpu_supports("avx512vbmi")) r.push_back(&simd::avx512vbmi::kTable);
        r.push_back(&simd::avx512::kTable);
    }
    if (__builtin_cpu_supports("avx2")) r.push_back(&simd::avx2::kTable);
    r.push_back(&simd::sse2::kTable);  // the x86-64 baseline
#endif
    r.push_back(&kScalarTable);
    return r;
}

const KernelTable* initialTable()
{
    const auto tables = supportedTables();
    if (const std::string level = debugValue("simd"); !level.empty()) {
        std::string have;
        for (const KernelTable* t : tables) {
            if (level == t->name) return t;
            have += std::string(have.empty() ? "" : ", ") + t->name;
        }
        std::fprintf(stderr, "voxnoise: VOXNOISE_DEBUG simd=%s is not a SIMD level this CPU runs (%s); using %s\n", level.c_str(),
                     have.c_str(), tables.front()->name);
    }
    return tables.front();
}

std::atomic<const KernelTable*> gTable{nullptr};

const KernelTable& table()
{
    const KernelTable* t = gTable.load(std::memory_order_acquire);
    if (!t) {
        t = initialTable();
        gTable.store(t, std::memory_order_release);
    }
    return *t;
}

/// The kernels' hash id: int(h), for a hash with a registry row (hashInfo() throws otherwise).
int hashId(Hash h) { return int(hashInfo(h).hash); }

/// std::allocator with 64-byte (cache-line) alignment: the kernels' arrays are laid out in
/// whole cache lines (kArrayStride), so a 512-bit load never straddles two lines. glibc's malloc
/// aligns to 16 bytes only; measured: the 4D batch 10-20% slower on AVX-512 with it.
template <class T>
struct CacheLineAllocator {
    using value_type = T;
    CacheLineAllocator() = default;
    template <class U>
    CacheLineAllocator(const CacheLineAllocator<U>&) noexcept
    {
    }
    T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
    void deallocate(T* p, size_t) noexcept { ::operator delete(p, std::align_val_t(64)); }
    template <class U>
    bool operator==(const CacheLineAllocator<U>&) const noexcept
    {
        return true;
    }
    template <class U>
    bool operator!=(const CacheLineAllocator<U>&) const noexcept
    {
        return false;
    }
};
template <class T>
using AlignedVector = std::vector<T, CacheLineAllocator<T>>;

/// Per-thread buffers, kept across calls (volumes/ calls evalGrid once per leaf).
struct AxisBuf {
    AlignedVector<uint32_t> i0, i1;
    AlignedVector<float> f, fm1, s;
    void resize(size_t n)
    {
        if (i0.size() >= n) return;
        i0.resize(n);
        i1.resize(n);
        f.resize(n);
        fm1.resize(n);
        s.resize(n);
    }
    simd::AxisData data(size_t offset = 0) const
    {
        return {i0.data() + offset, i1.data() + offset, f.data() + offset, fm1.data() + offset, s.data() + offset};
    }
};

struct Scratch {
    AxisBuf axis[4];
    AxisBuf all;  ///< every axis of one octave, split in one call
    AlignedVector<uint32_t> kernel;
    AlignedVector<float> values;
    AlignedVector<double> sum, prev, q;
};

Scratch& scratch()
{
    thread_local Scratch s;
    if (s.kernel.size() < simd::kScratchWords) s.kernel.resize(simd::kScratchWords);
    return s;
}

/// An octave as Fractal::eval runs it, rebuilt from the public face of Fractal with the
/// constructor's arithmetic (fractal.cpp): freq = L^i by repeated products, periods K freq.
struct OctaveInfo {
    int index;
    double freq, weight;
    uint64_t period[4];
};

/// Fills @a r (a per-thread vector, so that a leaf costs no allocation).
const std::vector<OctaveInfo>& octavesOf(const Fractal& fr)
{
    thread_local std::vector<OctaveInfo> r;
    r.clear();
    const NoiseSpec& ns = fr.noise().spec();
    double freq = 1;
    for (int i = 0; i < fr.octavesRequested(); ++i) {
        const double w = fr.octaveWeight(i);
        if (w > 0) {
            OctaveInfo o{i, freq, w, {}};
            for (int a = 0; a < 4; ++a) {
                const uint64_t k = ns.period[size_t(a)];
                o.period[a] = k == 0 ? 0 : uint64_t(std::llround(double(k) * freq));
            }
            r.push_back(o);
        }
        freq *= fr.spec().lacunarity;
    }
    return r;
}

int accumKind(FractalKind k)
{
    switch (k) {
        case FractalKind::None:
        case FractalKind::Fbm: return 0;
        case FractalKind::Turbulence: return 1;
        case FractalKind::Ridged: return 2;
    }
    return 0;
}

/// The accumulate job of a fractal over the scratch buffers (n is set per use).
simd::AccumJob accumJob(const FractalSpec& fs, Scratch& sc)
{
    simd::AccumJob acc{};
    acc.kind = accumKind(fs.kind);
    acc.v = sc.values.data();
    acc.sum = sc.sum.data();
    acc.prev = sc.prev.data();
    acc.ridgeOffset = fs.ridgeOffset;
    acc.ridgeGain = fs.ridgeGain;
    acc.ridgeNorm = fs.kind == FractalKind::Ridged && fs.normalize ? 1.0 / (fs.ridgeOffset * fs.ridgeOffset) : 1.0;
    return acc;
}

template <class EvalT>
void gridLoop(const EvalT& ev, const GridSpec& g, float* out)
{
    double p[4] = {0, 0, 0, g.origin[3]};
    size_t o = 0;
    for (int i = 0; i < g.count[0]; ++i) {
        p[0] = g.origin[0] + double(g.first[0] + i) * g.step[0];
        for (int j = 0; j < g.count[1]; ++j) {
            p[1] = g.origin[1] + double(g.first[1] + j) * g.step[1];
            for (int k = 0; k < g.count[2]; ++k) {
                p[2] = g.origin[2] + double(g.first[2] + k) * g.step[2];
                out[o++] = float(ev.eval(p));
            }
        }
    }
}

/// Grid coordinate idx on axis a (a = 3: the time slice), exactly as gridLoop() forms it.
inline double gridCoord(const GridSpec& g, int a, int idx)
{
    return a == 3 ? g.origin[3] : g.origin[a] + double(g.first[a] + idx) * g.step[a];
}

/// Whether every coordinate the point evaluator would split is finite (else it returns 0 for
/// some points, and the scalar loop handles the whole grid).
bool gridFinite(const GridSpec& g, int dims, const std::vector<OctaveInfo>* octaves, const uint64_t* basePeriod)
{
    double maxAbs = 0;
    for (int a = 0; a < dims; ++a) {
        const int n = a == 3 ? 1 : g.count[a];
        for (int idx = 0; idx < n; ++idx) {
            const double p = gridCoord(g, a, idx);
            if (!std::isfinite(p)) return false;
            maxAbs = std::max(maxAbs, std::fabs(p));
        }
    }
    if (!octaves) return true;
    // |L^i p + i o| <= |p| L^i + 64 can only overflow for |p| L^i near DBL_MAX (a periodic axis
    // first reduces p into [0, K)): below 1e300 every octave coordinate is finite.
    double maxFreq = 0;
    for (const OctaveInfo& o : *octaves) maxFreq = std::max(maxFreq, o.freq);
    if (maxAbs * maxFreq < 1e300) return true;
    for (int a = 0; a < dims; ++a) {
        const int n = a == 3 ? 1 : g.count[a];
        for (int idx = 0; idx < n; ++idx)
            for (const OctaveInfo& o : *octaves)
                if (!std::isfinite(octaveCoordinate(gridCoord(g, a, idx), basePeriod[a], o.freq, o.index, a)))
                    return false;
    }
    return true;
}

/// Splits one axis's coordinates q[0, count) into @a b with the target's split kernel.
void splitInto(const KernelTable& kt, AxisBuf& b, const double* q, size_t count, uint64_t period, int hash)
{
    b.resize(count);
    simd::SplitJob job{hash, count, q, period, b.i0.data(), b.i1.data(), b.f.data(), b.fm1.data(), b.s.data()};
    kt.split(job);
}

/// Splits indices [begin, begin + count) of one grid axis for one octave (null: the noise
/// alone, q = p, as Noise::eval gets it; else octaveCoordinate() as Fractal::eval forms it).
void prepGridAxis(const KernelTable& kt, Scratch& sc, int a, int begin, int count, const GridSpec& g,
                  const OctaveInfo* o, uint64_t basePeriod, uint64_t period, int hash)
{
    if (sc.q.size() < size_t(count)) sc.q.resize(size_t(count));
    for (int n = 0; n < count; ++n) {
        const double p = gridCoord(g, a, begin + n);
        sc.q[size_t(n)] = o ? octaveCoordinate(p, basePeriod, o->freq, o->index, a) : p;
    }
    splitInto(kt, sc.axis[a], sc.q.data(), size_t(count), period, hash);
}

/// Splits every axis of the grid for one octave (x rows [x0, x0 + rows)) and points @a job at
/// the results; one split call for all axes when they share a period (the usual: none).
void prepGridAxes(const KernelTable& kt, Scratch& sc, simd::GridJob& job, const GridSpec& g, int dims, int x0,
                  int rows, const OctaveInfo* o, const uint64_t* basePeriod, const uint64_t* period)
{
    bool same = true;
    for (int a = 1; a < dims; ++a) same = same && period[a] == period[0];
    if (!same) {
        prepGridAxis(kt, sc, 0, x0, rows, g, o, basePeriod[0], period[0], job.hash);
        for (int a = 1; a < dims; ++a)
            prepGridAxis(kt, sc, a, 0, a == 3 ? 1 : g.count[a], g, o, basePeriod[a], period[a], job.hash);
        for (int a = 0; a < dims; ++a) job.axis[a] = sc.axis[a].data();
        return;
    }
    size_t offset[4], total = 0;
    for (int a = 0; a < dims; ++a) {
        offset[a] = total;
        total += size_t(a == 0 ? rows : (a == 3 ? 1 : g.count[a]));
    }
    if (sc.q.size() < total) sc.q.resize(total);
    for (int a = 0; a < dims; ++a) {
        const int begin = a == 0 ? x0 : 0;
        const size_t n = (a + 1 < dims ? offset[a + 1] : total) - offset[a];
        for (size_t k = 0; k < n; ++k) {
            const double p = gridCoord(g, a, begin + int(k));
            sc.q[offset[a] + k] = o ? octaveCoordinate(p, basePeriod[a], o->freq, o->index, a) : p;
        }
    }
    splitInto(kt, sc.all, sc.q.data(), total, period[0], job.hash);
    for (int a = 0; a < dims; ++a) job.axis[a] = sc.all.data(offset[a]);
}

/// Voxels per slab of x rows: the fractal's buffers stay in L2 however large the grid.
constexpr size_t kSlabVoxels = 1 << 15;

/// The SIMD grid path for noise alone (octaves == nullptr) or a fractal; false = not handled.
bool simdGrid(const Noise& noise, const Fractal* fractal, const GridSpec& g, float* out)
{
    const KernelTable& kt = table();
    const int dims = noise.dims();
    if (!kt.grid || !batchVectorised(noise.spec(), dims)) return false;
    if (g.count[0] <= 0 || g.count[1] <= 0 || g.count[2] <= 0) return true;
    const NoiseSpec& ns = noise.spec();
    Scratch& sc = scratch();
    const size_t plane = size_t(g.count[1]) * size_t(g.count[2]);
    const int slabRows = int(std::max<size_t>(1, std::min<size_t>(size_t(g.count[0]), kSlabVoxels / plane)));

    simd::GridJob job{};
    job.dims = dims;
    job.hash = hashId(ns.hash);
    job.rows = ns.mode == Mode::Rows;
    job.n[1] = g.count[1];
    job.n[2] = g.count[2];
    job.scratch = sc.kernel.data();

    if (!fractal) {
        if (!gridFinite(g, dims, nullptr, ns.period.data())) return false;
        prepGridAxes(kt, sc, job, g, dims, 0, g.count[0], nullptr, ns.period.data(), ns.period.data());
        job.n[0] = g.count[0];
        job.out = out;
        kt.grid(job);
        return true;
    }

    const std::vector<OctaveInfo>& octaves = octavesOf(*fractal);
    const FractalSpec& fs = fractal->spec();
    if (!gridFinite(g, dims, &octaves, ns.period.data())) return false;
    const size_t slabMax = size_t(slabRows) * plane;
    if (sc.values.size() < slabMax) {
        sc.values.resize(slabMax);
        sc.sum.resize(slabMax);
        sc.prev.resize(slabMax);
    }
    simd::AccumJob acc = accumJob(fs, sc);
    for (int x0 = 0; x0 < g.count[0]; x0 += slabRows) {
        const int rows = std::min(slabRows, g.count[0] - x0);
        const size_t n = size_t(rows) * plane;
        float* dst = out + size_t(x0) * plane;
        if (octaves.empty()) std::fill(dst, dst + n, 0.0f);  // every weight 0: the sum stays 0
        for (size_t oi = 0; oi < octaves.size(); ++oi) {
            const OctaveInfo& o = octaves[oi];
            prepGridAxes(kt, sc, job, g, dims, x0, rows, &o, ns.period.data(), o.period);
            job.n[0] = rows;
            job.out = sc.values.data();
            kt.grid(job);
            acc.n = n;
            acc.first = o.index == 0;
            acc.init = oi == 0;
            acc.out = oi + 1 == octaves.size() ? dst : nullptr;
            acc.weight = o.weight;
            kt.accumulate(acc);
        }
    }
    return true;
}

constexpr size_t kPointChunk = 256;

/// Whether any of the n doubles is an infinity or NaN (exponent all ones), without a branch per
/// value, so that the scan vectorises.
bool anyNonFinite(const double* x, size_t n)
{
    // (b & exponent) + one exponent step carries into bit 63 exactly when the exponent is all
    // ones: and, add and or only, which GCC vectorises (the former == test it did not: 11% of
    // the 3D fBm6 point benchmark went to this scan).
    uint64_t bad = 0;
    for (size_t i = 0; i < n; ++i) {
        uint64_t b;
        std::memcpy(&b, x + i, sizeof b);
        bad |= (b & 0x7ff0000000000000ull) + 0x0010000000000000ull;
    }
    return (bad >> 63) != 0;
}

/// The fused point path (the kernels split each coordinate themselves): no axis period, so that
/// octaveCoordinate() is p L^i + o_i; false = not handled.
/// @a outD (instead of @a out, fractals only): the double sums themselves, Fractal::eval's value.
bool fusedPoints(const Noise& noise, const Fractal* fractal, const double* pts, size_t n, float* out,
                 double* outD = nullptr)
{
    const KernelTable& kt = table();
    const int dims = noise.dims();
    const NoiseSpec& ns = noise.spec();
    // The fused kernels (the split in the kernel) blend in mode direct's order or in mode rows'.
    if (!kt.pointsFused || !batchVectorised(ns, dims)) return false;
    for (int a = 0; a < dims; ++a)
        if (ns.period[size_t(a)] != 0) return false;
    simd::PointsFusedJob job{};
    job.dims = dims;
    job.hash = hashId(ns.hash);
    job.rows = ns.mode == Mode::Rows;
    if (!fractal) {
        job.n = n;
        job.pts = pts;
        job.out = out;
        kt.pointsFused(job);  // non-finite lanes give 0, as Noise::eval
        return true;
    }
    Scratch& sc = scratch();
    // Longer chunks than the split path's: the per-octave calls cost less per point, and the
    // values, sums and previous signals (20 bytes a point) still fit L1.
    constexpr size_t kFusedChunk = 1024;
    if (sc.values.size() < kFusedChunk) {
        sc.values.resize(kFusedChunk);
        sc.sum.resize(kFusedChunk);
        sc.prev.resize(kFusedChunk);
    }
    const std::vector<OctaveInfo>& octaves = octavesOf(*fractal);
    simd::AccumJob acc = accumJob(fractal->spec(), sc);
    for (size_t c0 = 0; c0 < n; c0 += kFusedChunk) {
        const size_t m = std::min(kFusedChunk, n - c0);
        const double* p = pts + c0 * size_t(dims);
        // Fractal::eval gives 0 for a non-finite point before any octave (ridged would not sum to
        // 0 from zero octaves); an octave coordinate that overflows gives that octave 0, as in
        // the kernel.
        // fbm and turbulence need no scan: there the kernels' 0 for a non-finite lane in every
        // octave sums to Fractal::eval's +0 (0 + w 0 and 0 + w |0|, w > 0), but ridged does not.
        if (fractal->spec().kind == FractalKind::Ridged && anyNonFinite(p, m * size_t(dims))) {
            for (size_t i = 0; i < m; ++i) {
                const double v = fractal->eval(p + i * size_t(dims));
                if (outD) outD[c0 + i] = v;
                else out[c0 + i] = float(v);
            }
            continue;
        }
        if (octaves.empty()) {
            if (outD) std::fill(outD + c0, outD + c0 + m, 0.0);
            else std::fill(out + c0, out + c0 + m, 0.0f);
        }
        job.n = m;
        job.pts = p;
        job.out = sc.values.data();
        acc.n = m;
        for (size_t oi = 0; oi < octaves.size(); ++oi) {
            const OctaveInfo& o = octaves[oi];
            job.freq = o.freq;
            bool zeroOff = true;
            for (int a = 0; a < dims; ++a) {
                job.off[a] = double(o.index) * kOctaveOffset[a];
                zeroOff = zeroOff && job.off[a] == 0.0;
            }
            // p 1 + 0 is p, except -0 + 0 = +0, which splits as -0 does (cell 0, f = +0): the
            // first octave (freq 1, offset 0) takes the kernels' plain path.
            job.transform = !(o.freq == 1.0 && zeroOff);
            kt.pointsFused(job);
            acc.first = o.index == 0;
            acc.init = oi == 0;
            acc.out = oi + 1 == octaves.size() && !outD ? out + c0 : nullptr;
            acc.weight = o.weight;
            kt.accumulate(acc);
        }
        if (outD && !octaves.empty()) std::copy(sc.sum.data(), sc.sum.data() + m, outD + c0);
    }
    return true;
}

/// The SIMD point path; false = not handled (then nothing was written).
bool simdPoints(const Noise& noise, const Fractal* fractal, const double* pts, size_t n, float* out)
{
    if (fusedPoints(noise, fractal, pts, n, out)) return true;
    const KernelTable& kt = table();
    const int dims = noise.dims();
    if (!kt.points || !batchVectorised(noise.spec(), dims)) return false;
    const NoiseSpec& ns = noise.spec();
    Scratch& sc = scratch();
    for (int a = 0; a < dims; ++a) sc.axis[a].resize(kPointChunk);
    if (sc.q.size() < kPointChunk) sc.q.resize(kPointChunk);
    if (sc.values.size() < kPointChunk) {
        sc.values.resize(kPointChunk);
        sc.sum.resize(kPointChunk);
        sc.prev.resize(kPointChunk);
    }
    static const std::vector<OctaveInfo> kNone;
    const std::vector<OctaveInfo>& octaves = fractal ? octavesOf(*fractal) : kNone;
    simd::PointJob job{};
    job.dims = dims;
    job.hash = hashId(ns.hash);
    job.rows = ns.mode == Mode::Rows;
    for (int a = 0; a < dims; ++a) job.axis[a] = sc.axis[a].data();

    for (size_t c0 = 0; c0 < n; c0 += kPointChunk) {
        const size_t m = std::min(kPointChunk, n - c0);
        const double* p = pts + c0 * size_t(dims);
        bool finite = true;
        for (size_t i = 0; i < m * size_t(dims) && finite; ++i) finite = std::isfinite(p[i]);
        if (fractal && finite)
            for (const OctaveInfo& o : octaves)
                for (size_t i = 0; i < m && finite; ++i)
                    for (int a = 0; a < dims; ++a)
                        finite = finite && std::isfinite(octaveCoordinate(p[i * size_t(dims) + size_t(a)],
                                                                          ns.period[size_t(a)], o.freq, o.index, a));
        if (!finite) {  // the point evaluator's rule for non-finite input, chunk by chunk
            for (size_t i = 0; i < m; ++i)
                out[c0 + i] = float(fractal ? fractal->eval(p + i * size_t(dims)) : noise.eval(p + i * size_t(dims)));
            continue;
        }
        job.n = m;
        if (!fractal) {
            for (int a = 0; a < dims; ++a) {
                for (size_t i = 0; i < m; ++i) sc.q[i] = p[i * size_t(dims) + size_t(a)];
                splitInto(kt, sc.axis[a], sc.q.data(), m, ns.period[size_t(a)], job.hash);
            }
            job.out = out + c0;
            kt.points(job);
            continue;
        }
        const FractalSpec& fs = fractal->spec();
        simd::AccumJob acc = accumJob(fs, sc);
        acc.n = m;
        if (octaves.empty()) std::fill(out + c0, out + c0 + m, 0.0f);
        for (size_t oi = 0; oi < octaves.size(); ++oi) {
            const OctaveInfo& o = octaves[oi];
            for (int a = 0; a < dims; ++a) {
                for (size_t i = 0; i < m; ++i)
                    sc.q[i] = octaveCoordinate(p[i * size_t(dims) + size_t(a)], ns.period[size_t(a)], o.freq, o.index, a);
                splitInto(kt, sc.axis[a], sc.q.data(), m, o.period[a], job.hash);
            }
            job.out = sc.values.data();
            kt.points(job);
            acc.first = o.index == 0;
            acc.init = oi == 0;
            acc.out = oi + 1 == octaves.size() ? out + c0 : nullptr;
            acc.weight = o.weight;
            kt.accumulate(acc);
        }
    }
    return true;
}

/// Throws Noise::evalGrad's message where the noise has no gradient.
void requireGradient(const Noise& noise)
{
    if (hasGradient(noise.spec(), noise.dims())) return;
    const double zero[4] = {0, 0, 0, 0};
    double g[4];
    noise.evalGrad(zero, g);  // throws std::invalid_argument with the reason and what to use
    throw std::logic_error("hasGradient() and Noise::evalGrad disagree");
}

/// The gradient path for noise alone (fractal null) or a fractal: values and gradients per point
/// as Noise::evalGrad / Fractal::evalGrad give them, in ValueT / GradT.  SIMD where
/// batchVectorised() (direct or rows) and the kernels have a gradient entry; the octaves are summed in double per
/// point with the accumulation Fractal::evalGrad uses (fractal_grad.h), so the same bits.
template <class ValueT, class GradT>
void pointsGrad(const Noise& noise, const Fractal* fractal, const double* pts, size_t n, ValueT* value, GradT* grad)
{
    requireGradient(noise);
    const int dims = noise.dims();
    const size_t nd = size_t(dims);
    const KernelTable& kt = table();
    auto scalar = [&](size_t begin, size_t end) {
        double g[4];
        for (size_t i = begin; i < end; ++i) {
            const double v = fractal ? fractal->evalGrad(pts + i * nd, g) : noise.evalGrad(pts + i * nd, g);
            value[i] = ValueT(v);
            for (size_t a = 0; a < nd; ++a) grad[i * nd + a] = GradT(g[a]);
        }
    };
    if (!kt.pointsGrad || !batchVectorised(noise.spec(), dims)) {
        scalar(0, n);
        return;
    }
    const NoiseSpec& ns = noise.spec();
    Scratch& sc = scratch();
    for (int a = 0; a < dims; ++a) sc.axis[a].resize(kPointChunk);
    if (sc.q.size() < kPointChunk) sc.q.resize(kPointChunk);
    thread_local AlignedVector<float> vals, grads;
    thread_local std::vector<detail::FractalGradState> states;
    vals.resize(kPointChunk);
    grads.resize(4 * kPointChunk);
    static const std::vector<OctaveInfo> kNone;
    const std::vector<OctaveInfo>& octaves = fractal ? octavesOf(*fractal) : kNone;
    simd::PointGradJob job{};
    job.dims = dims;
    job.hash = hashId(ns.hash);
    job.rows = ns.mode == Mode::Rows;
    for (int a = 0; a < dims; ++a) {
        job.axis[a] = sc.axis[a].data();
        job.grad[a] = grads.data() + size_t(a) * kPointChunk;
    }
    job.value = vals.data();
    bool periodic = false;
    for (int a = 0; a < dims; ++a) periodic = periodic || ns.period[size_t(a)] != 0;
    // Without a period the kernel splits the coordinates itself (octaveCoordinate() is then
    // p L^i + o_i, formed in the kernel the same way): the same cells and fractions.
    const bool fused = kt.pointsGradFused && !periodic;
    simd::PointsGradFusedJob fjob{};
    fjob.dims = dims;
    fjob.hash = job.hash;
    fjob.rows = job.rows;
    fjob.value = job.value;
    for (int a = 0; a < dims; ++a) fjob.grad[a] = job.grad[a];
    const FractalSpec* fs = fractal ? &fractal->spec() : nullptr;
    const double ridgeNorm =
        fs && fs->kind == FractalKind::Ridged && fs->normalize ? 1.0 / (fs->ridgeOffset * fs->ridgeOffset) : 1.0;

    for (size_t c0 = 0; c0 < n; c0 += kPointChunk) {
        const size_t m = std::min(kPointChunk, n - c0);
        const double* p = pts + c0 * nd;
        bool finite = !anyNonFinite(p, m * nd);
        if (fractal && finite)
            for (const OctaveInfo& o : octaves)
                for (size_t i = 0; i < m && finite; ++i)
                    for (int a = 0; a < dims; ++a)
                        finite = finite && std::isfinite(octaveCoordinate(p[i * nd + size_t(a)], ns.period[size_t(a)],
                                                                          o.freq, o.index, a));
        if (!finite) {  // the point evaluator's rule for non-finite input, chunk by chunk
            scalar(c0, c0 + m);
            continue;
        }
        job.n = m;
        fjob.n = m;
        fjob.pts = p;
        if (!fractal) {
            if (fused) {
                fjob.transform = false;
                kt.pointsGradFused(fjob);
            } else {
                for (int a = 0; a < dims; ++a) {
                    for (size_t i = 0; i < m; ++i) sc.q[i] = p[i * nd + size_t(a)];
                    splitInto(kt, sc.axis[a], sc.q.data(), m, ns.period[size_t(a)], job.hash);
                }
                kt.pointsGrad(job);
            }
            for (size_t i = 0; i < m; ++i) {
                value[c0 + i] = ValueT(vals[i]);
                for (size_t a = 0; a < nd; ++a) grad[(c0 + i) * nd + a] = GradT(job.grad[a][i]);
            }
            continue;
        }
        states.assign(m, detail::FractalGradState{});
        for (const OctaveInfo& o : octaves) {
            if (fused) {
                fjob.transform = true;
                fjob.freq = o.freq;
                for (int a = 0; a < dims; ++a) fjob.off[a] = double(o.index) * kOctaveOffset[a];
                kt.pointsGradFused(fjob);
            } else {
                for (int a = 0; a < dims; ++a) {
                    for (size_t i = 0; i < m; ++i)
                        sc.q[i] = octaveCoordinate(p[i * nd + size_t(a)], ns.period[size_t(a)], o.freq, o.index, a);
                    splitInto(kt, sc.axis[a], sc.q.data(), m, o.period[a], job.hash);
                }
                kt.pointsGrad(job);
            }
            for (size_t i = 0; i < m; ++i) {
                double g[4];
                for (size_t a = 0; a < nd; ++a) g[a] = double(job.grad[a][i]);
                detail::accumulateOctaveGrad(fs->kind, *fs, ridgeNorm, o.weight, o.freq, o.index == 0, double(vals[i]),
                                             g, dims, states[i]);
            }
        }
        for (size_t i = 0; i < m; ++i) {
            value[c0 + i] = ValueT(states[i].sum);
            for (size_t a = 0; a < nd; ++a) grad[(c0 + i) * nd + a] = GradT(states[i].grad[a]);
        }
    }
}

}  // namespace

bool batchVectorised(const NoiseSpec& spec, int dims)
{
    return spec.variant == Variant::Modified && (spec.mode == Mode::Direct || spec.mode == Mode::Rows) &&
           spec.precision == Precision::Float && (dims == 3 || dims == 4);
}

void evalGrid(const Fractal& fractal, const GridSpec& grid, float* out)
{
    if (!simdGrid(fractal.noise(), &fractal, grid, out)) gridLoop(fractal, grid, out);
}

void evalGrid(const Noise& noise, const GridSpec& grid, float* out)
{
    if (!simdGrid(noise, nullptr, grid, out)) gridLoop(noise, grid, out);
}

struct AxisSplits::Impl {
    AxisBuf buf;
    size_t n = 0;
};

AxisSplits::AxisSplits() : mImpl(std::make_unique<Impl>()) {}
AxisSplits::~AxisSplits() = default;
AxisSplits::AxisSplits(AxisSplits&&) noexcept = default;
AxisSplits& AxisSplits::operator=(AxisSplits&&) noexcept = default;
size_t AxisSplits::size() const { return mImpl ? mImpl->n : 0; }

bool AxisSplits::assign(const Noise& noise, int axis, const double* q, size_t n)
{
    if (!mImpl) mImpl = std::make_unique<Impl>();
    mImpl->n = 0;
    const KernelTable& kt = table();
    if (!kt.grid || !batchVectorised(noise.spec(), noise.dims()) || axis < 0 || axis >= noise.dims()) return false;
    for (size_t i = 0; i < n; ++i)
        if (!std::isfinite(q[i])) return false;  // simdGrid's gridFinite: such a grid takes the scalar loop
    // prepGridAxes' split of the same coordinates (q = p for noise alone): the same kernel call
    // per coordinate, whichever window of them a grid takes.
    splitInto(kt, mImpl->buf, q, n, noise.spec().period[size_t(axis)], hashId(noise.spec().hash));
    mImpl->n = n;
    return true;
}

bool evalGridSplit(const Noise& noise, const AxisSplits* const* axes, const int* begin, const int* count, float* out)
{
    const KernelTable& kt = table();
    const int dims = noise.dims();
    if (!kt.grid || !batchVectorised(noise.spec(), dims)) return false;
    if (count[0] <= 0 || count[1] <= 0 || count[2] <= 0) return true;
    simd::GridJob job{};
    job.dims = dims;
    job.hash = hashId(noise.spec().hash);
    job.rows = noise.spec().mode == Mode::Rows;
    job.n[0] = count[0];
    job.n[1] = count[1];
    job.n[2] = count[2];
    for (int a = 0; a < dims; ++a) {
        const size_t b = size_t(begin[a]), c = a == 3 ? 1 : size_t(count[a]);
        if (b + c > axes[a]->size()) throw std::out_of_range("evalGridSplit: a window beyond its axis's splits");
        job.axis[a] = axes[a]->impl()->buf.data(b);
    }
    job.scratch = scratch().kernel.data();
    job.out = out;
    kt.grid(job);
    return true;
}

void evalPoints(const Noise& noise, const double* pts, size_t n, float* out)
{
    if (simdPoints(noise, nullptr, pts, n, out)) return;
    for (size_t i = 0; i < n; ++i) out[i] = float(noise.eval(pts + i * size_t(noise.dims())));
}

void evalPoints(const Fractal& fractal, const double* pts, size_t n, float* out)
{
    if (simdPoints(fractal.noise(), &fractal, pts, n, out)) return;
    for (size_t i = 0; i < n; ++i) out[i] = float(fractal.eval(pts + i * size_t(fractal.dims())));
}

void evalPoints(const Fractal& fractal, const double* pts, size_t n, double* out)
{
    if (fusedPoints(fractal.noise(), &fractal, pts, n, nullptr, out)) return;
    for (size_t i = 0; i < n; ++i) out[i] = fractal.eval(pts + i * size_t(fractal.dims()));
}

void evalPoints(const Noise& noise, const double* pts, size_t n, double* out)
{
    // Where the batch path runs, the point evaluator's value is a float widened (exactly).
    if (!batchVectorised(noise.spec(), noise.dims())) {
        for (size_t i = 0; i < n; ++i) out[i] = noise.eval(pts + i * size_t(noise.dims()));
        return;
    }
    float buf[kPointChunk];
    for (size_t c0 = 0; c0 < n; c0 += kPointChunk) {
        const size_t m = std::min(kPointChunk, n - c0);
        evalPoints(noise, pts + c0 * size_t(noise.dims()), m, buf);
        for (size_t i = 0; i < m; ++i) out[c0 + i] = double(buf[i]);
    }
}

const char* batchTarget() { return table().name; }

std::vector<std::string> batchTargets()
{
    std::vector<std::string> r;
    for (const KernelTable* t : supportedTables()) r.emplace_back(t->name);
    return r;
}

bool setBatchTarget(const std::string& name)
{
    for (const KernelTable* t : supportedTables())
        if (name == t->name) {
            gTable.store(t, std::memory_order_release);
            return true;
        }
    return false;
}

void evalPointsGrad(const Noise& noise, const double* pts, size_t n, float* value, float* grad)
{
    pointsGrad(noise, nullptr, pts, n, value, grad);
}

void evalPointsGrad(const Noise& noise, const double* pts, size_t n, double* value, double* grad)
{
    pointsGrad(noise, nullptr, pts, n, value, grad);
}

void evalPointsGrad(const Fractal& fractal, const double* pts, size_t n, float* value, float* grad)
{
    pointsGrad(fractal.noise(), &fractal, pts, n, value, grad);
}

void evalPointsGrad(const Fractal& fractal, const double* pts, size_t n, double* value, double* grad)
{
    pointsGrad(fractal.noise(), &fractal, pts, n, value, grad);
}

}  // namespace voxnoise::noise
