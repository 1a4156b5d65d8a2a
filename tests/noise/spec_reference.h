/// @file spec_reference.h  Independent re-statements of docs/NOISE-SPEC.md formulas, for the tests to compare against.
///
/// Nothing here calls the library's hashes or kernels: each function is written from the spec's
/// text (hash table, chained hash, corner gradients, sum of weight products), in the most direct
/// and slowest form, so that a convention slip in the library (bit order, nesting order, sign,
/// scale, reduction of negative coordinates) shows up as a mismatch.
#pragma once

#include <voxnoise/noise/noise.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace voxnoise::noise::testref {

/// Non-negative k mod m for any signed 64-bit k (spec: "k' = k mod 61 (non-negative)").
inline int64_t posMod(int64_t k, int64_t m)
{
    const int64_t r = k % m;
    return r < 0 ? r + m : r;
}

/// The spec's permutation table P(k), k any integer.
inline int64_t specP(Hash h, int64_t k)
{
    switch (h) {
        case Hash::Bbs61: {
            const int64_t kk = posMod(k, 61);
            return (kk * kk) % 61;
        }
        case Hash::Perm289: {
            const int64_t kk = posMod(k, 289);
            return ((34 * kk + 10) * kk) % 289;
        }
        case Hash::Pcg: {
            const uint32_t v = static_cast<uint32_t>(static_cast<uint64_t>(k));  // two's complement
            const uint32_t state = v * 747796405u + 2891336453u;
            const uint32_t word = ((state >> ((state >> 28) + 4)) ^ state) * 277803737u;
            return int64_t(((word >> 22) ^ word) >> 16);
        }
    }
    return -1;
}

/// R, the range of P.
inline int64_t specRange(Hash h)
{
    switch (h) {
        case Hash::Bbs61: return 61;
        case Hash::Perm289: return 289;
        case Hash::Pcg: return 65536;
    }
    return -1;
}

/// H_n(K) = P(K0 + P(K1 + ... P(K_{n-1}))), last axis innermost.  For pcg the sums "wrap as
/// uint32", which is what specP's cast of the 64-bit sum does.
inline int64_t specH(Hash h, const int64_t* K, int n)
{
    int64_t v = specP(h, K[n - 1]);
    for (int a = n - 2; a >= 0; --a) v = specP(h, K[a] + v);
    return v;
}

inline double specFade(double t) { return t * t * t * (t * (6 * t - 15) + 10); }

/// Lattice cell and fraction of one coordinate (|p| < 2^52 here) and the corner coordinate
/// reduced by the axis period K ("reduced modulo K before hashing"; K = 0: none).
struct Cell {
    int64_t I[4];
    double f[4];
};
inline Cell specCell(const double* p, int n)
{
    Cell c{};
    for (int a = 0; a < n; ++a) {
        const double fl = std::floor(p[a]);
        c.I[a] = static_cast<int64_t>(fl);
        c.f[a] = p[a] - fl;
    }
    return c;
}
inline int64_t reduceCorner(int64_t k, uint64_t period) { return period == 0 ? k : posMod(k, int64_t(period)); }

/// modified_n(p) = (2/n) sum_C prod_a (o_a ? s(f_a) : 1 - s(f_a)) * sum_a g_a(C)(f_a - o_a),
/// g_a = +1 if bit a of H_n(C) is set, else -1 (spec "Modified noise", "Value").
inline double specModified(Hash h, const double* p, int n, const std::array<uint64_t, 4>& period = {})
{
    const Cell c = specCell(p, n);
    double sum = 0;
    for (int corner = 0; corner < (1 << n); ++corner) {
        int64_t K[4];
        double w = 1, dot = 0;
        for (int a = 0; a < n; ++a) {
            const int o = (corner >> a) & 1;
            K[a] = reduceCorner(c.I[a] + o, period[size_t(a)]);
            const double s = specFade(c.f[a]);
            w *= o ? s : 1 - s;
        }
        const int64_t hv = specH(h, K, n);
        for (int a = 0; a < n; ++a) {
            const int o = (corner >> a) & 1;
            const double g = ((hv >> a) & 1) ? 1.0 : -1.0;
            dot += g * (c.f[a] - o);
        }
        sum += w * dot;
    }
    return 2.0 / n * sum;
}

/// value noise: lattice values 2 H / (R - 1) - 1, blended multilinearly with t (linear) or s(t).
inline double specValue(Hash h, bool cubic, const double* p, int n, const std::array<uint64_t, 4>& period = {})
{
    const Cell c = specCell(p, n);
    double sum = 0;
    for (int corner = 0; corner < (1 << n); ++corner) {
        int64_t K[4];
        double w = 1;
        for (int a = 0; a < n; ++a) {
            const int o = (corner >> a) & 1;
            K[a] = reduceCorner(c.I[a] + o, period[size_t(a)]);
            const double s = cubic ? specFade(c.f[a]) : c.f[a];
            w *= o ? s : 1 - s;
        }
        sum += w * (2.0 * double(specH(h, K, n)) / double(specRange(h) - 1) - 1.0);
    }
    return sum;
}

/// A noise evaluator in one line.
inline Noise makeNoise(Variant v, int dims, Hash h = Hash::Bbs61, Precision prec = Precision::Double,
                       Mode m = Mode::Direct, std::array<uint64_t, 4> period = {}, int tableRes = 16)
{
    NoiseSpec s;
    s.variant = v;
    s.hash = h;
    s.precision = prec;
    s.mode = m;
    s.period = period;
    s.tableRes = tableRes;
    return Noise(s, dims);
}

/// Every hash of the registry (hash.h), for the tests that cover every hash.
inline const std::vector<Hash> kAllHashes = hashList();
constexpr Precision kBothPrecisions[] = {Precision::Double, Precision::Float};

}  // namespace voxnoise::noise::testref
