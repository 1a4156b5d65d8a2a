/// @file test_modified.cpp  Tests of modified.h: spec spot values, the spec's formula, factored == direct,
/// range, zeros, continuity, periodicity and the table mode (GL_LINEAR rule, r^-2 convergence).
#include <voxnoise/noise/modified.h>
#include <voxnoise/noise/noise.h>

#include "properties.h"
#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>

using namespace voxnoise::noise;
using namespace voxnoise::noise::testref;

namespace {

double evalAt(Hash h, Mode m, Precision prec, std::vector<double> p)
{
    return makeNoise(Variant::Modified, int(p.size()), h, prec, m).eval(p.data());
}

struct SpotRow {
    Hash h;
    double v[4];
};
// docs/NOISE-SPEC.md, "Golden values of modified_n in double precision", at (0.3, 1.7, -2.2, 5.5).
const SpotRow kSpot[] = {
    {Hash::Bbs61, {-0.730464, -0.10918793087999998, -0.1231272597196118, 0.3527657683727874}},
    {Hash::Perm289, {-0.2738399999999999, -0.03723312095999991, -0.21164623011409947, -0.11040312820085771}},
    {Hash::Pcg, {0.730464, -0.53938512096, 0.18683778150133792, -0.24629028311485443}},
};
const std::vector<double> kSpotPoint = {0.3, 1.7, -2.2, 5.5};

std::vector<double> prefix(const std::vector<double>& p, int n) { return std::vector<double>(p.begin(), p.begin() + n); }

/// Modes that exist in @a n dimensions for @a h (spec: factored 3D/4D, table 2D-4D with periodic hashes).
std::vector<Mode> modesFor(Hash h, int n)
{
    std::vector<Mode> m = {Mode::Direct};
    if (n >= 3) m.push_back(Mode::Factored);
    if (n >= 2 && hashInfo(h).periodic()) m.push_back(Mode::Table);
    if (n >= 2) m.push_back(Mode::Rows);
    return m;
}

std::string label(Hash h, int n, Mode m, Precision p)
{
    std::ostringstream s;
    s << toString(h) << " " << n << "D " << toString(m) << " " << toString(p);
    return s.str();
}

}  // namespace

TEST(Modified, SpecSpotValuesDouble)
{
    for (const SpotRow& r : kSpot)
        for (int n = 1; n <= 4; ++n)
            EXPECT_NEAR(evalAt(r.h, Mode::Direct, Precision::Double, prefix(kSpotPoint, n)), r.v[n - 1], 1e-12)
                << toString(r.h) << " " << n << "D";
}

TEST(Modified, SpecSpotValuesFloatAndFactored)
{
    for (const SpotRow& r : kSpot)
        for (int n = 1; n <= 4; ++n) {
            EXPECT_NEAR(evalAt(r.h, Mode::Direct, Precision::Float, prefix(kSpotPoint, n)), r.v[n - 1], 2e-6)
                << toString(r.h) << " " << n << "D";
            if (n >= 3) {
                EXPECT_NEAR(evalAt(r.h, Mode::Factored, Precision::Double, prefix(kSpotPoint, n)), r.v[n - 1], 1e-12);
                EXPECT_NEAR(evalAt(r.h, Mode::Factored, Precision::Float, prefix(kSpotPoint, n)), r.v[n - 1], 2e-6);
            }
            if (n >= 2) {
                EXPECT_NEAR(evalAt(r.h, Mode::Rows, Precision::Double, prefix(kSpotPoint, n)), r.v[n - 1], 1e-12);
                EXPECT_NEAR(evalAt(r.h, Mode::Rows, Precision::Float, prefix(kSpotPoint, n)), r.v[n - 1], 2e-6);
            }
        }
}

