/// @file density.cpp  Shape distance functions, the density composition and its bounds (docs/SCENES.md).
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/transfer.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace voxnoise::volumes {

namespace {

double length3(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }

/// Polynomial smooth minimum (Quilez, "smooth minimum", 2013): min(a, b) - h^2 k / 4 with
/// h = max(k - |a - b|, 0) / k.  Its partial derivatives lie in [0, 1] and sum to 1, so the
/// union of 1-Lipschitz distances stays 1-Lipschitz; it is at most k / 4 below min(a, b).
double smin(double a, double b, double k)
{
    if (k <= 0) return std::min(a, b);
    const double h = std::max(k - std::fabs(a - b), 0.0) / k;
    return std::min(a, b) - h * h * k * 0.25;
}

/// The domain fade (docs/SCENES.md, step 1): the distance of p to the nearest face of the box of
/// the domain's voxel centres, in units of kDomainFadeVoxels voxels (0 on the boundary voxels,
/// exactly: p_a - lo_a is double(i) * vs - double(lo) * vs).  1-Lipschitz before the division.
struct DomainFade {
    double lo[3], hi[3], width;
    explicit DomainFade(const Scene& s)
    {
        const IndexBox b = domainIndexBox(s);
        for (int a = 0; a < 3; ++a) {
            lo[a] = double(b.lo[size_t(a)]) * s.voxelSize;
            hi[a] = double(b.hi[size_t(a)]) * s.voxelSize;
        }
        width = kDomainFadeVoxels * s.voxelSize;
    }
    double distance(double x, double y, double z) const
    {
        double t = x - lo[0];
        t = hi[0] - x < t ? hi[0] - x : t;
        t = y - lo[1] < t ? y - lo[1] : t;
        t = hi[1] - y < t ? hi[1] - y : t;
        t = z - lo[2] < t ? z - lo[2] : t;
        t = hi[2] - z < t ? hi[2] - z : t;
        return t;
    }
};

}  // namespace

double shapeDistance(const Scene& s, const double p[3])
{
    const double x = p[0] - s.center[0], y = p[1] - s.center[1], z = p[2] - s.center[2];
    switch (s.shape) {
        case ShapeType::Sphere: return length3(x, y, z) - s.radius;
        case ShapeType::Ellipsoid: {
            // (|q / r| - 1) min(r): the gradient of |q / r| is at most 1 / min(r), so this is 1-Lipschitz
            // and negative exactly inside the ellipsoid.
            const double rmin = std::min({s.radii[0], s.radii[1], s.radii[2]});
            return (length3(x / s.radii[0], y / s.radii[1], z / s.radii[2]) - 1.0) * rmin;
        }
        case ShapeType::Box: {
            // Exact box distance (Quilez, "distance functions").
            const double qx = std::fabs(x) - 0.5 * s.size[0], qy = std::fabs(y) - 0.5 * s.size[1],
                         qz = std::fabs(z) - 0.5 * s.size[2];
            return length3(std::max(qx, 0.0), std::max(qy, 0.0), std::max(qz, 0.0)) +
                   std::min(std::max({qx, qy, qz}), 0.0);
        }
        case ShapeType::Blobs: {
            double d = HUGE_VAL;
            for (size_t i = 0; i < s.blobs.size(); ++i) {
                const Blob& b = s.blobs[i];
                const double di = length3(p[0] - b.center[0], p[1] - b.center[1], p[2] - b.center[2]) - b.radius;
                d = i == 0 ? di : smin(d, di, s.blend);
            }
            return d;
        }
    }
    return HUGE_VAL;
}

int relevantBlobs(const Scene& s, const double lo[3], const double hi[3], uint16_t* out)
{
    const size_t n = s.blobs.size();
    double c[3], h2 = 0;
    for (int a = 0; a < 3; ++a) {
        c[a] = 0.5 * (lo[a] + hi[a]);
        h2 += 0.25 * (hi[a] - lo[a]) * (hi[a] - lo[a]);
    }
    const double r = std::sqrt(h2) * (1.0 + 1e-12);
    // Blob 0 starts the fold and always stays.  Blob k > 0 is a no-op where its distance is at
    // least blend above the running union, which is <= every earlier blob's distance (smin <= min):
    // so where its lower bound exceeds the smallest earlier upper bound by blend (plus a margin
    // for rounding), smin(d, d_k) = min(d, d_k) - 0 = d, bit for bit.
    int count = 0;
    double minUpper = HUGE_VAL;
    for (size_t k = 0; k < n; ++k) {
        const Blob& b = s.blobs[k];
        const double dc = length3(c[0] - b.center[0], c[1] - b.center[1], c[2] - b.center[2]) - b.radius;
        if (k == 0 || dc - r < minUpper + s.blend + 1e-9) out[count++] = uint16_t(k);
        minUpper = std::min(minUpper, dc + r);
    }
    return count;
}

namespace {

// The leaf loops are compiled for AVX-512, AVX2 and the baseline, picked at load time (GCC
// function multi-versioning).  The distance and envelope loops do the operations of the scalar
// shapeDistance / shapeEnvelope above in the same order, with no FMA contraction
// (-ffp-contract=off): every clone gives the scalar bits.  The composition has one definition,
// composeKernel, which compose() calls for a single value.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VOXNOISE_LEAF_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VOXNOISE_LEAF_CLONES
#endif

constexpr int kLeafVoxels = 512;

/// |q|, with q_a = c_a - center_a, as length3 forms it.
inline double len3(double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); }
/// std::min / std::max as the standard defines them ((b < a) ? b : a and (a < b) ? b : a).
inline double minD(double a, double b) { return b < a ? b : a; }
inline double maxD(double a, double b) { return a < b ? b : a; }

VOXNOISE_LEAF_CLONES
void distanceKernel(const Scene& s, const double* X, const double* Y, const double* Z, const uint16_t* blobs, int count,
                    double* d)
{
    const double cx = s.center[0], cy = s.center[1], cz = s.center[2];
    switch (s.shape) {
        case ShapeType::Sphere:
            for (int v = 0; v < kLeafVoxels; ++v) d[v] = len3(X[v] - cx, Y[v] - cy, Z[v] - cz) - s.radius;
            return;
        case ShapeType::Ellipsoid: {
            const double r0 = s.radii[0], r1 = s.radii[1], r2 = s.radii[2];
            const double rmin = std::min({r0, r1, r2});
            for (int v = 0; v < kLeafVoxels; ++v)
                d[v] = (len3((X[v] - cx) / r0, (Y[v] - cy) / r1, (Z[v] - cz) / r2) - 1.0) * rmin;
            return;
        }
        case ShapeType::Box: {
            const double hx = 0.5 * s.size[0], hy = 0.5 * s.size[1], hz = 0.5 * s.size[2];
            for (int v = 0; v < kLeafVoxels; ++v) {
                const double qx = std::fabs(X[v] - cx) - hx, qy = std::fabs(Y[v] - cy) - hy, qz = std::fabs(Z[v] - cz) - hz;
                double m = qx;  // std::max({qx, qy, qz}): the first largest
                m = maxD(m, qy);
                m = maxD(m, qz);
                d[v] = len3(maxD(qx, 0.0), maxD(qy, 0.0), maxD(qz, 0.0)) + minD(m, 0.0);
            }
            return;
        }
        case ShapeType::Blobs: {
            const double k = s.blend;
            for (int i = 0; i < count; ++i) {
                const Blob& b = s.blobs[blobs ? blobs[i] : size_t(i)];
                const double bx = b.center[0], by = b.center[1], bz = b.center[2], r = b.radius;
                if (i == 0) {
                    for (int v = 0; v < kLeafVoxels; ++v) d[v] = len3(X[v] - bx, Y[v] - by, Z[v] - bz) - r;
                } else if (k <= 0) {
                    for (int v = 0; v < kLeafVoxels; ++v) d[v] = minD(d[v], len3(X[v] - bx, Y[v] - by, Z[v] - bz) - r);
                } else {
                    for (int v = 0; v < kLeafVoxels; ++v) {  // smin(d, di, k)
                        const double a = d[v], di = len3(X[v] - bx, Y[v] - by, Z[v] - bz) - r;
                        const double h = maxD(k - std::fabs(a - di), 0.0) / k;
                        d[v] = minD(a, di) - h * h * k * 0.25;
                    }
                }
            }
            return;
        }
    }
}

VOXNOISE_LEAF_CLONES
void envelopeKernel(const Scene& s, const double* X, const double* Y, const double* Z, const double* d, double* e)
{
    const double falloff = s.falloff;
    int exponent = 0;
    if (std::frexp(falloff, &exponent) == 0.5) {
        // A power of two: x / f and x * (1 / f) are both x * 2^-k rounded once, the same bits.
        const double inv = 1.0 / falloff;
        for (int v = 0; v < kLeafVoxels; ++v) e[v] = smooth01(-d[v] * inv);
    } else {
        for (int v = 0; v < kLeafVoxels; ++v) e[v] = smooth01(-d[v] / falloff);
    }
    if (s.heightEnabled) {
        // The height factor depends on z only: 8 values per leaf (Z[v] = Z[v & 7]).
        const double base = s.heightBase, width = s.heightWidth;
        double h[8];
        for (int a = 0; a < 8; ++a) h[a] = smooth01((Z[a] - base) / width);
        // By z row (one vector of h): e[v] *= h[v & 7] was left scalar by GCC (perf, the 0.005
        // frame: 44% of this kernel's samples).
        for (int r = 0; r < kLeafVoxels / 8; ++r)
            for (int k = 0; k < 8; ++k) e[r * 8 + k] *= h[k];
    }
    // The domain fade: a factor of exactly 1 (no change) in leaves a whole fade width inside.
    const DomainFade fade(s);
    if (fade.distance(X[0], Y[0], Z[0]) >= fade.width && fade.distance(X[kLeafVoxels - 1], Y[kLeafVoxels - 1], Z[kLeafVoxels - 1]) >= fade.width)
        return;  // each face's distance is least at the first or the last voxel: so is t's over the leaf
    const double w = fade.width;
    for (int v = 0; v < kLeafVoxels; ++v) e[v] *= smooth01(fade.distance(X[v], Y[v], Z[v]) / w);
}

/// The density transfer (transfer.h) over arrays; m == nullptr: no erosion term (an upper bound).
/// One loop per case (no loop-carried branch, no aliasing), so each vectorises.
template <bool Erode>
inline void composeLoop(const TransferParams& c, const double* __restrict e, const float* __restrict n,
                        const float* __restrict m, size_t count, double* __restrict out)
{
    const TransferParams p = c;
    for (size_t i = 0; i < count; ++i) out[i] = transferUnit(p, e[i], double(n[i]), Erode ? double(m[i]) : 0.0, Erode);
    if (p.contrast == 1.0) {
        for (size_t i = 0; i < count; ++i) out[i] = p.scale * out[i];
    } else {
        for (size_t i = 0; i < count; ++i) out[i] = p.scale * std::pow(out[i], p.contrast);
    }
}

/// The contrast and scale step of composeLoop, in place.
inline void scaleLoop(const TransferParams& p, size_t count, double* __restrict out)
{
    if (p.contrast == 1.0) {
        for (size_t i = 0; i < count; ++i) out[i] = p.scale * out[i];
    } else {
        for (size_t i = 0; i < count; ++i) out[i] = p.scale * std::pow(out[i], p.contrast);
    }
}

VOXNOISE_LEAF_CLONES
void composeKeepKernel(const TransferParams& c, const double* __restrict e, const float* __restrict n, size_t count,
                       double* __restrict out, double* __restrict d1)
{
    const TransferParams p = c;
    for (size_t i = 0; i < count; ++i) {
        const double d = transferCoverage(p, e[i], double(n[i]));
        d1[i] = d;
        out[i] = transferFromCoverage(p, d, 0.0, false);
    }
    scaleLoop(p, count, out);
}

VOXNOISE_LEAF_CLONES
void composeErodedKernel(const TransferParams& c, const double* __restrict d1, const float* __restrict m, size_t count,
                         double* __restrict out)
{
    const TransferParams p = c;
    for (size_t i = 0; i < count; ++i) out[i] = transferFromCoverage(p, d1[i], double(m[i]), true);
    scaleLoop(p, count, out);
}

VOXNOISE_LEAF_CLONES
void composeKernel(const TransferParams& c, bool erosion, const double* e, const float* n, const float* m, size_t count,
                   double* out)
{
    if (erosion && m) composeLoop<true>(c, e, n, m, count, out);
    else composeLoop<false>(c, e, n, m, count, out);
}

VOXNOISE_LEAF_CLONES
void noiseLimitKernel(const NoiseLimit& limit, const double* __restrict e, size_t count, double* __restrict out)
{
    // NoiseLimit::at without branches: nbMax >= 1 (or NaN) gives +inf, nbMax < 0 gives -inf, and between,
    // saturateInverse's t / sqrt(1 - t^2) with t = nbMax (the same operations, so the same bits).
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double d1Max = limit.d1Max, coverage = limit.coverage, amplitude = limit.amplitude;
    const bool signedSum = limit.signedSum;
    for (size_t i = 0; i < count; ++i) {
        const double nb = d1Max + (1.0 - coverage * e[i]);
        const double t = nb < 0.0 ? 0.0 : (nb < 1.0 ? nb : 0.0);  // in [0, 1): a real root
        const double y = t / std::sqrt(1.0 - t * t);
        const double n = signedSum ? (2.0 * y - 1.0) / amplitude : y / amplitude;
        out[i] = !(nb < 1.0) ? kInf : (nb < 0.0 ? -kInf : n);  // NaN: +inf, as at()
    }
}

/// The voxel coordinates of a leaf from its 8 per axis (X[v] = c[0][v >> 6], Y[v] = c[1][(v >> 3) & 7],
/// Z[v] = c[2][v & 7]), copies only; cloned so that the stores are vectors (perf, the 0.005 frame:
/// leafEnvelope's own loop was 1% of the samples).
VOXNOISE_LEAF_CLONES
void leafCoordinates(const double (*c)[8], double* __restrict X, double* __restrict Y, double* __restrict Z)
{
    for (int i = 0; i < 8; ++i)
        for (int j = 0; j < 8; ++j)
            for (int k = 0; k < 8; ++k) {
                const int v = (i * 8 + j) * 8 + k;
                X[v] = c[0][i];
                Y[v] = c[1][j];
                Z[v] = c[2][k];
            }
}

}  // namespace

