/// @file modified.glsl  GLSL twin of noise/include/voxnoise/noise/modified.h: Olano's modified noise, direct, by rows and tabulated.
//
// Same canonical evaluation order as the C++ (modified.h, top comment): fractions f_a, fades s_a;
// per corner the hash, then dot = sum over a = 0..n-1 in order; corners blended by nested lerps,
// axis 0 innermost.  Needs hash.glsl and lattice.glsl before it.
//
// VN_MODE 0: computed in the shader (vn_modifiedRawDirect).
// VN_MODE 1: tabulated (vn_modifiedRawTable): the spec's 2D (T, Gz, Gw) table as an RGBA32F
//            texture with GL_REPEAT and GL_LINEAR; 3D from two lookups, 4D from four.
// VN_MODE 2: by x rows (vn_modifiedRawRows, modifiedRawRows): the direct sum in another order.

// Test hook only (tests/gpu): a "wrong hash bit", flipping bit VN_TEST_FLIP_HASH_BIT of every
// corner hash before its gradient signs are read, which the cross-check must catch.
uint vn_testHash(uint h)
{
#ifdef VN_TEST_FLIP_HASH_BIT
    return h ^ (1u << uint(VN_TEST_FLIP_HASH_BIT));
#else
    return h;
#endif
}

// detail::signedTerm: +d if bit `bit` of h is set, else -d.
float vn_signedTerm(uint h, int bit, float d) { return ((h >> uint(bit)) & 1u) != 0u ? d : -d; }

// raw_n from the 2^n corner gradients (modifiedRawDirect), n = 1..4.
// The fractions f_a, f_a - 1 and fades of the n axes, as the C++ kernels form them.
void vn_fractions(VnAxisSplit s[4], int n, out float f[4], out float g[4], out float w[4])
{
    for (int a = 0; a < 4; ++a) {
        f[a] = a < n ? s[a].f : 0.0;
        g[a] = f[a] - 1.0;
        w[a] = vn_fadeQuintic(f[a]);
    }
}

float vn_modifiedRawDirect(VnAxisSplit s[4], int n)
{
    float f[4];
    float g[4];
    float w[4];
    float v[16];
    vn_fractions(s, n, f, g, w);
    for (int c = 0; c < (1 << n); ++c) {
        uint k[4];
        for (int a = 0; a < n; ++a) k[a] = ((c >> a) & 1) != 0 ? s[a].i1 : s[a].i0;
        uint h = vn_testHash(vn_chainHash(k, n));
        float dot = vn_signedTerm(h, 0, f[0] - float((c >> 0) & 1));
        for (int a = 1; a < n; ++a) dot = dot + vn_signedTerm(h, a, f[a] - float((c >> a) & 1));
        v[c] = dot;
    }
    // detail::nestedLerp: axis 0 innermost.
    int count = 1 << n;
    for (int a = 0; a < n; ++a) {
        count >>= 1;
        for (int j = 0; j < count; ++j) v[j] = vn_lerp(w[a], v[2 * j], v[2 * j + 1]);
    }
    return v[0];
}

#if VN_MODE == 2
// raw_n by x rows (modifiedRawRows), n = 2..4: on each x face o the nested lerps (y innermost) of
// the x gradient signs (G_o) and of the corners' other terms (R_o), then
// lerp(s_x, f_x G_0 + R_0, (f_x - 1) G_1 + R_1), products and adds rounded apart.
float vn_modifiedRawRows(VnAxisSplit s[4], int n)
{
    float f[4];
    float g[4];
    float w[4];
    vn_fractions(s, n, f, g, w);
    float face[4];  // G_0, R_0, G_1, R_1
    int terms = 1 << (n - 1);
    for (int o = 0; o < 2; ++o) {
        float gx[8];
        float r[8];
        for (int t = 0; t < terms; ++t) {
            int c = o | (t << 1);
            uint k[4];
            for (int a = 0; a < n; ++a) k[a] = ((c >> a) & 1) != 0 ? s[a].i1 : s[a].i0;
            uint h = vn_testHash(vn_chainHash(k, n));
            gx[t] = (h & 1u) != 0u ? 1.0 : -1.0;
            float d = vn_signedTerm(h, 1, ((c >> 1) & 1) != 0 ? g[1] : f[1]);
            for (int a = 2; a < n; ++a) d = d + vn_signedTerm(h, a, ((c >> a) & 1) != 0 ? g[a] : f[a]);
            r[t] = d;
        }
        int count = terms;
        for (int a = 1; a < n; ++a) {
            count >>= 1;
            for (int j = 0; j < count; ++j) {
                gx[j] = vn_lerp(w[a], gx[2 * j], gx[2 * j + 1]);
                r[j] = vn_lerp(w[a], r[2 * j], r[2 * j + 1]);
            }
        }
        face[2 * o] = gx[0];
        face[2 * o + 1] = r[0];
    }
    float a0 = f[0] * face[0] + face[1];
    float a1 = g[0] * face[2] + face[3];
    return vn_lerp(w[0], a0, a1);
}
#endif

