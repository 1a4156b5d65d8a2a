/// @file fractal.glsl  GLSL twin of noise/src/fractal.cpp (Fractal::eval): fbm, turbulence and ridged over vn_modified.
//
// The octave table (frequency, weight after normalisation and band limit, index, periods) is
// computed on the CPU by gpu/src/gpu_noise.cpp exactly as the Fractal constructor does, and the
// sum runs in double in the same order, so the only float arithmetic is inside vn_modified.

#define VN_MAX_OCTAVES 64
uniform int vn_octaveCount;
uniform double vn_octaveFreq[VN_MAX_OCTAVES];
uniform double vn_octaveWeight[VN_MAX_OCTAVES];
uniform int vn_octaveIndex[VN_MAX_OCTAVES];
uniform dvec4 vn_octavePeriod[VN_MAX_OCTAVES];
uniform int vn_fractalKind;  // 0 none / fbm, 1 turbulence, 2 ridged
uniform double vn_ridgeOffset;
uniform double vn_ridgeGain;
uniform double vn_ridgeNorm;

// kOctaveOffset of fractal.h (o_i = i * kOctaveOffset), set from the C++ constant: a GLSL double
// literal is not parsed exactly by Mesa 22.3 (measured: last-bit differences in q).
uniform dvec4 vn_kOctaveOffset;
uniform dvec4 vn_basePeriod;  // K per axis of the noise (0 = none), before the octaves scale it

// std::fmod(p, K) for an integer K >= 1: each step fma(-K, trunc(r / K), r) is exact (the true
// result is an integer when ulp(r) >= 1 and a multiple of ulp(r) below |r| otherwise), and the
// quotient is off by at most a few units, so a few steps and a sign fix give the exact remainder.
double vn_fmod(double p, double K)
{
    double r = p;
    for (int it = 0; it < 6 && abs(r) >= K; ++it) r = fma(-K, trunc(r / K), r);
    if (p > 0.0lf && r < 0.0lf) r += K;
    if (p < 0.0lf && r > 0.0lf) r -= K;
    return r;
}

// octaveCoordinate() of fractal.h: p reduced modulo the axis period K first (exact), so that p and
// p + K give the same bits, then L^i p + o_i.
double vn_octaveCoordinate(double p, double period, double freq, int index, int axis)
{
    if (period != 0.0lf) {
        p = vn_fmod(p, period);
        if (p < 0.0lf) {
            p += period;
            if (p >= period) p = 0.0lf;  // -tiny + K rounds to K: the same lattice point as 0
        }
    }
    return p * freq + double(index) * vn_kOctaveOffset[axis];
}

double vn_fractal(dvec4 p, int n)
{
    for (int a = 0; a < n; ++a)
        if (isnan(p[a]) || isinf(p[a])) return 0.0lf;
    double sum = 0.0lf;
    double prevSignal = 1.0lf;
    for (int o = 0; o < vn_octaveCount; ++o) {
        dvec4 q = dvec4(0.0lf);
        for (int a = 0; a < n; ++a)
            q[a] = vn_octaveCoordinate(p[a], vn_basePeriod[a], vn_octaveFreq[o], vn_octaveIndex[o], a);
        double v = double(vn_modified(q, vn_octavePeriod[o], n));
        if (vn_fractalKind == 0) {
            sum += vn_octaveWeight[o] * v;
        } else if (vn_fractalKind == 1) {
            sum += vn_octaveWeight[o] * abs(v);
        } else {
            // Musgrave's RidgedMultifractal as in fractal.cpp.
            double weight = vn_octaveIndex[o] == 0 ? 1.0lf : clamp(prevSignal * vn_ridgeGain, 0.0lf, 1.0lf);
            double signal = vn_ridgeOffset - abs(v);
            signal *= signal;
            prevSignal = signal;
            sum += vn_octaveWeight[o] * signal * weight * vn_ridgeNorm;
        }
    }
    return sum;
}

// fBm under the name of its C++ twin (the octave table decides fbm, turbulence or ridged).
double vn_fbm(dvec4 p, int n) { return vn_fractal(p, n); }

#if VN_MODE == 0
// vn_fractal's value and its gradient d/dp (components a < n), by the chain rule: octave i samples
// q = L^i p + o_i (the period reduction of vn_octaveCoordinate shifts p by whole periods, so
// dq/dp = L^i), hence d(octave)/dp = L^i grad modified(q).  The value is vn_fractal's, operation for
// operation in double; the gradient sum runs in double too.
//   fbm:        sum w v                    -> sum w L^i g
//   turbulence: sum w |v|                  -> sum w sign(v) L^i g   (sign(0) = 0: the kink of |v|)
//   ridged:     sum w s(v) m norm, s = (offset - |v|)^2, m = clamp(gain s_prev, 0, 1) (1 at octave 0)
//               -> sum w norm (ds m + s dm), ds = -2 (offset - |v|) sign(v) L^i g,
//                  dm = gain ds_prev inside the clamp's open interval, else 0.
double vn_fractalGrad(dvec4 p, int n, out dvec4 grad)
{
    grad = dvec4(0.0lf);
    for (int a = 0; a < n; ++a)
        if (isnan(p[a]) || isinf(p[a])) return 0.0lf;
    double sum = 0.0lf;
    dvec4 gsum = dvec4(0.0lf);
    double prevSignal = 1.0lf;
    dvec4 prevSignalGrad = dvec4(0.0lf);
    for (int o = 0; o < vn_octaveCount; ++o) {
        dvec4 q = dvec4(0.0lf);
        for (int a = 0; a < n; ++a)
            q[a] = vn_octaveCoordinate(p[a], vn_basePeriod[a], vn_octaveFreq[o], vn_octaveIndex[o], a);
        vec4 gq;
        double v = double(vn_modifiedGrad(q, vn_octavePeriod[o], n, gq));
        dvec4 gv = dvec4(gq) * vn_octaveFreq[o];
        if (vn_fractalKind == 0) {
            sum += vn_octaveWeight[o] * v;
            gsum += vn_octaveWeight[o] * gv;
        } else if (vn_fractalKind == 1) {
            sum += vn_octaveWeight[o] * abs(v);
            gsum += vn_octaveWeight[o] * sign(v) * gv;
        } else {
            double gained = prevSignal * vn_ridgeGain;
            double weight = vn_octaveIndex[o] == 0 ? 1.0lf : clamp(gained, 0.0lf, 1.0lf);
            dvec4 weightGrad = (vn_octaveIndex[o] != 0 && gained > 0.0lf && gained < 1.0lf)
                                   ? vn_ridgeGain * prevSignalGrad
                                   : dvec4(0.0lf);
            double base = vn_ridgeOffset - abs(v);
            double signal = base;
            signal *= signal;
            dvec4 signalGrad = (-2.0lf * base * sign(v)) * gv;
            prevSignal = signal;
            prevSignalGrad = signalGrad;
            sum += vn_octaveWeight[o] * signal * weight * vn_ridgeNorm;
            gsum += (vn_octaveWeight[o] * vn_ridgeNorm) * (signalGrad * weight + signal * weightGrad);
        }
    }
    grad = gsum;
    return sum;
}
#endif
