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

// kOctaveOffset of fractal.h: o_i = i * kOctaveOffset.
const double vn_kOctaveOffset[4] = double[4](0.6180339887498949lf, 0.7182818284590452lf, 0.1415926535897932lf,
                                             0.4142135623730951lf);

double vn_fractal(dvec4 p, int n)
{
    for (int a = 0; a < n; ++a)
        if (isnan(p[a]) || isinf(p[a])) return 0.0lf;
    double sum = 0.0lf;
    double prevSignal = 1.0lf;
    for (int o = 0; o < vn_octaveCount; ++o) {
        dvec4 q = dvec4(0.0lf);
        for (int a = 0; a < n; ++a) q[a] = p[a] * vn_octaveFreq[o] + double(vn_octaveIndex[o]) * vn_kOctaveOffset[a];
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
