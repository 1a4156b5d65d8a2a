/// @file fill_kernels.h  The fill's leaf loops (vectorised per leaf of 512 voxels, v = 64 x + 8 y + z), volumes-internal.
///
/// Each is written so that GCC vectorises it (lanes kept apart; selects, not branches), compiled
/// for AVX-512, AVX2 and the baseline (target_clones), and gives the bits of the plain loop:
/// max, comparisons and float conversions are exact.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace voxnoise::volumes::detail {

/// Per x slice of a leaf (the 64 voxels v = 64 x + 8 y + z), max(0, the largest e[v]), over
/// every voxel or over those with in[v] set.
void sliceMaxima(const double* e, const uint8_t* in, double out[8]);

/// Bit x set where x slice x of a leaf holds a density above the threshold as a float.
unsigned slicesAbove(const double* d, float threshold);

/// d[v] = eroded[v] where float(d[v]) is above the threshold, for v < count.
void applyErosion(double* d, const double* eroded, float threshold, size_t count);

/// One evalGrid result (a box of the stretch, x-major, z fastest) added into the octave sums, and
/// the per-octave early exit of those voxels at once: what the box's octave add and then
/// stopBelowLimit over its slices did, in the same operations (a voxel's sum is final for the
/// octave once its box is added; a voxel outside every box is dead already).  It also ORs, per x
/// slice lx of the box, the rows (bit y) and columns (bit z) holding a voxel still alive into
/// ym[lx] and zm[lx]: the next octave's box extents, without a scan of the alive flags.
struct PieceAdd {
    double* sum;
    const double* limit;
    uint8_t* alive;
    uint8_t *ym, *zm;                ///< per x slice of the stretch: alive rows, alive columns (ORed)
    int lx0, y0, z0, nbx, nby, nbz;  ///< the box: first x slice of the stretch, first y, z; extents
    double weight, rest;             ///< the octave's weight; the bound of the octaves left + margin
    bool absValue, init;             ///< turbulence (w |v|); the first octave (sum = 0 + w v)
};

/// The octave values @a v of the box @a p added to the sums, the early exit applied; returns how
/// many voxels stopped.
unsigned addPiece(const PieceAdd& p, const float* v);

/// addPiece in AVX-512 (the same bits), where useAddPiece512(); addPiece where this build has none.
unsigned addPiece512(const PieceAdd& p, const float* v);

/// Whether the fill adds the octaves with addPiece512: an AVX-512 CPU, and the noise's batch
/// target an AVX-512 one (so VOXNOISE_DEBUG=simd=AVX2 or setBatchTarget runs the portable add too).
bool useAddPiece512();

/// alive[v] = 1 where voxel v of a leaf is in a slice of @a slices, inside the domain (@a in null:
/// all are) and undecided (its limit below @a bound), else 0; returns how many are alive.
unsigned markUndecided(const double* limit, double bound, const uint8_t* in, unsigned slices, uint8_t* alive);

/// d[v] kept where alive[v], +0 where not (`alive[v] ? d[v] : 0.0`), as a mask of the bits.
void zeroDead(const uint8_t* alive, size_t count, double* d);

/// n[v] = float(sum[v]) where alive, 0 elsewhere (a stale sum is converted, never kept).
void aliveNoise(const double* sum, const uint8_t* alive, size_t count, float* n);

/// Bit x set where x slice x of a leaf's 512 flags (bytes 0 or 1) holds a 1.
inline unsigned slicesHolding(const uint8_t* flags)
{
    unsigned bits = 0;
    for (int x = 0; x < 8; ++x) {
        uint64_t any = 0;
        for (int w = 0; w < 8; ++w) {
            uint64_t word;
            std::memcpy(&word, flags + x * 64 + w * 8, 8);
            any |= word;
        }
        bits |= unsigned(any != 0) << x;
    }
    return bits;
}

inline int lowestSlice(unsigned bits) { return __builtin_ctz(bits); }
inline int highestSlice(unsigned bits) { return 31 - __builtin_clz(bits); }

/// The smallest and largest active value of a leaf (+inf, -inf where none); the active values are
/// above the threshold (no NaN; densities, so no -0), whose extremes are the same in any order.
void activeRange(const float* values, const uint8_t* on, float& lo, float& hi);

/// A leaf's float values (0, the background, where not above the threshold) and its active flags.
void leafValues(const double* d, float threshold, float* values, uint8_t* on);

/// LeafNode::isConstant(min, max, state, tolerance 0) for the values of a leaf whose voxels are
/// all active (the test tools::prune makes), in the same comparisons; tools::prune's tile then gets
/// the leaf's median, which for values that all compare equal is values[0] (active values are above
/// a threshold >= 0, so no -0 / +0 pair).
bool constantLeaf(const float* v);

}  // namespace voxnoise::volumes::detail
