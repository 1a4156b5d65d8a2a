/// @file fractal.cpp  Fractal sums and their validation.
#include <voxnoise/noise/fractal.h>

#include <voxnoise/noise/batch.h>

#include "fractal_grad.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace voxnoise::noise {

const char* toString(FractalKind k)
{
    switch (k) {
        case FractalKind::None: return "none";
        case FractalKind::Fbm: return "fbm";
        case FractalKind::Turbulence: return "turbulence";
        case FractalKind::Ridged: return "ridged";
    }
    return "?";
}

std::optional<FractalKind> parseFractal(const std::string& s)
{
    for (FractalKind k : {FractalKind::None, FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged})
        if (s == toString(k)) return k;
    return std::nullopt;
}

double bandWeight(double x)
{
    if (!(x > 0.25)) return 1.0;  // also x = 0 (no band limit)
    if (x >= 0.5) return 0.0;
    const double t = (0.5 - x) / 0.25;
    return t * t * (3.0 - 2.0 * t);
}

namespace {
void require(bool ok, const std::string& what)
{
    if (!ok) throw std::invalid_argument(what);
}
}  // namespace

void validate(const FractalSpec& s, const NoiseSpec& noise)
{
    auto finite = [](double v) { return std::isfinite(v); };
    require(finite(s.octaves) && s.octaves > 0 && s.octaves <= 64,
            "octaves must be a finite number in (0, 64], got " + std::to_string(s.octaves));
    require(finite(s.lacunarity) && s.lacunarity >= 1.0 && s.lacunarity <= 1024,
            "lacunarity must be finite and in [1, 1024], got " + std::to_string(s.lacunarity));
    require(finite(s.gain) && s.gain > 0 && s.gain <= 4, "gain must be finite and in (0, 4], got " + std::to_string(s.gain));
    require(finite(s.ridgeOffset) && s.ridgeOffset >= 1 && s.ridgeOffset <= 4,
            "ridged offset must be finite and in [1, 4], got " + std::to_string(s.ridgeOffset));
    require(finite(s.ridgeGain) && s.ridgeGain >= 0 && s.ridgeGain <= 16,
            "ridged gain must be finite and in [0, 16], got " + std::to_string(s.ridgeGain));
    require(finite(s.footprint) && s.footprint >= 0, "footprint must be finite and >= 0, got " + std::to_string(s.footprint));
    bool periodic = false;
    for (uint64_t k : noise.period) periodic = periodic || k != 0;
    if (periodic && s.kind != FractalKind::None) {
        require(s.lacunarity == std::floor(s.lacunarity),
                "a periodic axis needs an integer lacunarity (octave i repeats every K L^i), got " +
                    std::to_string(s.lacunarity));
        const int n = int(std::ceil(s.octaves));
        for (uint64_t k : noise.period) {
            if (k == 0) continue;
            require(double(k) * std::pow(s.lacunarity, n - 1) <= 9007199254740992.0,
                    "period x lacunarity^(octaves-1) exceeds 2^53; use fewer octaves or a smaller lacunarity");
        }
    }
}

