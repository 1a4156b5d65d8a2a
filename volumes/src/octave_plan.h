/// @file octave_plan.h  The noise plan: the base fractal octave by octave with its early exit, and each octave's coordinates split once a frame (volumes-internal).
#pragma once

#include "fill_kernels.h"

#include <voxnoise/noise/batch.h>
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/scene.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace voxnoise::volumes::detail {

/// The base fractal octave by octave, for the per-octave early exit. Where
/// the batch kernels evaluate the noise (modified, direct, float: values in [-1, 1], the point
/// evaluator's as floats) and the sum is an fbm (or none) or a turbulence (a periodic axis too:
/// each octave's noise has the octave's periods, its coordinates the reduction of octaveCoordinate),
/// the fill sums the octaves itself in Fractal::eval's order and arithmetic (sum = 0 + w_0 v_0,
/// then sum + w_i v_i, |v_i| for turbulence, in double; the float of the sum last), which is the
/// value evalGrid of the fractal gives, bit for bit (batch.h's contract: each octave's values are
/// the noise at octaveCoordinate(p), whichever kernel computes them).  After k octaves a voxel
/// whose partial sum plus rest[k], the bound of the octaves left (sum of their weights), plus a
/// margin for rounding (the float of the sum: 2^-24 relative; noiseAtMost's 1e-9) is at most its
/// limit (NoiseLimit: the base noise at or below which its density is at most the threshold)
/// ends below the threshold whatever the rest gives: it is inactive and stops there.
struct OctavePlan {
    struct Octave {
        int index;
        double freq, weight;
    };
    OctavePlan(const DensityModel& m, double threshold);
    /// One axis of one octave over the domain's index range: the octave coordinate of each index
    /// (octaveCoordinate of the grid coordinate, as the fractal's evalGrid forms it), made once a frame.
    struct AxisTable {
        int64_t lo = 0;  ///< index of q[0]
        std::vector<double> q;
    };
    void buildTables(const DensityModel& m, const IndexBox& domain);

    bool enabled = false;
    bool absValue = false;         ///< turbulence: the octaves add w |v|
    bool add512 = useAddPiece512();  ///< the octave adds in AVX-512 (the same bits as addPiece)
    std::vector<Octave> octaves;   ///< those evaluated (weight > 0), in order
    std::vector<double> rest;      ///< rest[k]: the bound of octaves k.. (rest[K] = 0)
    double margin = 0;
    NoiseLimit limit;
    std::vector<std::array<AxisTable, 3>> axes;  ///< per octave
    std::vector<double> qw;                      ///< per octave: the w coordinate (4D)
    /// Per octave, the lattice splits of each axis's coordinates (q, and qw as axis 3), made once
    /// a frame where every assign succeeds (split[k] true): a box is then one evalGridSplit call
    /// over a window of them; where one fails (a coordinate not finite), the point evaluator at the
    /// same coordinates.
    std::vector<std::array<noise::AxisSplits, 4>> splits;
    std::vector<bool> split;
    /// Per octave, the noise with the octave's axis periods (K L^i, as Fractal gives them): a
    /// periodic axis (a loop's w) repeats every K for the whole sum.
    std::vector<std::unique_ptr<noise::Noise>> noises;
    int dims = 3;
};

}  // namespace voxnoise::volumes::detail