// The library against the spec's sum of weight products written out in spec_reference.h (its own
// hash, its own reduction of negative and periodic coordinates).
TEST(Modified, DirectEqualsTheSpecFormula)
{
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1e4, 1e4);
    const std::array<uint64_t, 4> periods[] = {{}, {5, 0, 7, 48}, {1, 3, 0, 2}};
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n)
            for (const auto& period : periods) {
                std::array<uint64_t, 4> per{};
                for (int a = 0; a < n; ++a) per[size_t(a)] = period[size_t(a)];
                const Noise d = makeNoise(Variant::Modified, n, h, Precision::Double, Mode::Direct, per);
                const Noise f = makeNoise(Variant::Modified, n, h, Precision::Float, Mode::Direct, per);
                // Mode rows (2D-4D), the same function in another order: as close to the formula.
                const Noise r = makeNoise(Variant::Modified, n, h, Precision::Float, n >= 2 ? Mode::Rows : Mode::Direct, per);
                double worstD = 0, worstF = 0, worstR = 0;
                for (int i = 0; i < 4000; ++i) {
                    const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                    const double ref = specModified(h, p, n, per);
                    worstD = std::max(worstD, std::fabs(d.eval(p) - ref));
                    worstF = std::max(worstF, std::fabs(f.eval(p) - ref));
                    worstR = std::max(worstR, std::fabs(r.eval(p) - ref));
                }
                EXPECT_LE(worstR, 5e-6) << toString(h) << " " << n << "D rows period " << period[0];
                EXPECT_LE(worstD, 1e-12) << toString(h) << " " << n << "D period " << period[0];
                // Float against the exact formula (not float against float as in the spec's 2e-6):
                // f itself is rounded to float (3e-8 for f < 1) and |slope| <= 9.5, plus a dozen float
                // roundings in the kernel; measured worst 2.1e-6 (1D, where values reach 1).
                EXPECT_LE(worstF, 5e-6) << toString(h) << " " << n << "D period " << period[0];
            }
}

namespace {

/// Mode @a m against mode direct at 1e5 random points: the largest difference, how many values
/// differ, and @a m's range.
struct Agreement {
    double worst = 0, lo = 0, hi = 0;
    int differ = 0;
};

Agreement againstDirect(Mode m, Hash h, int n, Precision prec, uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1e4, 1e4);
    const Noise direct = makeNoise(Variant::Modified, n, h, prec, Mode::Direct);
    const Noise other = makeNoise(Variant::Modified, n, h, prec, m);
    Agreement r;
    for (int i = 0; i < 100000; ++i) {
        const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
        const double a = direct.eval(p), b = other.eval(p);
        r.worst = std::max(r.worst, std::fabs(a - b));
        r.differ += a != b ? 1 : 0;
        r.lo = std::min(r.lo, b);
        r.hi = std::max(r.hi, b);
    }
    return r;
}

}  // namespace

TEST(Modified, FactoredEqualsDirect)
{
    for (Hash h : kAllHashes)
        for (int n = 3; n <= 4; ++n)
            for (Precision prec : kBothPrecisions) {
                const Agreement a = againstDirect(Mode::Factored, h, n, prec, 7);
                EXPECT_LE(a.worst, prec == Precision::Double ? 1e-12 : 2e-6) << label(h, n, Mode::Factored, prec);
                RecordProperty("factored_vs_direct_" + label(h, n, Mode::Factored, prec), std::to_string(a.worst));
            }
}

// Mode rows is the direct function summed in another order (modified.h, modifiedRawRows): the
// spec's factored tolerances against direct, and other last bits (a reordering that changed
// nothing would be a sign that the rows path is not taken).  In float it also stays in [-1, 1]
// (the cloud fill's per-octave early exit bounds each octave by its weight).
TEST(Modified, RowsEqualsDirect)
{
    for (Hash h : kAllHashes)
        for (int n = 2; n <= 4; ++n)
            for (Precision prec : kBothPrecisions) {
                const Agreement a = againstDirect(Mode::Rows, h, n, prec, 8);
                const std::string what = label(h, n, Mode::Rows, prec);
                EXPECT_LE(a.worst, prec == Precision::Double ? 1e-12 : 2e-6) << what;
                EXPECT_GT(a.differ, 0) << what;
                EXPECT_GE(a.lo, -1.0) << what;
                EXPECT_LE(a.hi, 1.0) << what;
                char buf[100];
                std::snprintf(buf, sizeof buf, "max %.3e, %d of 100000 differ, range %.9f %.9f", a.worst, a.differ, a.lo, a.hi);
                RecordProperty("rows_vs_direct_" + what, buf);
            }
}

