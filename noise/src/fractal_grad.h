/// @file fractal_grad.h  One octave's term of a fractal sum with its gradient (Fractal::evalGrad and the batch path share it).
///
/// The value steps are Fractal::eval's (fractal.cpp), operation for operation, so that the sum is
/// the same bits; the gradient follows by the chain rule, octave i sampling noise at
/// q = L^i p + o_i (dq/dp = L^i, also on a periodic axis, whose exact fmod has slope 1).
/// Kinks, where a one-sided derivative has to be chosen:
///  - |n| at n = 0 (turbulence, ridged): the derivative of the branch +n, d|n| = dn for n >= 0
///    (n = -0 included), -dn for n < 0;
///  - ridged's weight clamp(g prev, 0, 1): g d prev strictly inside (0, 1), 0 at and beyond both ends.
#pragma once

#include <voxnoise/noise/fractal.h>

#include <algorithm>
#include <cmath>

namespace voxnoise::noise::detail {

struct FractalGradState {
    double sum = 0;
    double grad[4] = {0, 0, 0, 0};
    double prevSignal = 1.0;  ///< ridged: the first octave is unweighted
    double prevGrad[4] = {0, 0, 0, 0};
};

/// Adds octave (weight @a w, frequency @a freq, index 0 when @a first) of noise value @a v with
/// gradient @a g (d n / d q, @a n axes) to @a st.
inline void accumulateOctaveGrad(FractalKind kind, const FractalSpec& spec, double ridgeNorm, double w, double freq,
                                 bool first, double v, const double* g, int n, FractalGradState& st)
{
    switch (kind) {
        case FractalKind::None:
        case FractalKind::Fbm:
            st.sum += w * v;
            for (int a = 0; a < n; ++a) st.grad[a] += w * (freq * g[a]);
            break;
        case FractalKind::Turbulence: {
            st.sum += w * std::fabs(v);
            const double sign = v < 0 ? -1.0 : 1.0;
            for (int a = 0; a < n; ++a) st.grad[a] += w * (sign * (freq * g[a]));
            break;
        }
        case FractalKind::Ridged: {
            const double x = st.prevSignal * spec.ridgeGain;
            const double weight = first ? 1.0 : std::clamp(x, 0.0, 1.0);
            const bool weightMoves = !first && x > 0.0 && x < 1.0;
            const double r = spec.ridgeOffset - std::fabs(v);
            double signal = r;
            signal *= signal;
            const double sign = v < 0 ? -1.0 : 1.0;
            for (int a = 0; a < n; ++a) {
                // signal = r^2, r = offset - |n|: d signal = -2 r d|n|.
                const double dSignal = -2.0 * r * (sign * (freq * g[a]));
                const double dWeight = weightMoves ? spec.ridgeGain * st.prevGrad[a] : 0.0;
                st.grad[a] += w * (dSignal * weight + signal * dWeight) * ridgeNorm;
                st.prevGrad[a] = dSignal;
            }
            st.prevSignal = signal;
            st.sum += w * signal * weight * ridgeNorm;
            break;
        }
    }
}

}  // namespace voxnoise::noise::detail