void noiseLimits(const NoiseLimit& limit, const double* e, size_t count, double* out)
{
    if (limit.constant) {
        std::fill(out, out + count, limit.value);
        return;
    }
    noiseLimitKernel(limit, e, count, out);
}

void leafEnvelope(const Scene& s, const int64_t origin[3], const uint16_t* blobs, int count, double* e)
{
    alignas(64) double X[kLeafVoxels], Y[kLeafVoxels], Z[kLeafVoxels], d[kLeafVoxels];
    const double vs = s.voxelSize;
    double c[3][8];
    for (int a = 0; a < 3; ++a)
        for (int i = 0; i < 8; ++i) c[a][i] = double(origin[a] + i) * vs;
    leafCoordinates(c, X, Y, Z);
    if (s.shape == ShapeType::Blobs && !blobs) count = int(s.blobs.size());
    distanceKernel(s, X, Y, Z, blobs, count, d);
    envelopeKernel(s, X, Y, Z, d, e);
}

double shapeEnvelope(const Scene& s, const double p[3])
{
    double e = smooth01(-shapeDistance(s, p) / s.falloff);
    if (s.heightEnabled) e *= smooth01((p[2] - s.heightBase) / s.heightWidth);
    const DomainFade fade(s);
    return e * smooth01(fade.distance(p[0], p[1], p[2]) / fade.width);
}