// Range: the spec's bound |raw_n| <= n/2.  1e6 random samples per hash and dimension, double path;
// the extremes are printed and recorded as test properties.
TEST(Modified, RangeWithinMinusOneOne)
{
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n) {
            const Noise noise = makeNoise(Variant::Modified, n, h, Precision::Double);
            double lo = 0, hi = 0;
            for (int i = 0; i < 1000000; ++i) {
                const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                const double v = noise.eval(p);
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
            EXPECT_GE(lo, -1.0) << toString(h) << " " << n << "D";
            EXPECT_LE(hi, 1.0) << toString(h) << " " << n << "D";
            // A range far inside [-1, 1] would mean a wrong scale (the spec's 2/n).
            EXPECT_LT(lo, -0.5) << toString(h) << " " << n << "D";
            EXPECT_GT(hi, 0.5) << toString(h) << " " << n << "D";
            // The float path too (fewer samples): rounding must not push it past the bound.
            const Noise fl = makeNoise(Variant::Modified, n, h, Precision::Float);
            double flo = 0, fhi = 0;
            for (int i = 0; i < 200000; ++i) {
                double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                if (n == 1) p[0] = std::floor(p[0]) + 0.5;  // 1D reaches +-1 exactly at cell centres
                const double v = fl.eval(p);
                flo = std::min(flo, v);
                fhi = std::max(fhi, v);
            }
            EXPECT_GE(flo, -1.0) << toString(h) << " " << n << "D float";
            EXPECT_LE(fhi, 1.0) << toString(h) << " " << n << "D float";
            char buf[200];
            std::snprintf(buf, sizeof buf, "modified %s %dD over 1e6 samples: min %.9f max %.9f (float, 2e5: %.9f %.9f)",
                          toString(h), n, lo, hi, flo, fhi);
            std::printf("%s\n", buf);
            RecordProperty(std::string("range_") + toString(h) + "_" + std::to_string(n) + "d", buf);
        }
}

TEST(Modified, ZeroAtLatticePoints)
{
    std::mt19937_64 rng(13);
    std::uniform_int_distribution<int64_t> u(-1000000, 1000000);
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n)
            for (Mode m : {Mode::Direct, Mode::Factored, Mode::Rows})
                for (Precision prec : kBothPrecisions) {
                    if (m != Mode::Direct && n < modeMinDims(m)) continue;
                    const Noise noise = makeNoise(Variant::Modified, n, h, prec, m);
                    for (int i = 0; i < 2000; ++i) {
                        double p[4];
                        for (double& c : p) c = double(u(rng));
                        if (i == 0)
                            for (double& c : p) c = 1e15;
                        ASSERT_EQ(noise.eval(p), 0.0) << label(h, n, m, prec) << " at " << p[0];
                    }
                }
}

// Analytic bounds (modified_n = (2/n) raw_n, |dot| <= n, |s'| <= 15/8, |s''| <= 5.78):
// |d modified / dx_a| <= (2/n)(15/8 * 2n + 1) <= 9.5 and |d^2 modified / dx_a^2| <=
// (2/n)(5.78 * 2n + 2 * 15/8 * 2) <= 38.  With h = 2^-20: value mismatch <= h^2 * 38 = 3.5e-11,
// slope mismatch <= 3h * 38 + 4 * 1e-15 / h = 1.1e-4.  A wrong corner or gradient at a face gives O(0.1).
// Measured: value <= 7e-16 and slope <= 6e-10 (rounding only: s'' vanishes at the faces).
TEST(Modified, ContinuousValueAndSlopeAcrossCellFaces)
{
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n)
            for (Mode m : modesFor(h, n)) {
                const Noise noise = makeNoise(Variant::Modified, n, h, Precision::Double, m, {}, 8);
                const FaceJumps j = faceJumps(noise, probeFaces(), 40, 100 + n);
                EXPECT_LE(j.value, 4e-11) << label(h, n, m, Precision::Double);
                // The table is bilinear between texels, so its slope is continuous only across the
                // z and w faces; its value continuity is what the GPU texture gives.
                if (m != Mode::Table) {
                    EXPECT_LE(j.slope, 1.2e-4) << label(h, n, m, Precision::Double);
                }
                std::printf("face jumps %s: value %.3e slope %.3e\n", label(h, n, m, Precision::Double).c_str(), j.value, j.slope);
                RecordProperty("face_jumps_" + label(h, n, m, Precision::Double),
                               std::to_string(j.value) + " " + std::to_string(j.slope));
            }
}

namespace {

/// Exact dyadic points, so that p + K is exact and the only difference is the lattice shift.
double dyadic(std::mt19937_64& rng) { return double(int64_t(rng() % 204800) - 102400) / 1024.0; }

}  // namespace

