/// @file fractal.h  fBm, turbulence and Musgrave's ridged multifractal over any registered noise, with a band limit.
#pragma once

#include <voxnoise/noise/noise.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace voxnoise::noise {

enum class FractalKind { None, Fbm, Turbulence, Ridged };

const char* toString(FractalKind k);
std::optional<FractalKind> parseFractal(const std::string& s);  ///< "none", "fbm", "turbulence", "ridged"

struct FractalSpec {
    FractalKind kind = FractalKind::Fbm;
    double octaves = 6.0;       ///< may be fractional: the last octave is weighted by frac(octaves)
    double lacunarity = 2.0;    ///< L
    double gain = 0.5;          ///< a
    double ridgeOffset = 1.0;   ///< Musgrave's offset (ridged only)
    double ridgeGain = 2.0;     ///< Musgrave's gain on the previous signal (ridged only)
    bool normalize = true;      ///< divide by sum c_i a^i (ridged: times offset^2)
    double footprint = 0.0;     ///< h, one voxel in noise units; 0 = no band limit
};

/// Per-octave offset o_i = i * kOctaveOffset, in noise units of octave i.  Irrational steps
/// (golden ratio, e, pi, sqrt 2 fractional parts, scaled) keep the lattices of different octaves
/// from lining up at the origin, where gradient noise is zero.
constexpr double kOctaveOffset[4] = {0.6180339887498949, 0.7182818284590452, 0.1415926535897932, 0.4142135623730951};

/// The coordinate at which octave @a index (frequency @a freq = L^i) samples axis @a axis:
/// L^i p + o_i, where on a periodic axis (base period @a period = K, 0 = none) p is first reduced
/// into [0, K) by an exact fmod.  Bug fix (tests/noise/test_fractal.cpp,
/// Fractal.PeriodicAxisStaysExactlyPeriodic): without the reduction, p L^i + o_i rounds differently
/// for p and p + K (their magnitudes differ), so the sum was periodic only to ~1e-16, not bit for
/// bit.  The reduction does not change the value in exact arithmetic: L^i m K is a multiple of
/// the octave's period K L^i (integer L).  Every evaluator of Fractal (batch.h too) must use this.
inline double octaveCoordinate(double p, uint64_t period, double freq, int index, int axis)
{
    if (period != 0) {
        const double K = static_cast<double>(period);
        p = std::fmod(p, K);  // exact
        if (p < 0) {
            p += K;
            if (p >= K) p = 0;  // -tiny + K rounds to K: the same lattice point as 0
        }
    }
    return p * freq + double(index) * kOctaveOffset[axis];
}

/// Band-limit weight of an octave whose voxel footprint in its own lattice units is x = L^i h:
/// 1 for x <= 1/4, 0 for x >= 1/2 (above Nyquist: left out), smoothstep in between.
double bandWeight(double x);

/// Throws std::invalid_argument with a user-facing message for non-finite or out-of-range values.
void validate(const FractalSpec& spec, const NoiseSpec& noise);

/// A fractal sum of one noise; octave i evaluates noise at L^i p + o_i with the axis periods
/// scaled to K L^i (exact only for integer L, which validate() enforces when a period is set),
/// so that a periodic axis stays periodic with period K for the whole sum.
class Fractal {
public:
    Fractal(const NoiseSpec& noise, const FractalSpec& spec, int dims);

    double eval(const double* p) const;
    /// The value and its gradient: returns exactly eval(p) and writes the dims() partial
    /// derivatives d value / d p_a into @a grad (the chain rule over the octaves, freq L^i; at the
    /// kinks of |n| the derivative of +n is taken, see noise/src/fractal_grad.h).  Throws
    /// std::invalid_argument where the noise has no gradient (hasGradient()).
    double evalGrad(const double* p, double* grad) const;
    void evalPoints(const double* pts, size_t n, double* out) const;

    int dims() const { return mNoise.dims(); }
    const FractalSpec& spec() const { return mSpec; }
    const Noise& noise() const { return mNoise; }

    /// Octaves actually evaluated (weight > 0 after the fractional count and the band limit).
    int octavesEvaluated() const { return int(mOctaves.size()); }
    /// Octaves N = ceil(octaves) before the band limit.
    int octavesRequested() const { return mRequested; }
    /// The weight c_i a^i b_i / norm of octave i (i < octavesRequested()).
    double octaveWeight(int i) const { return mWeights[size_t(i)]; }
    /// Sum of |weights|: |eval| <= amplitudeBound() * max|noise| for fbm (1 when normalised).
    double amplitudeBound() const { return mBound; }

private:
    struct Octave {
        int index;
        double freq, weight;
        std::array<uint64_t, 4> period;
    };
    Noise mNoise;
    FractalSpec mSpec;
    int mRequested = 0;
    std::vector<double> mWeights;
    std::vector<Octave> mOctaves;
    double mBound = 0;
    double mRidgeNorm = 1;
};

}  // namespace voxnoise::noise