void shapeBounds(const Scene& s, double lo[3], double hi[3])
{
    for (int a = 0; a < 3; ++a) {
        switch (s.shape) {
            case ShapeType::Sphere: lo[a] = s.center[size_t(a)] - s.radius; hi[a] = s.center[size_t(a)] + s.radius; break;
            case ShapeType::Ellipsoid: lo[a] = s.center[size_t(a)] - s.radii[size_t(a)]; hi[a] = s.center[size_t(a)] + s.radii[size_t(a)]; break;
            case ShapeType::Box: lo[a] = s.center[size_t(a)] - 0.5 * s.size[size_t(a)]; hi[a] = s.center[size_t(a)] + 0.5 * s.size[size_t(a)]; break;
            case ShapeType::Blobs: {
                // Each smooth-union fold lowers the distance by at most blend / 4.
                const double grow = double(s.blobs.size() - 1) * s.blend * 0.25;
                lo[a] = HUGE_VAL;
                hi[a] = -HUGE_VAL;
                for (const Blob& b : s.blobs) {
                    lo[a] = std::min(lo[a], b.center[size_t(a)] - b.radius - grow);
                    hi[a] = std::max(hi[a], b.center[size_t(a)] + b.radius + grow);
                }
                break;
            }
        }
    }
    if (s.heightEnabled) lo[2] = std::max(lo[2], s.heightBase);
}