#if VN_MODE == 1
// The table: W x W texels, W = R r, texel (i, j) = (T, Gz, Gw) at ((i + 0.5) / r, (j + 0.5) / r)
// (ModifiedTable in modified.h, uploaded unchanged by gpu/src/gpu_noise.cpp).
uniform sampler2D vn_table;
uniform int vn_tableRes;  // r

// sampleTable(): GL_LINEAR at texture coordinate s = (X r + f r) / W on each axis, so that the
// sampler's own u = s W - 0.5 is the spec's u = x r - 0.5.  The lattice coordinate X is reduced
// modulo the period R as an integer and multiplied by r BEFORE it becomes a float, so the integer
// part of the texel coordinate is exact (< W <= 2^16) for any |x|; only f r is rounded, and the sum
// then carries float's 24 bits at magnitude W (the texel position is good to W 2^-24 texels).
vec3 vn_sampleTable(uint xi, uint yi, float fx, float fy)
{
    uint R = uint(VN_RING);
    uint r = uint(vn_tableRes);
    float W = float(R * r);
    vec2 st = vec2(float((xi % R) * r) + fx * float(r), float((yi % R) * r) + fy * float(r)) / W;
    return textureLod(vn_table, st, 0.0).rgb;
}

// detail::factoredRaw3 with lookup(zc) = sampleTable(x, y + P(zc)): the offset goes to the integer row.
float vn_tableRaw3(uint xi, uint yi, float fx, float fy, uint z0, uint z1, float fz, float sz, out float gw3)
{
    vec3 a = vn_sampleTable(xi, yi + vn_perm(z0), fx, fy);
    vec3 b = vn_sampleTable(xi, yi + vn_perm(z1), fx, fy);
    gw3 = vn_lerp(sz, a.z, b.z);
    return vn_lerp(sz, a.x + fz * a.y, b.x + (fz - 1.0) * b.y);
}

// modifiedRawTable, n = 2..4.
float vn_modifiedRawTable(VnAxisSplit s[4], int n)
{
    float f[4];
    float w[4];
    for (int a = 0; a < n; ++a) {
        f[a] = s[a].f;
        w[a] = vn_fadeQuintic(f[a]);
    }
    uint xi = s[0].i0, yi = s[1].i0;
    if (n == 2) return vn_sampleTable(xi, yi, f[0], f[1]).x;
    float gwa, gwb;
    if (n == 3) return vn_tableRaw3(xi, yi, f[0], f[1], s[2].i0, s[2].i1, f[2], w[2], gwa);
    // detail::factoredRaw4
    uint pw0 = vn_perm(s[3].i0), pw1 = vn_perm(s[3].i1);
    float ra = vn_tableRaw3(xi, yi, f[0], f[1], s[2].i0 + pw0, s[2].i1 + pw0, f[2], w[2], gwa);
    float rb = vn_tableRaw3(xi, yi, f[0], f[1], s[2].i0 + pw1, s[2].i1 + pw1, f[2], w[2], gwb);
    return vn_lerp(w[3], ra + f[3] * gwa, rb + (f[3] - 1.0) * gwb);
}
#endif

// 2 / n as the float that RealT(2) / RealT(n) rounds to (2/3 is 0x3f2aaaab).
float vn_scale(int n)
{
    if (n == 1) return 2.0;
    if (n == 2) return 1.0;
    if (n == 3) return uintBitsToFloat(0x3f2aaaabu);
    return 0.5;
}

// modified_n(p) = (2 / n) raw_n(p) with axis periods (0 = none); n = 1..4 (table: 2..4).
// A non-finite coordinate gives 0, as Noise::eval does.
float vn_modified(dvec4 p, dvec4 period, int n)
{
    VnAxisSplit s[4];
    for (int a = 0; a < n; ++a) {
        if (isnan(p[a]) || isinf(p[a])) return 0.0;
        s[a] = vn_splitAxis(p[a], period[a], VN_RING);
    }
#if VN_MODE == 1
    float raw = vn_modifiedRawTable(s, n);
#elif VN_MODE == 2
    float raw = vn_modifiedRawRows(s, n);
#else
    float raw = vn_modifiedRawDirect(s, n);
#endif
    return vn_scale(n) * raw;
}

// The names of the C++ twins' dimensions, without periods.
float vn_modified1(double p) { return vn_modified(dvec4(p, 0.0lf, 0.0lf, 0.0lf), dvec4(0.0lf), 1); }
float vn_modified2(dvec2 p) { return vn_modified(dvec4(p, 0.0lf, 0.0lf), dvec4(0.0lf), 2); }
float vn_modified3(dvec3 p) { return vn_modified(dvec4(p, 0.0lf), dvec4(0.0lf), 3); }
float vn_modified4(dvec4 p) { return vn_modified(p, dvec4(0.0lf), 4); }