// bbs61 repeats every 61 and perm289 every 289 on every axis, bit for bit, in every mode.
TEST(Modified, PeriodicHashesAreExactlyPeriodic)
{
    std::mt19937_64 rng(14);
    for (Hash h : hashList(true))
        for (int n = 1; n <= 4; ++n)
            for (Mode m : modesFor(h, n))
                for (Precision prec : kBothPrecisions) {
                    const Noise noise = makeNoise(Variant::Modified, n, h, prec, m, {}, 4);
                    const double K = double(hashPeriod(h));
                    for (int a = 0; a < n; ++a)
                        for (int i = 0; i < 300; ++i) {
                            double p[4], q[4], r[4];
                            for (int b = 0; b < 4; ++b) p[b] = q[b] = r[b] = dyadic(rng);
                            q[a] += K;
                            r[a] -= 3 * K;
                            const double v = noise.eval(p);
                            ASSERT_EQ(v, noise.eval(q)) << label(h, n, m, prec) << " axis " << a;
                            ASSERT_EQ(v, noise.eval(r)) << label(h, n, m, prec) << " axis " << a;
                        }
                }
    // Control: the check can fail; pcg has no period 61.
    const Noise pcg = makeNoise(Variant::Modified, 3, Hash::Pcg);
    int differ = 0;
    for (int i = 0; i < 100; ++i) {
        double p[3] = {dyadic(rng), dyadic(rng), dyadic(rng)}, q[3] = {p[0] + 61, p[1], p[2]};
        differ += pcg.eval(p) != pcg.eval(q);
    }
    EXPECT_GT(differ, 90);
}

// An integer period K on an axis makes that axis exactly periodic (spec "Periodic time"),
// whatever the hash; here 5 on x and 48 on w, also 3 on y and 7 on z.
TEST(Modified, AxisPeriodsAreExact)
{
    std::mt19937_64 rng(15);
    const std::array<uint64_t, 4> periodSets[] = {{5, 0, 0, 48}, {0, 3, 7, 0}, {5, 3, 7, 48}};
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n)
            for (const auto& set : periodSets)
                for (Mode m : modesFor(h, n))
                    for (Precision prec : kBothPrecisions) {
                        std::array<uint64_t, 4> period{};
                        bool any = false;
                        for (int a = 0; a < n; ++a) {
                            period[size_t(a)] = set[size_t(a)];
                            any = any || set[size_t(a)] != 0;
                        }
                        if (!any) continue;
                        if (m == Mode::Table && (period[0] || period[1])) continue;  // refused by validate()
                        const Noise noise = makeNoise(Variant::Modified, n, h, prec, m, period, 4);
                        for (int a = 0; a < n; ++a) {
                            if (period[size_t(a)] == 0) continue;
                            const double K = double(period[size_t(a)]);
                            for (int i = 0; i < 200; ++i) {
                                double p[4], q[4], r[4];
                                for (int b = 0; b < 4; ++b) p[b] = q[b] = r[b] = dyadic(rng);
                                q[a] += K;
                                r[a] += 1000 * K;
                                const double v = noise.eval(p);
                                ASSERT_EQ(v, noise.eval(q)) << label(h, n, m, prec) << " axis " << a << " K " << K;
                                ASSERT_EQ(v, noise.eval(r)) << label(h, n, m, prec) << " axis " << a << " K " << K;
                            }
                        }
                    }
    // Control: without the period, pcg 4D is not periodic with 48 on w.
    const Noise plain = makeNoise(Variant::Modified, 4, Hash::Pcg);
    int differ = 0;
    for (int i = 0; i < 100; ++i) {
        double p[4] = {dyadic(rng), dyadic(rng), dyadic(rng), dyadic(rng)}, q[4] = {p[0], p[1], p[2], p[3] + 48};
        differ += plain.eval(p) != plain.eval(q);
    }
    EXPECT_GT(differ, 90);
}

