/// @file lattice.glsl  GLSL twin of noise/include/voxnoise/noise/lattice.h: fade, lerp and the lattice split.
//
// The split is done in double, as the spec asks ("for large |p| the split into I and f is done in
// double precision before anything is converted to float"): the lattice coordinate is reduced
// modulo the axis period and the hash's ring while it is still an integer-valued double, and
// only the reduced value (< 2^32) becomes a uint.  So a lattice coordinate never passes through a
// 32-bit float, and the shader splits every |p| < 2^105 exactly as splitAxis() does (beyond
// 2^53 every double is an integer; beyond 2^105 the reduction below is no longer exact).

struct VnAxisSplit {
    uint i0;
    uint i1;
    float f;
};

// Perlin 2002, section 4: s(t) = t^3 (t (6t - 15) + 10), evaluated in the order of fadeQuintic().
float vn_fadeQuintic(float t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

float vn_lerp(float t, float a, float b) { return a + t * (b - a); }

// s'(t) = 30 t^2 (t - 1)^2, the fade's derivative (for the value + gradient twins).
float vn_fadeQuinticDeriv(float t)
{
    float u = t * (t - 1.0);
    return 30.0 * (u * u);
}

// Non-negative remainder of the integer-valued double fl modulo m (1 <= m <= 2^53).  Each step
// fma(-m, q, r) is exact: r, m and q are integers and the true result r - m q is an integer of
// magnitude below 2^53 whenever |r| < 2^105; q is off by at most one, fixed at the end.
double vn_floorMod(double fl, double m)
{
    double r = fl;
    for (int it = 0; it < 4 && abs(r) >= m; ++it) r = fma(-m, floor(r / m), r);
    if (r < 0.0lf) r += m;
    if (r >= m) r -= m;
    return r;
}

// splitAxis(p, period, ring) of lattice.h; period 0 = none.
VnAxisSplit vn_splitAxis(double p, double period, double ring)
{
    VnAxisSplit s;
    double fl = floor(p);
    double f = p - fl;
    // p = -tiny: p - floor(p) rounds to 1; the split is the lattice point fl + 1 with f = 0, as in
    // splitAxis() (its bug fix, tests/noise/test_lattice.cpp).
    if (f >= 1.0lf) {
        f = 0.0lf;
        fl += 1.0lf;
    }
    s.f = float(f);
    if (period != 0.0lf) {
        double a = vn_floorMod(fl, period);
        double b = (a + 1.0lf == period) ? 0.0lf : a + 1.0lf;
        s.i0 = uint(vn_floorMod(a, ring));
        s.i1 = uint(vn_floorMod(b, ring));
    } else {
        double a = vn_floorMod(fl, ring);
        s.i0 = uint(a);
        s.i1 = uint(a + 1.0lf == ring ? 0.0lf : a + 1.0lf);
    }
    return s;
}