namespace {

/// The least x in (0, 1] with passes(x), by bisection over the doubles' order (non-negative doubles
/// order as their bit patterns), where passes(0) is false and passes(1) true.
template <typename Passes>
double leastPassing(const Passes& passes)
{
    uint64_t lo, hi;  // lo fails, hi passes
    const double zero = 0.0, one = 1.0;
    std::memcpy(&lo, &zero, 8);
    std::memcpy(&hi, &one, 8);
    while (hi - lo > 1) {
        const uint64_t mid = lo + (hi - lo) / 2;
        double x;
        std::memcpy(&x, &mid, 8);
        (passes(x) ? hi : lo) = mid;
    }
    double x;
    std::memcpy(&x, &hi, 8);
    return x;
}

}  // namespace

DensityModel::DensityModel(const Scene& scene, int frame) : mScene(scene), mFrame(frame), mTime(frameTime(scene, frame))
{
    const int dims = scene.noiseDims();
    noise::FractalSpec fs = scene.fractal;
    fs.footprint = scene.bandLimit ? scene.voxelSize * scene.frequency : 0.0;
    mBase = std::make_unique<noise::Fractal>(scene.noise, fs, dims);
    // |noise| <= 1 (noise.h), so fbm lies in [-B, B] and turbulence / ridged in [0, B].
    mBaseMax = mBase->amplitudeBound();
    if (scene.erosion > 0) {
        noise::FractalSpec es = scene.fractal;
        es.kind = noise::FractalKind::Fbm;
        es.octaves = scene.erosionOctaves;
        es.footprint = scene.bandLimit ? scene.voxelSize * scene.frequency * scene.erosionFrequency : 0.0;
        mErosion = std::make_unique<noise::Fractal>(scene.noise, es, dims);
    }
}

