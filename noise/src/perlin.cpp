/// @file perlin.cpp  Perlin 1985 and Perlin 2002 "improved" noise.
#include <voxnoise/noise/perlin.h>

#include <voxnoise/noise/derivative.h>
#include <voxnoise/noise/modified.h>

#include <array>
#include <cmath>

namespace voxnoise::noise {

namespace {

// Ken Perlin, ImprovedNoise.java (2002), the permutation table "p".
constexpr int kPerm[256] = {
    151, 160, 137, 91,  90,  15,  131, 13,  201, 95,  96,  53,  194, 233, 7,   225, 140, 36,  103, 30,  69,  142,
    8,   99,  37,  240, 21,  10,  23,  190, 6,   148, 247, 120, 234, 75,  0,   26,  197, 62,  94,  252, 219, 203,
    117, 35,  11,  32,  57,  177, 33,  88,  237, 149, 56,  87,  174, 20,  125, 136, 171, 168, 68,  175, 74,  165,
    71,  134, 139, 48,  27,  166, 77,  146, 158, 231, 83,  111, 229, 122, 60,  211, 133, 230, 220, 105, 92,  41,
    55,  46,  245, 40,  244, 102, 143, 54,  65,  25,  63,  161, 1,   216, 80,  73,  209, 76,  132, 187, 208, 89,
    18,  169, 200, 196, 135, 130, 116, 188, 159, 86,  164, 100, 109, 198, 173, 186, 3,   64,  52,  217, 226, 250,
    124, 123, 5,   202, 38,  147, 118, 126, 255, 82,  85,  212, 207, 206, 59,  227, 47,  16,  58,  17,  182, 189,
    28,  42,  223, 183, 170, 213, 119, 248, 152, 2,   44,  154, 163, 70,  221, 153, 101, 155, 167, 43,  172, 9,
    129, 22,  39,  253, 19,  98,  108, 110, 79,  113, 224, 232, 178, 185, 112, 104, 218, 246, 97,  228, 251, 34,
    242, 193, 238, 210, 144, 12,  191, 179, 162, 241, 81,  51,  145, 235, 249, 14,  239, 107, 49,  192, 214, 31,
    181, 199, 106, 157, 184, 84,  204, 176, 115, 121, 50,  45,  127, 4,   150, 254, 138, 236, 205, 93,  222, 114,
    67,  29,  24,  72,  243, 141, 128, 195, 78,  66,  215, 61,  156, 180};

struct PermTable {
    int p[512];
    PermTable()
    {
        for (int i = 0; i < 256; ++i) p[i] = p[i + 256] = kPerm[i];
    }
};

const PermTable& permTable()
{
    static const PermTable kTable;
    return kTable;
}

// SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014).
struct SplitMix64 {
    uint64_t state;
    uint64_t next()
    {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (2.0 / 9007199254740992.0) - 1.0; }  // [-1, 1)
};

struct GradTables {
    std::array<double, 256 * 3> g[4];
    GradTables()
    {
        for (int n = 1; n <= 3; ++n) {
            SplitMix64 rng{1985};
            for (int i = 0; i < 256; ++i) {
                double v[3] = {0, 0, 0}, len2 = 0;
                do {
                    len2 = 0;
                    for (int a = 0; a < n; ++a) {
                        v[a] = rng.uniform();
                        len2 += v[a] * v[a];
                    }
                } while (len2 > 1.0 || len2 < 1e-4);
                const double len = std::sqrt(len2);
                for (int a = 0; a < n; ++a) g[n][size_t(i * n + a)] = n == 1 ? (v[0] < 0 ? -1.0 : 1.0) : v[a] / len;
            }
        }
    }
};

const GradTables& gradTables()
{
    static const GradTables kTables;
    return kTables;
}

// Perlin 2002 grad(): the 12 cube-edge directions picked by the low 4 bits.
template <class RealT>
inline RealT grad3(int hash, RealT x, RealT y, RealT z)
{
    const int h = hash & 15;
    const RealT u = h < 8 ? x : y;
    const RealT v = h < 4 ? y : (h == 12 || h == 14 ? x : z);
    return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
}

// ImprovedNoise4D grad(), with case 0 using (x, y, z) as its comment says (the published code
// assigns y, z, w there, which makes case 0 equal to case 3).
template <class RealT>
inline RealT grad4(int hash, RealT x, RealT y, RealT z, RealT w)
{
    const int h = hash & 31;
    RealT a = x, b = y, c = z;
    switch (h >> 3) {
        case 1: a = w; b = x; c = y; break;
        case 2: a = z; b = w; c = x; break;
        case 3: a = y; b = z; c = w; break;
        default: break;
    }
    return ((h & 4) == 0 ? -a : a) + ((h & 2) == 0 ? -b : b) + ((h & 1) == 0 ? -c : c);
}

template <class RealT>
RealT improved3(int X, int Y, int Z, RealT x, RealT y, RealT z)
{
    const int* p = permTable().p;
    const RealT u = fadeQuintic(x), v = fadeQuintic(y), w = fadeQuintic(z);
    const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
    const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
    const RealT one = RealT(1);
    return lerp(w,
                lerp(v, lerp(u, grad3(p[AA], x, y, z), grad3(p[BA], x - one, y, z)),
                     lerp(u, grad3(p[AB], x, y - one, z), grad3(p[BB], x - one, y - one, z))),
                lerp(v, lerp(u, grad3(p[AA + 1], x, y, z - one), grad3(p[BA + 1], x - one, y, z - one)),
                     lerp(u, grad3(p[AB + 1], x, y - one, z - one), grad3(p[BB + 1], x - one, y - one, z - one))));
}

template <class RealT>
RealT improved4(int X, int Y, int Z, int W, RealT x, RealT y, RealT z, RealT w)
{
    const int* p = permTable().p;
    const RealT a = fadeQuintic(x), b = fadeQuintic(y), c = fadeQuintic(z), d = fadeQuintic(w);
    const int A = p[X] + Y, AA = p[A] + Z, AB = p[A + 1] + Z;
    const int B = p[X + 1] + Y, BA = p[B] + Z, BB = p[B + 1] + Z;
    const int AAA = p[AA] + W, AAB = p[AA + 1] + W, ABA = p[AB] + W, ABB = p[AB + 1] + W;
    const int BAA = p[BA] + W, BAB = p[BA + 1] + W, BBA = p[BB] + W, BBB = p[BB + 1] + W;
    const RealT o = RealT(1);
    const RealT x1 = x - o, y1 = y - o, z1 = z - o, w1 = w - o;
    return lerp(d,
                lerp(c,
                     lerp(b, lerp(a, grad4(p[AAA], x, y, z, w), grad4(p[BAA], x1, y, z, w)),
                          lerp(a, grad4(p[ABA], x, y1, z, w), grad4(p[BBA], x1, y1, z, w))),
                     lerp(b, lerp(a, grad4(p[AAB], x, y, z1, w), grad4(p[BAB], x1, y, z1, w)),
                          lerp(a, grad4(p[ABB], x, y1, z1, w), grad4(p[BBB], x1, y1, z1, w)))),
                lerp(c,
                     lerp(b, lerp(a, grad4(p[AAA + 1], x, y, z, w1), grad4(p[BAA + 1], x1, y, z, w1)),
                          lerp(a, grad4(p[ABA + 1], x, y1, z, w1), grad4(p[BBA + 1], x1, y1, z, w1))),
                     lerp(b, lerp(a, grad4(p[AAB + 1], x, y, z1, w1), grad4(p[BAB + 1], x1, y, z1, w1)),
                          lerp(a, grad4(p[ABB + 1], x, y1, z1, w1), grad4(p[BBB + 1], x1, y1, z1, w1)))));
}

/// The gradient of grad3(hash, x, y, z): the edge vector it picks (two axes, signs +-1).
template <class RealT>
inline void grad3Vector(int hash, RealT* g)
{
    const int h = hash & 15;
    g[0] = g[1] = g[2] = RealT(0);
    const int ua = h < 8 ? 0 : 1;
    const int va = h < 4 ? 1 : (h == 12 || h == 14 ? 0 : 2);
    g[ua] = (h & 1) == 0 ? RealT(1) : RealT(-1);
    g[va] = (h & 2) == 0 ? RealT(1) : RealT(-1);
}

/// The gradient of grad4(hash, x, y, z, w): three axes of the 4D edge vector, signs +-1.
template <class RealT>
inline void grad4Vector(int hash, RealT* g)
{
    const int h = hash & 31;
    static constexpr int kAxes[4][3] = {{0, 1, 2}, {3, 0, 1}, {2, 3, 0}, {1, 2, 3}};
    const int* ax = kAxes[h >> 3];
    g[0] = g[1] = g[2] = g[3] = RealT(0);
    g[ax[0]] = (h & 4) == 0 ? RealT(-1) : RealT(1);
    g[ax[1]] = (h & 2) == 0 ? RealT(-1) : RealT(1);
    g[ax[2]] = (h & 1) == 0 ? RealT(-1) : RealT(1);
}

/// improved3/improved4 with the gradient: corner c (bit a = offset on axis a) hashes to
/// p[..p[p[X + o_x] + Y + o_y].. + W + o_w], the reference's AA/AB/BA/.. names, and the corners
/// are blended in the reference's lerp order (x innermost), so the value is the same bits.
template <class RealT, int N>
RealT improvedGradN(const int* I, const RealT* f, RealT* grad)
{
    const int* p = permTable().p;
    RealT s[N], ds[N], f1[N];
    for (int a = 0; a < N; ++a) {
        s[a] = fadeQuintic(f[a]);
        ds[a] = fadeQuinticDeriv(f[a]);
        f1[a] = f[a] - RealT(1);
    }
    Dual<RealT, N> v[1 << N];
    for (int c = 0; c < (1 << N); ++c) {
        int h = p[I[0] + (c & 1)];
        for (int a = 1; a < N; ++a) h = p[h + I[a] + ((c >> a) & 1)];
        RealT d[N];
        for (int a = 0; a < N; ++a) d[a] = ((c >> a) & 1) ? f1[a] : f[a];
        if constexpr (N == 4) {
            v[c].v = grad4(h, d[0], d[1], d[2], d[3]);
            grad4Vector(h, v[c].d);
        } else {
            v[c].v = grad3(h, d[0], d[1], d[2]);
            grad3Vector(h, v[c].d);
        }
    }
    const Dual<RealT, N> r = nestedLerpGrad<RealT, N, N>(v, s, ds);
    for (int a = 0; a < N; ++a) grad[a] = r.d[a];
    return r.v;
}

}  // namespace

const int* perlinPermutation() { return permTable().p; }

const double* perlinGradients(int n) { return gradTables().g[n].data(); }

template <class RealT, int N>
RealT perlin1985(const AxisSplit* split)
{
    static_assert(N >= 1 && N <= 3, "perlin1985 is 1D-3D");
    const int* p = permTable().p;
    const double* g = gradTables().g[N].data();
    RealT f[N], s[N], v[1 << N];
    for (int a = 0; a < N; ++a) {
        f[a] = static_cast<RealT>(split[a].f);
        s[a] = fadeCubic(f[a]);
    }
    for (int c = 0; c < (1 << N); ++c) {
        // hash p[p[p[X] + Y] + Z], X innermost as in Perlin's 1985 code
        int h = 0;
        for (int a = 0; a < N; ++a) {
            const int k = int(((c >> a) & 1) ? split[a].i1 : split[a].i0);
            h = p[(a == 0 ? 0 : h) + k];
        }
        RealT dot = RealT(0);
        for (int a = 0; a < N; ++a) dot = dot + RealT(g[h * N + a]) * (f[a] - RealT((c >> a) & 1));
        v[c] = dot;
    }
    return RealT(2.0 / std::sqrt(double(N))) * detail::nestedLerp<RealT, N>(v, s);
}

template <class RealT, int N>
RealT improvedNoise(const AxisSplit* split)
{
    int I[4] = {0, 0, 0, 0};
    RealT f[4] = {0, 0, 0, 0};
    for (int a = 0; a < N; ++a) {
        I[a] = int(split[a].i0);
        f[a] = static_cast<RealT>(split[a].f);
    }
    if constexpr (N == 4) return improved4<RealT>(I[0], I[1], I[2], I[3], f[0], f[1], f[2], f[3]);
    else return improved3<RealT>(I[0], I[1], I[2], f[0], f[1], f[2]);
}

template <class RealT, int N>
RealT improvedNoiseGrad(const AxisSplit* split, RealT* grad)
{
    int I[4] = {0, 0, 0, 0};
    RealT f[4] = {0, 0, 0, 0};
    for (int a = 0; a < N; ++a) {
        I[a] = int(split[a].i0);
        f[a] = static_cast<RealT>(split[a].f);
    }
    if constexpr (N == 4) {
        return improvedGradN<RealT, 4>(I, f, grad);
    } else {
        RealT g[3];  // 1D and 2D are the 3D noise at y = 0, z = 0: its partials along the first N axes
        const RealT v = improvedGradN<RealT, 3>(I, f, g);
        for (int a = 0; a < N; ++a) grad[a] = g[a];
        return v;
    }
}

template float perlin1985<float, 1>(const AxisSplit*);
template float perlin1985<float, 2>(const AxisSplit*);
template float perlin1985<float, 3>(const AxisSplit*);
template double perlin1985<double, 1>(const AxisSplit*);
template double perlin1985<double, 2>(const AxisSplit*);
template double perlin1985<double, 3>(const AxisSplit*);
template float improvedNoise<float, 1>(const AxisSplit*);
template float improvedNoise<float, 2>(const AxisSplit*);
template float improvedNoise<float, 3>(const AxisSplit*);
template float improvedNoise<float, 4>(const AxisSplit*);
template double improvedNoise<double, 1>(const AxisSplit*);
template double improvedNoise<double, 2>(const AxisSplit*);
template double improvedNoise<double, 3>(const AxisSplit*);
template double improvedNoise<double, 4>(const AxisSplit*);
template float improvedNoiseGrad<float, 1>(const AxisSplit*, float*);
template float improvedNoiseGrad<float, 2>(const AxisSplit*, float*);
template float improvedNoiseGrad<float, 3>(const AxisSplit*, float*);
template float improvedNoiseGrad<float, 4>(const AxisSplit*, float*);
template double improvedNoiseGrad<double, 1>(const AxisSplit*, double*);
template double improvedNoiseGrad<double, 2>(const AxisSplit*, double*);
template double improvedNoiseGrad<double, 3>(const AxisSplit*, double*);
template double improvedNoiseGrad<double, 4>(const AxisSplit*, double*);

}  // namespace voxnoise::noise