// The table sample is the spec's GL_LINEAR / GL_REPEAT rule: u = x r - 0.5, i0 = floor(u),
// t = u - i0, indices mod W, bilinear blend of texels holding T at ((i + 0.5)/r, (j + 0.5)/r).
// Emulated here from 2D direct values (raw_2 = modified_2 since 2/n = 1), rounded to float as
// the texture stores them.  1e-7 allows a texel to round to the neighbouring float.
TEST(Modified, TableFollowsTheGlLinearRule)
{
    std::mt19937_64 rng(16);
    std::uniform_real_distribution<double> u(-500, 500);
    for (Hash h : hashList(true))
        for (int r : {1, 3, 4}) {
            const Noise direct = makeNoise(Variant::Modified, 2, h, Precision::Double);
            const Noise table = makeNoise(Variant::Modified, 2, h, Precision::Double, Mode::Table, {}, r);
            const int64_t W = int64_t(hashPeriod(h)) * r;
            auto texel = [&](int64_t i, int64_t j) {
                i = posMod(i, W);
                j = posMod(j, W);
                const double q[2] = {(double(i) + 0.5) / r, (double(j) + 0.5) / r};
                return double(float(direct.eval(q)));
            };
            double worst = 0;
            for (int k = 0; k < 3000; ++k) {
                double p[2] = {u(rng), u(rng)};
                if (k < 4) p[0] = p[1] = (k - 2) * 0.5 / r;  // texel centres and edges at the wrap
                const double ux = p[0] * r - 0.5, uy = p[1] * r - 0.5;
                const double ix = std::floor(ux), iy = std::floor(uy), tx = ux - ix, ty = uy - iy;
                const int64_t i0 = int64_t(ix), j0 = int64_t(iy);
                const double ref = (1 - ty) * ((1 - tx) * texel(i0, j0) + tx * texel(i0 + 1, j0)) +
                                   ty * ((1 - tx) * texel(i0, j0 + 1) + tx * texel(i0 + 1, j0 + 1));
                worst = std::max(worst, std::fabs(table.eval(p) - ref));
            }
            EXPECT_LE(worst, 1e-7) << toString(h) << " r=" << r;
        }
}