Fractal::Fractal(const NoiseSpec& noise, const FractalSpec& spec, int dims) : mNoise(noise, dims), mSpec(spec)
{
    validate(spec, noise);
    if (spec.kind == FractalKind::None) {
        mRequested = 1;
        mWeights = {1.0};
        mOctaves.push_back({0, 1.0, 1.0, mNoise.spec().period});
        mBound = 1.0;
        return;
    }
    mRequested = int(std::ceil(spec.octaves));
    const double frac = spec.octaves - std::floor(spec.octaves);
    double norm = 0, freq = 1, amp = 1;
    std::vector<double> raw(static_cast<size_t>(mRequested));
    for (int i = 0; i < mRequested; ++i) {
        const double c = (i == mRequested - 1 && frac > 0) ? frac : 1.0;
        raw[size_t(i)] = c * amp;
        norm += c * amp;
        amp *= spec.gain;
    }
    // Normalise over all requested octaves, before the band limit, so that the band limit only
    // removes detail and the low octaves keep their values at every resolution.
    const double scale = spec.normalize ? 1.0 / norm : 1.0;
    mRidgeNorm = spec.kind == FractalKind::Ridged && spec.normalize ? 1.0 / (spec.ridgeOffset * spec.ridgeOffset) : 1.0;
    for (int i = 0; i < mRequested; ++i) {
        const double b = spec.footprint > 0 ? bandWeight(freq * spec.footprint) : 1.0;
        const double w = raw[size_t(i)] * scale * b;
        mWeights.push_back(w);
        if (w > 0) {
            Octave o{i, freq, w, {}};
            for (int a = 0; a < 4; ++a) {
                const uint64_t k = mNoise.spec().period[size_t(a)];
                o.period[size_t(a)] = k == 0 ? 0 : uint64_t(std::llround(double(k) * freq));
            }
            mOctaves.push_back(o);
            mBound += w;
        }
        freq *= spec.lacunarity;
    }
}

double Fractal::eval(const double* p) const
{
    const int n = dims();
    for (int a = 0; a < n; ++a)
        if (!std::isfinite(p[a])) return 0.0;
    double q[4];
    double sum = 0;
    double prevSignal = 1.0;  // ridged: the first octave is unweighted
    for (const Octave& o : mOctaves) {
        for (int a = 0; a < n; ++a)
            q[a] = octaveCoordinate(p[a], mNoise.spec().period[size_t(a)], o.freq, o.index, a);
        const double v = mNoise.eval(q, o.period.data());
        switch (mSpec.kind) {
            case FractalKind::None:
            case FractalKind::Fbm: sum += o.weight * v; break;
            case FractalKind::Turbulence: sum += o.weight * std::fabs(v); break;
            case FractalKind::Ridged: {
                // Musgrave, "Texturing & Modeling" (3rd ed.), RidgedMultifractal: each octave's
                // ridge is weighted by the previous signal times gain, clamped to [0, 1].
                const double weight = o.index == 0 ? 1.0 : std::clamp(prevSignal * mSpec.ridgeGain, 0.0, 1.0);
                double signal = mSpec.ridgeOffset - std::fabs(v);
                signal *= signal;
                prevSignal = signal;
                sum += o.weight * signal * weight * mRidgeNorm;
                break;
            }
        }
    }
    return sum;
}

double Fractal::evalGrad(const double* p, double* grad) const
{
    const int n = dims();
    for (int a = 0; a < n; ++a) grad[a] = 0.0;
    bool finite = true;
    for (int a = 0; a < n; ++a) finite = finite && std::isfinite(p[a]);
    // A noise without a gradient throws from its first octave's evalGrad; where no octave runs,
    // ask here, so that the refusal does not depend on the point.
    if ((!finite || mOctaves.empty()) && !hasGradient(mNoise.spec(), n)) {
        const double zero[4] = {0, 0, 0, 0};
        double none[4];
        mNoise.evalGrad(zero, none);  // throws with the noise's own reason
    }
    if (!finite) return 0.0;
    double q[4], g[4];
    detail::FractalGradState st;
    for (const Octave& o : mOctaves) {
        for (int a = 0; a < n; ++a)
            q[a] = octaveCoordinate(p[a], mNoise.spec().period[size_t(a)], o.freq, o.index, a);
        const double v = mNoise.evalGrad(q, o.period.data(), g);
        detail::accumulateOctaveGrad(mSpec.kind, mSpec, mRidgeNorm, o.weight, o.freq, o.index == 0, v, g, n, st);
    }
    for (int a = 0; a < n; ++a) grad[a] = st.grad[a];
    return st.sum;
}

void Fractal::evalPoints(const double* pts, size_t n, double* out) const
{
    noise::evalPoints(*this, pts, n, out);  // the batch path (batch.h): the same values as eval
}

}  // namespace voxnoise::noise