// ---- Value and gradient in one call , direct mode only ----
//
// The value is computed by exactly the operations of vn_modifiedRawDirect (same dots, same nested
// lerps, same order), so it has the value-only path's bits; the gradient rides along.  Each corner
// carries its value dot_c and its gradient, the hash's signs (+1 or -1 per axis: d dot_c / d f_a).
// A lerp along axis a, L = v0 + s(f_a) (v1 - v0), has the partials
//     dL/df_b = g0_b + s(f_a) (g1_b - g0_b)   +   [b == a] s'(f_a) (v1 - v0),
// so the nested lerp of the values and the nested lerp of the gradients run side by side.  Since
// f_a = p_a - floor(p_a), d/dp_a = d/df_a inside a cell, and the quintic fade (s' = s'' = 0 at the
// lattice) makes value and gradient continuous across cells.
//
// Table mode has no gradient twin: the GL_LINEAR interpolant of the (T, Gz, Gw) texture is
// bilinear per texel, so its x and y derivatives are piecewise constant with a jump at every texel
// edge (a staircase with O(1/r) error, first order), and the table stores no dT/dx, dT/dy channels
// that a smooth derivative could be read from.  GpuNoise::evalPointsGrad refuses table mode.
#if VN_MODE == 0
float vn_modifiedRawDirectGrad(VnAxisSplit s[4], int n, out vec4 grad)
{
    float f[4];
    float w[4];
    float dw[4];
    float v[16];
    vec4 g[16];
    for (int a = 0; a < n; ++a) {
        f[a] = s[a].f;
        w[a] = vn_fadeQuintic(f[a]);
        dw[a] = vn_fadeQuinticDeriv(f[a]);
    }
    for (int c = 0; c < (1 << n); ++c) {
        uint k[4];
        for (int a = 0; a < n; ++a) k[a] = ((c >> a) & 1) != 0 ? s[a].i1 : s[a].i0;
        uint h = vn_testHash(vn_chainHash(k, n));
        float dot = vn_signedTerm(h, 0, f[0] - float((c >> 0) & 1));
        for (int a = 1; a < n; ++a) dot = dot + vn_signedTerm(h, a, f[a] - float((c >> a) & 1));
        v[c] = dot;
        vec4 gc = vec4(0.0);
        for (int a = 0; a < n; ++a) gc[a] = vn_signedTerm(h, a, 1.0);
        g[c] = gc;
    }
    int count = 1 << n;
    for (int a = 0; a < n; ++a) {
        count >>= 1;
        for (int j = 0; j < count; ++j) {
            float v0 = v[2 * j], v1 = v[2 * j + 1];
            vec4 g0 = g[2 * j], g1 = g[2 * j + 1];
            vec4 gj = g0 + w[a] * (g1 - g0);
            gj[a] = gj[a] + dw[a] * (v1 - v0);
            g[j] = gj;
            v[j] = vn_lerp(w[a], v0, v1);
        }
    }
    grad = g[0];
    return v[0];
}

// vn_modified's value and its gradient d/dp_a (a < n; the other components 0).  A non-finite
// coordinate gives value 0 and gradient 0, as the value path does.
float vn_modifiedGrad(dvec4 p, dvec4 period, int n, out vec4 grad)
{
    grad = vec4(0.0);
    VnAxisSplit s[4];
    for (int a = 0; a < n; ++a) {
        if (isnan(p[a]) || isinf(p[a])) return 0.0;
        s[a] = vn_splitAxis(p[a], period[a], VN_RING);
    }
    vec4 g;
    float raw = vn_modifiedRawDirectGrad(s, n, g);
    float k = vn_scale(n);
    grad = k * g;
    return k * raw;
}

// Without periods, under the names of the value twins: value in .x, gradient in .y (1D), .yz (2D),
// .yzw (3D); 4D returns the value and writes the vec4 gradient to @a grad.
vec2 vn_modifiedGrad1(double p)
{
    vec4 g;
    float v = vn_modifiedGrad(dvec4(p, 0.0lf, 0.0lf, 0.0lf), dvec4(0.0lf), 1, g);
    return vec2(v, g.x);
}
vec3 vn_modifiedGrad2(dvec2 p)
{
    vec4 g;
    float v = vn_modifiedGrad(dvec4(p, 0.0lf, 0.0lf), dvec4(0.0lf), 2, g);
    return vec3(v, g.xy);
}
vec4 vn_modifiedGrad3(dvec3 p)
{
    vec4 g;
    float v = vn_modifiedGrad(dvec4(p, 0.0lf), dvec4(0.0lf), 3, g);
    return vec4(v, g.xyz);
}
float vn_modifiedGrad4(dvec4 p, out vec4 grad) { return vn_modifiedGrad(p, dvec4(0.0lf), 4, grad); }
#endif