namespace {

struct TableError {
    double max = 0, rms = 0;
};

TableError tableError(Hash h, int n, int r, int samples)
{
    const Noise direct = makeNoise(Variant::Modified, n, h, Precision::Double);
    const Noise table = makeNoise(Variant::Modified, n, h, Precision::Double, Mode::Table, {}, r);
    std::mt19937_64 rng(17);  // the same points for every r
    std::uniform_real_distribution<double> u(-200, 200);
    TableError e;
    for (int i = 0; i < samples; ++i) {
        const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
        const double d = std::fabs(table.eval(p) - direct.eval(p));
        e.max = std::max(e.max, d);
        e.rms += d * d;
    }
    e.rms = std::sqrt(e.rms / samples);
    return e;
}

/// Least-squares slope of log(err) against log(r).
double logLogSlope(const std::vector<double>& r, const std::vector<double>& err)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double m = double(r.size());
    for (size_t i = 0; i < r.size(); ++i) {
        const double x = std::log(r[i]), y = std::log(err[i]);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

}  // namespace

// Bilinear interpolation of a smooth function has error (h^2/8) max|f''| per axis with h = 1/r,
// so the table's error against direct should fall as r^-2: slope -2 on a log-log plot, a factor 4
// per doubling of r.  Bounds: slope in [-2.3, -1.7] and every step ratio > 3 (measured: see the
// printed figures; the float texels add 6e-8, far below the 1e-4 error at r = 32).
TEST(Modified, TableErrorShrinksLikeRMinus2)
{
    const std::vector<double> rs = {4, 8, 16, 32};
    for (int n : {2, 3, 4}) {
        std::vector<double> maxErr, rmsErr;
        for (double r : rs) {
            const TableError e = tableError(Hash::Bbs61, n, int(r), 20000);
            maxErr.push_back(e.max);
            rmsErr.push_back(e.rms);
        }
        const double sMax = logLogSlope(rs, maxErr), sRms = logLogSlope(rs, rmsErr);
        std::printf("table error bbs61 %dD: ", n);
        for (size_t i = 0; i < rs.size(); ++i) std::printf("r=%g max %.3e rms %.3e; ", rs[i], maxErr[i], rmsErr[i]);
        std::printf("slope max %.3f rms %.3f\n", sMax, sRms);
        RecordProperty("table_slope_bbs61_" + std::to_string(n) + "d", std::to_string(sMax) + " " + std::to_string(sRms));
        EXPECT_GE(sRms, -2.3) << n << "D";
        EXPECT_LE(sRms, -1.7) << n << "D";
        EXPECT_GE(sMax, -2.5) << n << "D";
        EXPECT_LE(sMax, -1.5) << n << "D";
        for (size_t i = 1; i < rs.size(); ++i) {
            EXPECT_GT(rmsErr[i - 1] / rmsErr[i], 3.0) << n << "D r=" << rs[i];
            EXPECT_GT(maxErr[i - 1] / maxErr[i], 2.5) << n << "D r=" << rs[i];
        }
    }
    // perm289 at r = 2, 4, 8 (its table is 289 r texels wide: r = 32 would take 1.4 GB).
    std::vector<double> rms;
    for (int r : {2, 4, 8}) rms.push_back(tableError(Hash::Perm289, 3, r, 20000).rms);
    std::printf("table error perm289 3D rms: r=2 %.3e r=4 %.3e r=8 %.3e\n", rms[0], rms[1], rms[2]);
    EXPECT_GT(rms[0] / rms[1], 2.5);  // r = 2 is coarse: the h^2 term is not yet dominant
    EXPECT_GT(rms[1] / rms[2], 3.0);
}

namespace {

template <class RealT, class HashT, int N>
void expectSharedEqualsDirect(std::mt19937_64& rng)
{
    std::uniform_int_distribution<uint64_t> cell(0, HashT::kRing - 1);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    for (int i = 0; i < 4000; ++i) {
        AxisSplit s[N];
        for (int a = 0; a < N; ++a) {
            const uint64_t c = cell(rng);
            s[a].i0 = uint32_t(c);
            s[a].i1 = uint32_t((c + 1) % HashT::kRing);
            // Fractions in [0, 1), with 0 and values next to 1 among them.
            s[a].f = i % 13 == 0 ? 0.0 : (i % 17 == 0 ? std::nextafter(1.0, 0.0) : frac(rng));
        }
        const RealT want = modifiedRawDirect<RealT, HashT, N>(s);
        const RealT got = modifiedRawDirectShared<RealT, HashT, N>(s);
        ASSERT_EQ(std::memcmp(&want, &got, sizeof want), 0)
            << HashT::kName << " " << N << "d, sizeof " << sizeof(RealT) << ": " << double(want) << " vs " << double(got);
    }
}

template <class HashT>
void expectSharedEqualsDirectAllDims(std::mt19937_64& rng)
{
    expectSharedEqualsDirect<float, HashT, 1>(rng);
    expectSharedEqualsDirect<float, HashT, 2>(rng);
    expectSharedEqualsDirect<float, HashT, 3>(rng);
    expectSharedEqualsDirect<float, HashT, 4>(rng);
    expectSharedEqualsDirect<double, HashT, 3>(rng);
    expectSharedEqualsDirect<double, HashT, 4>(rng);
}

}  // namespace

TEST(Modified, SharedChainEqualsDirectBitForBit)
{
    std::mt19937_64 rng(2026);
    forEachHash([&](auto h) { expectSharedEqualsDirectAllDims<decltype(h)>(rng); });
    // The table holds P itself for every chain sum (k < 2 ring).
    for (uint32_t k = 0; k < 2 * HashBbs61::kRing; ++k) EXPECT_EQ(detail::permChain<HashBbs61>(k), HashBbs61::perm(k));
    for (uint32_t k = 0; k < 2 * HashPerm289::kRing; ++k)
        EXPECT_EQ(detail::permChain<HashPerm289>(k), HashPerm289::perm(k));
}

namespace {

/// modified_n (bbs61, float) from the layers: splitAxis per axis, modifiedRawDirect (chainHash per
/// corner), float(2/n) times raw; 0 for a non-finite coordinate.
template <int N>
double referenceBbs61Float(const double* p, const uint64_t* period)
{
    for (int a = 0; a < N; ++a)
        if (!std::isfinite(p[a])) return 0.0;
    AxisSplit s[N];
    for (int a = 0; a < N; ++a) s[a] = splitAxis(p[a], period[a], HashBbs61::kRing);
    return double(float(2.0f / float(N)) * modifiedRawDirect<float, HashBbs61, N>(s));
}

/// Coordinates at the bounds of the default spec's fast scalar 3D path (noise.cpp,
/// modified3Bbs61Sse2): |p| < 2^30 with floor in int32 and floor(p) mod 61 in double.
std::vector<double> fastPathEdgeCoordinates()
{
    const double b = 1073741824.0;  // 2^30
    std::vector<double> r = {0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 1e-300, -1e-300, 4.9e-324, -4.9e-324,
                             -std::ldexp(1.0, -53), -std::ldexp(1.0, -54), -std::ldexp(1.0, -60),
                             std::nextafter(1.0, 0.0), -std::nextafter(1.0, 0.0), std::nextafter(-1.0, 0.0),
                             b, -b, std::nextafter(b, 0.0), std::nextafter(-b, 0.0), std::nextafter(b, 1e300),
                             std::nextafter(-b, -1e300), b - 0.5, -b + 0.5, b + 0.5, -b - 0.5, 2.0 * b, -2.0 * b,
                             4.0 * b, -4.0 * b, 1e300, -1e300, std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()};
    // Every residue mod 61 at both ends of the range and around 0, on and off the lattice.
    for (int k = 0; k < 2 * 61 + 2; ++k)
        for (double off : {0.0, 0.375, 0.9999999999}) {
            r.push_back(b - 1.0 - k + off);
            r.push_back(-b + k + off);
            r.push_back(double(k - 61) + off);
        }
    // The multiples of 61 nearest the bounds (61 * 17602324 = 1073741764 < 2^30 < 61 * 17602325).
    for (double m : {61.0 * 17602324, -61.0 * 17602324, 61.0 * 17602325, -61.0 * 17602325})
        for (double d : {-1.0, 0.0, 1.0}) {
            r.push_back(m + d);
            r.push_back(m + d + 0.5);
            r.push_back(std::nextafter(m + d, 0.0));
        }
    return r;
}

}  // namespace

namespace {

template <int N>
void expectFastPathEqualsLayers()
{
    const Noise noise(NoiseSpec{}, N);  // modified, bbs61, direct, float: the fast paths' spec
    const std::vector<double> coords = fastPathEdgeCoordinates();
    std::mt19937_64 rng(61 + N);
    std::uniform_int_distribution<size_t> pick(0, coords.size() - 1);
    std::uniform_real_distribution<double> u(-256.0, 256.0);
    const uint64_t none[4] = {0, 0, 0, 0};
    const uint64_t periods[4][4] = {{0, 0, 5, 0}, {7, 0, 0, 0}, {0, 122, 0, 0}, {0, 0, 0, 3}};
    int checked = 0;
    auto expectSame = [&](const double* p) {
        const double want = referenceBbs61Float<N>(p, none), got = noise.eval(p);
        ASSERT_EQ(std::memcmp(&want, &got, sizeof want), 0)
            << N << "D (" << p[0] << ", " << p[1] << ", " << p[2] << ", " << p[N - 1] << "): " << want << " vs " << got;
        // With axis periods the kernel must leave the fast path: the periodic reference.
        const uint64_t* per = periods[checked % N];
        const double wantP = referenceBbs61Float<N>(p, per), gotP = noise.eval(p, per);
        ASSERT_EQ(std::memcmp(&wantP, &gotP, sizeof wantP), 0)
            << N << "D periodic (" << p[0] << ", " << p[1] << ", " << p[2] << ", " << p[N - 1] << "): " << wantP
            << " vs " << gotP;
        ++checked;
    };
    // Each edge coordinate on each axis, the others ordinary; then random mixes of edges.
    for (double c : coords)
        for (int a = 0; a < N; ++a) {
            double p[N];
            for (double& x : p) x = u(rng);
            p[a] = c;
            expectSame(p);
        }
    for (int i = 0; i < 20000; ++i) {
        double p[N];
        for (double& x : p) x = (i % 4 == 3) ? u(rng) : coords[pick(rng)];
        expectSame(p);
    }
    // -0 on one or more axes at lattice points, where the result is a signed zero: f = p - floor(p)
    // is +0 for p = -0 as for +0, and so must the result's sign be.
    for (int mask = 1; mask < (1 << N); ++mask)
        for (int k = -61; k <= 61; k += (N == 3 ? 1 : 2))
            for (int m = -61; m <= 61; m += (N == 3 ? 1 : 2)) {
                const double lat[4] = {double(k), double(m), double(k + m), double(k - m)};
                double p[N];
                for (int a = 0; a < N; ++a) p[a] = ((mask >> a) & 1) ? -0.0 : lat[a];
                expectSame(p);
            }
    EXPECT_GT(checked, 40000);
}

}  // namespace

TEST(Modified, ScalarBbs61FastPathAtItsBounds)
{
    expectFastPathEqualsLayers<3>();
    expectFastPathEqualsLayers<4>();
}