noise::GridSpec DensityModel::runGrid(const int64_t origin[3], int leaves, bool erosion) const
{
    const Scene& s = mScene;
    const double f = erosion ? s.frequency * s.erosionFrequency : s.frequency;
    const double step = s.voxelSize * f;
    noise::GridSpec g;
    for (int a = 0; a < 3; ++a) {
        const double off = s.offset[size_t(a)] + (erosion ? kErosionOffset[a] : 0.0);
        g.origin[a] = off - (s.wind[size_t(a)] * mTime) * f;
        g.first[a] = origin[a];
        g.step[a] = step;
        g.count[a] = a == 0 ? 8 * leaves : 8;
    }
    g.origin[3] = (s.offset[3] + (erosion ? kErosionOffset[3] : 0.0)) + s.evolutionUsed * mTime;
    g.dims = s.noiseDims();
    return g;
}

double DensityModel::compose(double e, float n, float m) const
{
    double out;
    composeMany(&e, &n, &m, 1, &out);
    return out;
}

void DensityModel::composeMany(const double* e, const float* n, const float* m, size_t count, double* out) const
{
    composeKernel(transferParams(), mErosion != nullptr, e, n, m, count, out);
}

void DensityModel::composeManyKeep(const double* e, const float* n, size_t count, double* out, double* d1) const
{
    composeKeepKernel(transferParams(), e, n, count, out, d1);
}

void DensityModel::composeEroded(const double* d1, const float* m, size_t count, double* out) const
{
    if (!mErosion) throw std::logic_error("composeEroded: the scene has no erosion");
    composeErodedKernel(transferParams(), d1, m, count, out);
}

TransferParams DensityModel::transferParams() const
{
    const Scene& s = mScene;
    const auto k = s.fractal.kind;
    TransferParams c;
    c.signedSum = k == noise::FractalKind::Fbm || k == noise::FractalKind::None;
    c.amplitude = s.amplitude;
    c.coverage = s.coverage;
    c.erosion = s.erosion;
    c.remap0 = s.remap[0];
    c.remap1 = s.remap[1];
    c.scale = s.scale;
    c.contrast = s.contrast;
    return c;
}

double DensityModel::densityBound(double envelopeMax) const
{
    // densityTransfer is non-decreasing in e and n, and erosion only removes density: the bound is
    // the transfer at the largest noise value, without erosion; the margins cover float rounding
    // of the noise and of the envelope.
    const TransferParams c = transferParams();
    const double e = std::min(1.0, envelopeMax + 1e-9);
    return densityTransfer(c, e, mBaseMax * (1.0 + 1e-6) + 1e-6, 0.0, false);
}

double DensityModel::supportEnvelope(double threshold) const
{
    auto passes = [&](double e) { return densityBound(e) > threshold; };
    if (passes(0.0)) return -std::numeric_limits<double>::infinity();
    if (!passes(1.0)) return std::numeric_limits<double>::infinity();
    return leastPassing(passes);
}

double DensityModel::envelopeBound(const double lo[3], const double hi[3]) const
{
    const Scene& s = mScene;
    double c[3];
    double h2 = 0;
    for (int a = 0; a < 3; ++a) {
        c[a] = 0.5 * (lo[a] + hi[a]);
        const double h = 0.5 * (hi[a] - lo[a]);
        h2 += h * h;
    }
    const double sdMin = shapeDistance(s, c) - std::sqrt(h2) * (1.0 + 1e-12) - 1e-12;
    double e = smooth01(-sdMin / s.falloff);
    if (s.heightEnabled) e *= smooth01((hi[2] - s.heightBase) / s.heightWidth);
    const DomainFade fade(s);
    return e * smooth01((fade.distance(c[0], c[1], c[2]) + std::sqrt(h2) * (1.0 + 1e-12) + 1e-12) / fade.width);
}

}  // namespace voxnoise::volumes
