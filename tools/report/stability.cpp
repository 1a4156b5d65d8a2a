/// @file stability.cpp  The stiff and extreme cases of `voxnoise report stability`.
///
/// Every row measures its value here, on this run; nothing below is a stored expected result.
/// The thresholds are properties stated by the spec (docs/NOISE-SPEC.md) or bounds
/// derived in the comment next to them.
#include "stability.h"

#include "report_io.h"

#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>

#ifdef VOXNOISE_HAVE_GPU
#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/gpu_noise.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <sstream>

namespace voxnoise::report {

namespace {

using noise::Fractal;
using noise::FractalKind;
using noise::FractalSpec;
using noise::Hash;
using noise::Mode;
using noise::Noise;
using noise::NoiseSpec;
using noise::Precision;
using noise::Variant;

NoiseSpec spec(Variant v, Hash h, Precision p, std::array<uint64_t, 4> period = {})
{
    NoiseSpec s;
    s.variant = v;
    s.hash = h;
    s.precision = p;
    s.period = period;
    return s;
}

NoiseSpec modified(Hash h, Precision p, std::array<uint64_t, 4> period = {})
{
    return spec(Variant::Modified, h, p, period);
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

double ulp(double x) { return std::nextafter(std::fabs(x), HUGE_VAL) - std::fabs(x); }

double floatUlp(double x)
{
    const float f = float(std::fabs(x));
    return double(std::nextafter(f, HUGE_VALF)) - double(f);
}

std::string pow10Name(int e) { return "1e" + std::to_string(e); }

StabilityRow row(std::string id, std::string property, std::string value, bool pass)
{
    return {std::move(id), std::move(property), std::move(value), pass};
}

// ---------------------------------------------------------------- coordinates

/// The spec's float tolerance (factored vs direct, float: 2e-6): float kernels after a split in double.
constexpr double kFloatTol = 2e-6;
/// "Usable": below a quarter of one 8-bit level of the [-1, 1] range (2/255/4 = 2e-3), rounded down.
constexpr double kUsable = 1e-3;

struct MagnitudeErrors {
    double floatPath = 0, floatStored = 0;
    bool finite = true;
};

/// ±M + [0, 16)^3, the float path and a float-stored point, both against the double path.
MagnitudeErrors magnitudeErrors(double M, int dims, uint64_t seed)
{
    const Noise d(modified(Hash::Bbs61, Precision::Double), dims), f(modified(Hash::Bbs61, Precision::Float), dims);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 16.0);
    MagnitudeErrors e;
    for (int i = 0; i < 2048; ++i) {
        const double sgn = (i & 1) ? -1.0 : 1.0;
        double p[4], pf[4];
        for (int a = 0; a < dims; ++a) {
            p[a] = sgn * (M + u(rng));
            pf[a] = double(float(p[a]));
        }
        const double ref = d.eval(p), vf = f.eval(p), vs = d.eval(pf);
        e.finite = e.finite && std::isfinite(ref) && std::isfinite(vf) && std::isfinite(vs);
        e.floatPath = std::max(e.floatPath, std::fabs(vf - ref));
        e.floatStored = std::max(e.floatStored, std::fabs(vs - ref));
    }
    return e;
}

std::vector<StabilityRow> coordsFloatPath(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    for (int e = 3; e <= 15; ++e) {
        const MagnitudeErrors m = magnitudeErrors(std::pow(10.0, e), 3, uint64_t(e));
        rows.push_back(row("coords/float-path/" + pow10Name(e),
                           "3D modified bbs61 at ±" + pow10Name(e) + " + [0,16)^3 (2048 points): library float path "
                           "(split in double) vs double path, max |diff| <= 2e-6",
                           "max |diff| " + num(m.floatPath), m.finite && m.floatPath <= kFloatTol));
    }
    return rows;
}

std::vector<StabilityRow> coordsFloatStorage(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    int firstBad = 0;
    double worstLibrary = 0;
    for (int e = 3; e <= 15; ++e) {
        const MagnitudeErrors m = magnitudeErrors(std::pow(10.0, e), 3, uint64_t(e));
        worstLibrary = std::max(worstLibrary, m.floatPath);
        const bool usable = m.floatStored <= kUsable;
        if (!usable && firstBad == 0) firstBad = e;
        // The error of rounding a point to float is bounded by the noise's slope times the rounding
        // (at most 2 per unit here, sqrt(3) ulp/2 per point), and by the range 2: checked as finite and <= 2.
        rows.push_back(row("coords/float-stored/" + pow10Name(e),
                           "point rounded to float before the split (a float vertex attribute), double kernels: "
                           "max error vs the exact point finite and <= 2, the noise's range (precise enough to use "
                           "while <= 1e-3)",
                           "max |diff| " + num(m.floatStored) + " (float ulp " + num(floatUlp(std::pow(10.0, e))) +
                               ")" + (usable ? ", precise enough" : ", bounded but too coarse to use"),
                           m.finite && m.floatStored <= 2.0));
    }
    rows.push_back(row("coords/float-stored/limit",
                       "float-stored coordinates stop being usable (max error > 1e-3) somewhere in 1e3..1e15, "
                       "while the library float path stays within 2e-6 at every magnitude",
                       firstBad ? "float storage unusable from " + pow10Name(firstBad) + "; library float path worst " +
                                      num(worstLibrary)
                                : "float storage usable everywhere (unexpected)",
                       firstBad != 0 && worstLibrary <= kFloatTol));
    return rows;
}

std::vector<StabilityRow> coordsContinuity(StabilityContext&)
{
    // Across a cell face X (integer), n(X - d) and n(X + d) differ by at most slope * 2d.  Olano's
    // gradient noise has |grad| well below 8 (each corner term is bounded by n/2 * (2/n) = 1 with
    // fade derivatives <= 15/8): 8 is a loose bound, so a failure means a real jump.
    std::vector<StabilityRow> rows;
    const Noise d(modified(Hash::Bbs61, Precision::Double), 3);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 61.0);
    for (int e = 3; e <= 12; ++e) {
        const double X = std::pow(10.0, e);
        const double delta = std::max(1e-9, 2 * ulp(X));
        double worst = 0;
        for (int i = 0; i < 512; ++i) {
            const int axis = i % 3;
            const double sgn = (i & 4) ? -1.0 : 1.0;
            double a[3] = {u(rng), u(rng), u(rng)}, b[3];
            a[axis] = sgn * X - delta;
            std::copy(a, a + 3, b);
            b[axis] = sgn * X + delta;
            worst = std::max(worst, std::fabs(d.eval(a) - d.eval(b)) / (2 * delta));
        }
        rows.push_back(row("coords/continuity/" + pow10Name(e),
                           "double path across the cell faces at ±" + pow10Name(e) +
                               " (512 crossings, step d = max(1e-9, 2 ulp)): |n(X+d) - n(X-d)| / 2d <= 8",
                           "max slope " + num(worst) + " (d = " + num(delta) + ")", std::isfinite(worst) && worst <= 8));
    }
    return rows;
}

/// Points p0 (fractions multiples of 1/8, exact at every magnitude up to 2^50) and p0 + K m on
/// every axis with |p0 + K m| near 10^e, both signs: the values must be equal bit for bit.
std::pair<int, int> periodicMismatches(const Noise& n, uint64_t K, int dims, const bool axes[4], uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> eighths(0, 8 * 16 - 1);
    int bad = 0, total = 0;
    for (int e = 3; e <= 15; ++e) {
        const double M = std::pow(10.0, e);
        for (int i = 0; i < 64; ++i) {
            const double sgn = (i & 1) ? -1.0 : 1.0;
            double p[4], q[4];
            for (int a = 0; a < dims; ++a) {
                p[a] = eighths(rng) / 8.0;
                const double m = std::floor(M / double(K));
                q[a] = axes[a] ? p[a] + sgn * m * double(K) : p[a];
            }
            ++total;
            if (!sameBits(n.eval(p), n.eval(q))) ++bad;
        }
    }
    return {bad, total};
}

std::vector<StabilityRow> coordsPeriodic(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    const bool all[4] = {true, true, true, true};
    for (const noise::HashInfo& info : noise::kHashRegistry) {
        if (!info.periodic()) continue;
        const Hash h = info.hash;
        for (Precision pr : {Precision::Double, Precision::Float}) {
            const Noise n(modified(h, pr), 3);
            const auto [bad, total] = periodicMismatches(n, noise::hashPeriod(h), 3, all, 11);
            rows.push_back(row(std::string("coords/periodic/") + noise::toString(h) + "-" + noise::toString(pr),
                               std::string("3D ") + noise::toString(h) + " " + noise::toString(pr) + ": n(p + " +
                                   std::to_string(noise::hashPeriod(h)) +
                                   " m) == n(p) bit for bit, |p + K m| from 1e3 to 1e15, positive and negative",
                               std::to_string(bad) + " of " + std::to_string(total) + " differ", bad == 0));
        }
    }
    // A user axis period on w with a hash that has none of its own.
    const bool wOnly[4] = {false, false, false, true};
    for (const noise::HashInfo& info : noise::kHashRegistry) {
        if (info.periodic()) continue;
        for (Precision pr : {Precision::Double, Precision::Float}) {
            const Noise n(modified(info.hash, pr, {0, 0, 0, 48}), 4);
            const auto [bad, total] = periodicMismatches(n, 48, 4, wOnly, 13);
            rows.push_back(row(std::string("coords/periodic/") + info.name + "-w48-" + noise::toString(pr),
                               std::string("4D ") + info.name + " " + noise::toString(pr) +
                                   " with period 48 on w: n(x,y,z,w + 48 m) == n(x,y,z,w), |w| from 1e3 to 1e15, both signs",
                               std::to_string(bad) + " of " + std::to_string(total) + " differ", bad == 0));
        }
    }
    return rows;
}

std::vector<StabilityRow> negativeCoords(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    int outside = 0, count = 0;
    for (Precision pr : {Precision::Double, Precision::Float})
        for (const noise::HashInfo& info : noise::kHashRegistry) {
            const Noise n(modified(info.hash, pr), 3);
            std::mt19937_64 rng(17);
            std::uniform_real_distribution<double> u(0.0, 1.0);
            for (int e = 0; e <= 15; ++e)
                for (int i = 0; i < 128; ++i) {
                    double p[3];
                    for (double& c : p) c = -std::pow(10.0, e) * (1 + u(rng));
                    const double v = n.eval(p);
                    ++count;
                    if (!std::isfinite(v) || std::fabs(v) > 1.0) ++outside;
                }
        }
    rows.push_back(row("negative/range",
                       "3D modified, every hash, float and double, p in -[1, 2) x 10^e (e = 0..15): finite and within [-1, 1]",
                       std::to_string(outside) + " of " + std::to_string(count) + " outside", outside == 0));
    // p = -tiny: the split gives the lattice point 0 (f = 0), not cell -1 with f = 1 - tiny.
    double worst = 0;
    bool signedZero = true;
    for (Precision pr : {Precision::Double, Precision::Float})
        for (Variant v : {Variant::Modified, Variant::ValueCubic, Variant::Improved, Variant::Perlin1985}) {
            const Noise n(spec(v, Hash::Bbs61, pr), 3);
            for (double tiny : {1e-300, 1e-30, 1e-17, 4.9e-324}) {
                const double a[3] = {-tiny, 0.37, 1.61}, b[3] = {0.0, 0.37, 1.61}, c[3] = {-0.0, 0.37, 1.61};
                worst = std::max(worst, std::fabs(n.eval(a) - n.eval(b)));
                signedZero = signedZero && n.eval(b) == n.eval(c);
            }
        }
    rows.push_back(row("negative/minus-tiny",
                       "x = -tiny (1e-17 .. denormal) against x = 0, four variants, float and double: |diff| <= 1e-12, "
                       "and n(-0) == n(+0)",
                       "max |diff| " + num(worst) + (signedZero ? ", -0 == +0" : ", -0 != +0"), worst <= 1e-12 && signedZero));
    return rows;
}

std::vector<StabilityRow> latticeZero(StabilityContext&)
{
    struct Group {
        std::string name;
        Variant v;
        Hash h;
        int d0, d1;
    };
    std::vector<Group> groups;
    for (const noise::HashInfo& info : noise::kHashRegistry)
        groups.push_back({std::string("modified-") + info.name, Variant::Modified, info.hash, 1, 4});
    groups.push_back({"improved", Variant::Improved, Hash::Bbs61, 3, 4});  // the hash is not used by these two
    groups.push_back({"perlin1985", Variant::Perlin1985, Hash::Bbs61, 1, 3});
    std::vector<StabilityRow> rows;
    for (const Group& g : groups) {
        int nonzero = 0, count = 0;
        double worst = 0;
        std::mt19937_64 rng(23);
        std::uniform_int_distribution<int> off(-1000, 1000);
        for (Precision pr : {Precision::Double, Precision::Float})
            for (int d = g.d0; d <= g.d1; ++d) {
                const Noise n(spec(g.v, g.h, pr), d);
                for (int e = -1; e <= 15; ++e)
                    for (int i = 0; i < 16; ++i) {
                        double p[4];
                        for (int a = 0; a < d; ++a) {
                            const double base = e < 0 ? 0.0 : std::pow(10.0, e);
                            p[a] = ((i + a) & 1 ? -1.0 : 1.0) * base + off(rng);
                        }
                        const double v = n.eval(p);
                        ++count;
                        if (v != 0.0) ++nonzero;
                        worst = std::max(worst, std::fabs(v));
                    }
            }
        rows.push_back(row("lattice/" + g.name,
                           g.name + ", " + std::to_string(g.d0) + "D-" + std::to_string(g.d1) +
                               "D, float and double, integer points 0 .. ±1e15 (+ offsets): gradient noise is exactly 0",
                           std::to_string(nonzero) + " of " + std::to_string(count) + " nonzero (max |v| " + num(worst) + ")",
                           nonzero == 0));
    }
    return rows;
}

std::vector<StabilityRow> time4d(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    const double W = 1e9;
    // The two ways w is reduced: modulo a hash's own period, or as the uint32 cell of a hash
    // with none; the first registry hash of each kind.
    std::vector<Hash> kinds;
    for (bool periodic : {true, false})
        for (const noise::HashInfo& info : noise::kHashRegistry)
            if (info.periodic() == periodic) {
                kinds.push_back(info.hash);
                break;
            }
    for (Hash h : kinds) {
        const Noise d(modified(h, Precision::Double), 4), f(modified(h, Precision::Float), 4);
        std::mt19937_64 rng(29);
        std::uniform_real_distribution<double> u(0.0, 8.0);
        double worst = 0;
        for (int i = 0; i < 4096; ++i) {
            const double p[4] = {u(rng), u(rng), u(rng), W + u(rng)};
            worst = std::max(worst, std::fabs(f.eval(p) - d.eval(p)));
        }
        rows.push_back(row(std::string("time4d/float-path-") + noise::toString(h),
                           std::string("4D ") + noise::toString(h) +
                               " at w = 1e9 + [0,8) (4096 points): float path vs double path, max |diff| <= 2e-6",
                           "max |diff| " + num(worst), worst <= kFloatTol));
    }
    {
        const Noise d(modified(Hash::Bbs61, Precision::Double), 4);
        const double delta = 2 * ulp(W);
        std::mt19937_64 rng(31);
        std::uniform_real_distribution<double> u(0.0, 8.0);
        double worst = 0;
        for (int i = 0; i < 512; ++i) {
            const double x = u(rng), y = u(rng), z = u(rng), wf = W + std::floor(u(rng));
            const double a[4] = {x, y, z, wf - delta}, b[4] = {x, y, z, wf + delta};
            worst = std::max(worst, std::fabs(d.eval(a) - d.eval(b)) / (2 * delta));
        }
        rows.push_back(row("time4d/continuity", "4D double across w faces near 1e9 (step 2 ulp = " + num(delta) + "): slope <= 8",
                           "max slope " + num(worst), worst <= 8));
    }
    {
        // A seamless loop: period 48 on w; w = 1e9 + f is the same input as (1e9 mod 48) + f.
        int bad = 0;
        for (Precision pr : {Precision::Double, Precision::Float}) {
            const Noise n(modified(Hash::Bbs61, pr, {0, 0, 0, 48}), 4);
            for (int i = 0; i < 256; ++i) {
                const double f = (i % 8) / 8.0, x = 0.125 * (i % 13), y = 0.25 * (i % 7), z = 0.5 * (i % 5);
                const double a[4] = {x, y, z, W + i + f};
                const double b[4] = {x, y, z, std::fmod(W + i, 48.0) + f};
                if (!sameBits(n.eval(a), n.eval(b))) ++bad;
            }
        }
        rows.push_back(row("time4d/loop-period",
                           "4D bbs61 with period 48 on w, float and double: n(w = 1e9 + t) == n((1e9 + t) mod 48) bit for bit",
                           std::to_string(bad) + " of 512 differ", bad == 0));
    }
    return rows;
}

// ---------------------------------------------------------------- fractals

std::vector<StabilityRow> fractalExtremes(StabilityContext&)
{
    struct Config {
        std::string name;
        FractalKind kind;
        double octaves, lacunarity, gain;
        bool normalize;
    };
    std::vector<Config> configs;
    for (FractalKind k : {FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged}) {
        const std::string kn = noise::toString(k);
        configs.push_back({kn + "/30-octaves", k, 30, 2, 0.5, true});
        configs.push_back({kn + "/lacunarity-1.0001", k, 8, 1.0001, 0.5, true});
        configs.push_back({kn + "/lacunarity-10", k, 30, 10, 0.5, true});
        configs.push_back({kn + "/gain-1", k, 30, 2, 1.0, true});
        configs.push_back({kn + "/gain-1.5", k, 30, 2, 1.5, true});
    }
    configs.push_back({"fbm/gain-1.5-unnormalised", FractalKind::Fbm, 30, 2, 1.5, false});
    std::vector<StabilityRow> rows;
    std::mt19937_64 rng(37);
    std::uniform_real_distribution<double> u(-100.0, 100.0);
    std::vector<double> pts(2048 * 3);
    for (double& p : pts) p = u(rng);
    const size_t n = pts.size() / 3;
    for (const Config& c : configs) {
        FractalSpec fs;
        fs.kind = c.kind;
        fs.octaves = c.octaves;
        fs.lacunarity = c.lacunarity;
        fs.gain = c.gain;
        fs.normalize = c.normalize;
        const Fractal fd(modified(Hash::Bbs61, Precision::Double), fs, 3), ff(modified(Hash::Bbs61, Precision::Float), fs, 3);
        std::vector<double> vd(n), vf(n);
        fd.evalPoints(pts.data(), n, vd.data());
        ff.evalPoints(pts.data(), n, vf.data());
        std::vector<float> vb(n);
        noise::evalPoints(ff, pts.data(), n, vb.data());
        // |fbm| <= sum of |weights| (= amplitudeBound) times max |noise| = 1; turbulence in [0, bound];
        // ridged: each octave (offset - |n|)^2 w_i / offset^2 lies in [0, w_i], so [0, bound] as well.
        const double bound = fd.amplitudeBound() * (1 + 1e-12);
        const double lo = c.kind == FractalKind::Fbm ? -bound : -1e-12;
        bool finite = true;
        double vmin = HUGE_VAL, vmax = -HUGE_VAL;
        int batchDiff = 0;
        for (size_t i = 0; i < n; ++i) {
            for (double v : {vd[i], vf[i]}) {
                finite = finite && std::isfinite(v);
                vmin = std::min(vmin, v);
                vmax = std::max(vmax, v);
            }
            finite = finite && std::isfinite(vb[i]);
            if (vb[i] != float(vf[i])) ++batchDiff;
        }
        const bool inRange = vmin >= lo && vmax <= bound && (!c.normalize || bound <= 1 + 1e-9);
        std::ostringstream prop;
        prop << noise::toString(c.kind) << ", " << c.octaves << " octaves, lacunarity " << c.lacunarity << ", gain " << c.gain
             << (c.normalize ? ", normalised" : ", not normalised")
             << " (2048 points in [-100,100]^3, float, double, batch): finite, within [" << (c.kind == FractalKind::Fbm ? "-B" : "0")
             << ", B] with B = sum of weights" << (c.normalize ? " = 1" : "") << "; batch == scalar";
        rows.push_back(row("fractal/" + c.name, prop.str(),
                           "range [" + num(vmin) + ", " + num(vmax) + "], B = " + num(fd.amplitudeBound(), 6) +
                               ", batch differs at " + std::to_string(batchDiff),
                           finite && inRange && batchDiff == 0));
    }
    return rows;
}

std::vector<StabilityRow> bandLimitVoxels(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    for (double h : {1e-6, 0.05, 1e3}) {
        for (double L : {2.0, 1.0001}) {
            FractalSpec fs;
            fs.octaves = 8;
            fs.lacunarity = L;
            fs.footprint = h;
            FractalSpec unlimited = fs;
            unlimited.footprint = 0;
            const Fractal f(modified(Hash::Bbs61, Precision::Float), fs, 3);
            const Fractal g(modified(Hash::Bbs61, Precision::Float), unlimited, 3);
            int aliased = 0, nonzero = 0, changedBelow = 0;
            double freq = 1;
            for (int i = 0; i < f.octavesRequested(); ++i) {
                const double w = f.octaveWeight(i);
                if (freq * h >= 0.5 && w != 0) ++aliased;  // above Nyquist: must be left out
                if (freq * h <= 0.25 && w != g.octaveWeight(i)) ++changedBelow;  // below the fade: untouched
                if (w > 0) ++nonzero;
                freq *= L;
            }
            // The band-limited sum on a grid of this voxel size: finite everywhere (no 0/0 when every
            // octave is dropped: the weights are normalised before the band limit, so the sum is 0).
            noise::GridSpec grid;
            grid.step[0] = grid.step[1] = grid.step[2] = h;
            grid.origin[0] = 3.3;
            grid.origin[1] = -7.1;
            grid.origin[2] = 0.4;
            std::vector<float> out(grid.size());
            noise::evalGrid(f, grid, out.data());
            bool finite = true;
            double vmax = 0;
            for (float v : out) {
                finite = finite && std::isfinite(v);
                vmax = std::max(vmax, double(std::fabs(v)));
            }
            const bool emptyOk = nonzero > 0 || vmax == 0.0;
            std::ostringstream id, prop, val;
            id << "bandlimit/h=" << num(h) << "/L=" << num(L, 5);
            prop << "voxel footprint " << num(h) << ", lacunarity " << num(L, 5)
                 << ", 8 octaves: no octave with L^i h >= 1/2 keeps a weight, octaves with L^i h <= 1/4 keep theirs, "
                    "octavesEvaluated == octaves with weight > 0, the 8^3 grid is finite (0 when every octave is dropped)";
            val << "evaluated " << f.octavesEvaluated() << " of " << f.octavesRequested() << ", aliased kept " << aliased
                << ", low octaves changed " << changedBelow << ", max |v| " << num(vmax);
            rows.push_back(row(id.str(), prop.str(), val.str(),
                               aliased == 0 && changedBelow == 0 && nonzero == f.octavesEvaluated() && finite && emptyOk));
        }
    }
    return rows;
}

// ---------------------------------------------------------------- displacement

/// An icosahedron on the unit sphere, subdivided @a levels times and projected back onto the sphere.
volumes::TriMesh icosphere(int levels)
{
    volumes::TriMesh m;
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    const double v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    const uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                          {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                          {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (const auto& p : v) m.points.push_back({p[0], p[1], p[2]});
    for (const auto& tri : f) m.triangles.push_back({tri[0], tri[1], tri[2]});
    volumes::subdivide(m, levels);
    for (auto& p : m.points) {
        const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (double& c : p) c /= r;
    }
    volumes::computeNormals(m);
    return m;
}

std::vector<StabilityRow> displacementAmplitudes(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    const volumes::TriMesh sphere = icosphere(3);
    const double meshSize = 2.0;  // the sphere's diameter
    for (double amp : {1e-6, 1e-3, 0.1, 1.0, 2.0, 20.0}) {
        volumes::Displacement disp;
        disp.noise = modified(Hash::Bbs61, Precision::Float);
        disp.fractal.kind = FractalKind::Fbm;
        disp.fractal.octaves = 4;
        disp.frequency = 1.5;
        disp.amplitude = amp;
        volumes::TriMesh moved = sphere;
        const std::vector<double> d = volumes::displaceVertices(moved, disp);
        const uint64_t folds = volumes::countFoldOvers(sphere, moved);
        double dmax = 0;
        bool finite = true;
        for (double x : d) {
            finite = finite && std::isfinite(x);
            dmax = std::max(dmax, std::fabs(x));
        }
        for (const auto& p : moved.points)
            for (double c : p) finite = finite && std::isfinite(c);
        // Coarse voxels keep the volume path fast: the band must hold amplitude / voxel + 3 voxels.
        const double voxel = std::max(0.1, amp / 15.0);
        const volumes::VolumeDisplaceResult vr = volumes::displaceThroughVolume(sphere, disp, voxel, "");
        const uint64_t nonManifold = volumes::countNonManifoldEdges(vr.mesh);
        // A rebuilt distance field is 1-Lipschitz, so each central difference is at most 1 and
        // |grad phi| <= sqrt(3) everywhere; where the surface is smooth at the voxel scale (small
        // amplitudes) it is 1 up to the finite differences (1 +- 0.25).  At large amplitudes the
        // minimum may fall to 0: voxels on the medial axis between two sheets closer than a voxel.
        const bool gradBound = vr.gradMaxAfter <= std::sqrt(3.0) + 1e-6;
        const bool gradOk = gradBound && (amp <= 0.1 ? std::fabs(vr.gradMinAfter - 1) <= 0.25 && std::fabs(vr.gradMaxAfter - 1) <= 0.25
                                                     : vr.gradMaxAfter < vr.gradMaxBefore);
        // Fold-overs: none while the displacement is far below the triangle size (edge ~0.15 here);
        // at 10 x the mesh size the surface must fold, and the counter must see it.
        const bool foldOk = amp <= 1e-3 ? folds == 0 : (amp >= 10 * meshSize ? folds > 0 : folds <= sphere.triangles.size());
        std::ostringstream prop, val;
        prop << "amplitude " << num(amp) << " (" << num(amp / meshSize) << " x mesh size) on a unit icosphere, fBm 4 octaves: "
             << (amp <= 1e-3 ? "0 fold-overs" : amp >= 10 * meshSize ? "fold-overs detected (> 0)" : "fold-overs counted")
             << "; volume path (voxel " << num(voxel) << "): after the rebuild |grad phi| <= sqrt 3 (1-Lipschitz), "
             << (amp <= 0.1 ? "and within 1 +- 0.25" : "and its max below the max before the rebuild") << "; mesh manifold";
        val << "max |d| " << num(dmax) << ", fold-overs " << folds << "/" << sphere.triangles.size() << ", |grad phi| before "
            << num(vr.gradMinBefore) << ".." << num(vr.gradMaxBefore) << ", after " << num(vr.gradMinAfter) << ".."
            << num(vr.gradMaxAfter) << ", non-manifold edges " << nonManifold << ", " << vr.mesh.triangles.size()
            << " triangles";
        rows.push_back(row("displace/amplitude-" + num(amp), prop.str(), val.str(),
                           finite && foldOk && gradOk && nonManifold == 0 && !vr.mesh.triangles.empty()));
    }
    return rows;
}

// ---------------------------------------------------------------- bad parameters

struct BadScene {
    std::string name, json, path;  // path: the JSON pointer the message must name ("" = not valid JSON)
};

const std::vector<BadScene>& badScenes()
{
    static const std::vector<BadScene> k = {
        {"voxelSize-zero", R"({"domain": {"voxelSize": 0}})", "/domain/voxelSize"},
        {"voxelSize-negative", R"({"domain": {"voxelSize": -0.05}})", "/domain/voxelSize"},
        {"voxelSize-inf", R"({"domain": {"voxelSize": 1e999}})", "/domain/voxelSize"},
        {"voxelSize-nan", R"({"domain": {"voxelSize": NaN}})", ""},
        {"min-minus-infinity", R"({"domain": {"min": [-Infinity, 0, 0]}})", ""},
        {"octaves-zero", R"({"fractal": {"octaves": 0}})", "/fractal/octaves"},
        {"octaves-negative", R"({"fractal": {"octaves": -1}})", "/fractal/octaves"},
        {"lacunarity-zero", R"({"fractal": {"lacunarity": 0}})", "/fractal/lacunarity"},
        {"gain-negative", R"({"fractal": {"gain": -0.5}})", "/fractal/gain"},
        {"frequency-zero", R"({"fractal": {"frequency": 0}})", "/fractal/frequency"},
        {"fps-zero", R"({"animation": {"fps": 0}})", "/animation/fps"},
        {"threshold-negative", R"({"density": {"threshold": -1}})", "/density/threshold"},
        {"radius-inf", R"({"shape": {"type": "sphere", "radius": 1e999}})", "/shape/radius"},
        {"offset-inf", R"({"noise": {"offset": [0, 0, -1e400, 0]}})", "/noise/offset/2"},
        {"tableRes-zero", R"({"noise": {"tableRes": 0}})", "/noise/tableRes"},
    };
    return k;
}

std::vector<StabilityRow> sceneParameters(StabilityContext&)
{
    std::vector<StabilityRow> rows;
    for (const BadScene& b : badScenes()) {
        std::string got;
        bool threw = false, ok = false;
        try {
            volumes::parseScene(b.json, "bad.json");
            got = "accepted";
        } catch (const volumes::SceneError& e) {
            threw = true;
            got = e.what();
            ok = b.path.empty() ? got.find("not valid JSON") != std::string::npos && e.line == 1
                                : e.path == b.path && got.find(b.path) != std::string::npos && got.find("bad.json:1") == 0;
        }
        rows.push_back(row("scene/" + b.name,
                           "parseScene(" + b.json + ") throws SceneError naming " +
                               (b.path.empty() ? std::string("the line (not valid JSON)") : b.path + " and line 1"),
                           threw ? "SceneError: " + got : got, ok));
    }
    return rows;
}

std::vector<StabilityRow> cliParameters(StabilityContext& ctx)
{
    struct Case {
        std::string name;
        std::vector<std::string> args;
        std::string mustSay;
    };
    const std::vector<Case> cases = {
        {"frequency-nan", {"--frequency", "nan"}, "--frequency"},
        {"frequency-inf", {"--frequency", "inf"}, "--frequency"},
        {"frequency-negative", {"--frequency", "-1"}, "--frequency"},
        {"frequency-zero", {"--frequency", "0"}, "--frequency"},
        {"octaves-zero", {"--fractal", "fbm", "--octaves", "0"}, "octaves"},
        {"octaves-nan", {"--fractal", "fbm", "--octaves", "nan"}, "octaves"},
        {"lacunarity-negative", {"--fractal", "fbm", "--lacunarity", "-2"}, "lacunarity"},
        {"gain-zero", {"--fractal", "fbm", "--gain", "0"}, "gain"},
        {"gain-inf", {"--fractal", "fbm", "--gain", "inf"}, "gain"},
        {"table-res-zero", {"--mode", "table", "--table-res", "0"}, "table resolution"},
        {"period-negative", {"--period", "0,0,-1"}, "--period"},
        {"period-nan", {"--period", "nan,0,0"}, "--period"},
    };
    std::vector<StabilityRow> rows;
    if (ctx.voxnoiseExe.empty()) {
        rows.push_back(row("cli/exe", "the voxnoise binary is known", "no path given", false));
        return rows;
    }
    // Control: a good call exits 0 and prints one value, so the failures below are the parameters'.
    {
        const ProcessResult r = runProcess({ctx.voxnoiseExe, "sample", "--noise", "modified"}, "0.3 1.7 -2.2\n");
        rows.push_back(row("cli/sample-control", "voxnoise sample --noise modified on one good point: exit 0, one value",
                           "exit " + std::to_string(r.code) + ", stdout '" + r.out.substr(0, r.out.find('\n')) + "'",
                           r.code == 0 && !r.out.empty()));
    }
    for (const Case& c : cases) {
        std::vector<std::string> argv = {ctx.voxnoiseExe, "sample", "--noise", "modified"};
        argv.insert(argv.end(), c.args.begin(), c.args.end());
        const ProcessResult r = runProcess(argv, "0.3 1.7 -2.2\n");
        std::string cmd = "voxnoise sample --noise modified";
        for (const auto& a : c.args) cmd += " " + a;
        std::string err = r.err.substr(0, r.err.find('\n'));
        rows.push_back(row("cli/sample-" + c.name, cmd + ": exit 2, no values, message names '" + c.mustSay + "'",
                           "exit " + std::to_string(r.code) + ": " + err,
                           r.code == 2 && r.out.empty() && err.find("voxnoise sample: ") == 0 &&
                               err.find(c.mustSay) != std::string::npos));
    }
    // Scenes through the real binary: `voxnoise cloud SCENE --print-scene`.
    const std::vector<std::pair<std::string, std::string>> scenes = {
        {"voxelSize-zero", R"({"domain": {"voxelSize": 0}})"},
        {"voxelSize-nan", R"({"domain": {"voxelSize": NaN}})"},
        {"gain-inf", R"({"fractal": {"gain": 1e999}})"},
    };
    for (const auto& [name, text] : scenes) {
        const std::string file = ctx.scratchDir + "/bad_" + name + ".json";
        writeText(file, text + "\n");
        const ProcessResult r = runProcess({ctx.voxnoiseExe, "cloud", file, "--print-scene"}, "");
        const std::string err = r.err.substr(0, r.err.find('\n'));
        const std::string where = file + ":1: ";
        rows.push_back(row("cli/cloud-" + name, "voxnoise cloud SCENE --print-scene with " + text +
                                                   ": exit 2, nothing printed, message starts with FILE:1:",
                           "exit " + std::to_string(r.code) + ": " + err,
                           r.code == 2 && r.out.empty() && err.find(where) != std::string::npos));
    }
    {
        const std::string file = ctx.scratchDir + "/good.json";
        writeText(file, "{\"fractal\": {\"octaves\": 5}}\n");
        const ProcessResult r = runProcess({ctx.voxnoiseExe, "cloud", file, "--print-scene"}, "");
        rows.push_back(row("cli/cloud-control", "voxnoise cloud SCENE --print-scene with a good scene: exit 0, prints JSON",
                           "exit " + std::to_string(r.code) + ", " + std::to_string(r.out.size()) + " bytes",
                           r.code == 0 && r.out.find("\"octaves\"") != std::string::npos));
    }
    return rows;
}

// ---------------------------------------------------------------- GLSL hash in float

/// GLSL's mod(x, y) = x - y * floor(x / y), every operation in 32-bit float (GLSL 4.50, 8.3).
float glslMod(float x, float y) { return x - y * std::floor(x / y); }

std::vector<StabilityRow> glslHash(StabilityContext& ctx)
{
    std::vector<StabilityRow> rows;
    const uint32_t scan = 1u << 20;
    // Un-wrapped, as a float-only shader would write it: the product leaves float's 24-bit
    // significand once it passes 2^24, i.e. k > 4096 for k^2 and k > 702 for (34 k + 10) k.
    {
        uint32_t first = 0, wrong = 0;
        for (uint32_t k = 0; k < scan; ++k) {
            const float kf = float(k);
            const uint32_t exact = uint32_t((uint64_t(k % 61) * (k % 61)) % 61);
            const float v = glslMod(kf * kf, 61.0f);
            if (v != float(exact)) {
                if (!first) first = k;
                ++wrong;
            }
        }
        rows.push_back(row("glsl-hash/bbs61-unwrapped-float",
                           "bbs61 as mod(k*k, 61.0) in float, k = 0 .. 2^20: exact while k*k < 2^24 (k <= 4096), wrong above",
                           "first wrong k = " + std::to_string(first) + ", wrong for " + num(100.0 * wrong / scan) + "% of k",
                           first > 4096 && wrong > 0));
    }
    {
        uint32_t first = 0, wrong = 0;
        for (uint32_t k = 0; k < scan; ++k) {
            const float kf = float(k);
            const uint32_t exact = uint32_t(((34ull * (k % 289) + 10) * (k % 289)) % 289);
            const float v = glslMod((34.0f * kf + 10.0f) * kf, 289.0f);
            if (v != float(exact)) {
                if (!first) first = k;
                ++wrong;
            }
        }
        rows.push_back(row("glsl-hash/perm289-unwrapped-float",
                           "perm289 as mod((34k+10)k, 289.0) in float (McEwan et al. without the pre-wrap), k = 0 .. 2^20: "
                           "exact while (34k+10)k < 2^24 (k <= 702), wrong above",
                           "first wrong k = " + std::to_string(first) + ", wrong for " + num(100.0 * wrong / scan) + "% of k",
                           first > 702 && wrong > 0));
    }
    // Pre-wrapped: k reduced modulo the ring as an integer first (gpu/shaders/lattice.glsl
    // vn_splitAxis, hash.glsl vn_perm), so the float products stay below 289 * 9836 < 2^24.
    {
        std::mt19937_64 rng(41);
        std::uniform_int_distribution<uint64_t> big(0, (uint64_t(1) << 53));
        uint64_t wrong = 0, count = 0;
        auto check = [&](uint64_t k) {
            const uint64_t m61 = k % 61, m289 = k % 289;
            const float b = glslMod(float(m61) * float(m61), 61.0f);
            const float p = glslMod((34.0f * float(m289) + 10.0f) * float(m289), 289.0f);
            if (b != float((m61 * m61) % 61)) ++wrong;
            if (p != float(((34 * m289 + 10) * m289) % 289)) ++wrong;
            // The chain H3 = P(X + P(Y + P(Z))) with each sum pre-wrapped: X' + P < 2 R, exact.
            const uint64_t y = k / 7, z = k / 13;
            const float hz = glslMod(float(z % 61) * float(z % 61), 61.0f);
            const float sy = float(y % 61) + hz;
            const float hy = glslMod(glslMod(sy, 61.0f) * glslMod(sy, 61.0f), 61.0f);
            const float sx = float(k % 61) + hy;
            const float hx = glslMod(glslMod(sx, 61.0f) * glslMod(sx, 61.0f), 61.0f);
            const auto P = [](uint64_t v) { return ((v % 61) * (v % 61)) % 61; };
            if (hx != float(P(k + P(y + P(z))))) ++wrong;
            count += 3;
        };
        for (uint64_t k = 0; k < scan; ++k) check(k);
        for (int i = 0; i < (1 << 20); ++i) check(big(rng));
        for (uint64_t k = (uint64_t(1) << 32) - 4096; k < (uint64_t(1) << 32) + 4096; ++k) check(k);
        rows.push_back(row("glsl-hash/prewrapped-float",
                           "pre-wrapped (k mod R as an integer first), then float: bbs61, perm289 and the chained H3 exact "
                           "for k = 0 .. 2^20, 2^20 random k < 2^53 and k around 2^32",
                           std::to_string(wrong) + " of " + std::to_string(count) + " wrong", wrong == 0));
    }
#ifdef VOXNOISE_HAVE_GPU
    if (ctx.gpu) {
        if (!ctx.gl) ctx.gl = std::make_shared<gpu::GlContext>();
        auto& gl = *std::static_pointer_cast<gpu::GlContext>(ctx.gl);
        for (const noise::HashInfo& info : noise::kHashRegistry) {
            const Hash h = info.hash;
            FractalSpec none;
            none.kind = FractalKind::None;
            const NoiseSpec ns = modified(h, Precision::Float);
            gpu::GpuNoise g(gl, ns, none, 3);
            const Noise cpu(ns, 3);
            std::vector<double> pts;
            std::mt19937_64 rng(43);
            std::uniform_int_distribution<int> eighths(0, 8 * 61 - 1);
            const std::vector<double> bases = {0, 4097, 1e6, 16777217, 1e9, 2147483648.0, 4294967295.0, 1e12, 1e15};
            for (double base : bases)
                for (int i = 0; i < 256; ++i)
                    for (int a = 0; a < 3; ++a) pts.push_back(((i & 1) ? -1 : 1) * (base + eighths(rng) / 8.0));
            const size_t n = pts.size() / 3;
            const std::vector<double> vg = g.evalPoints(pts.data(), n);
            double worst = 0;
            for (size_t i = 0; i < n; ++i) worst = std::max(worst, std::fabs(vg[i] - cpu.eval(&pts[3 * i])));
            const double tol = gpu::toleranceAnalytic(3);
            rows.push_back(row(std::string("glsl-hash/gpu-") + noise::toString(h),
                               std::string("GLSL twin on the GPU (OSMesa, ") + gl.info().renderer + "), 3D " +
                                   noise::toString(h) +
                                   ", lattice values 0 .. ±1e15 (2^24+1, 2^31, 2^32-1 included): GPU analytic vs CPU "
                                   "float within the cross-check tolerance " + num(tol),
                               "max |diff| " + num(worst) + " over " + std::to_string(n) + " points", worst <= tol));
        }
    }
#else
    (void)ctx;
#endif
    return rows;
}

}  // namespace

bool stabilityHasGpu()
{
#ifdef VOXNOISE_HAVE_GPU
    return true;
#else
    return false;
#endif
}

const std::vector<StabilityCase>& stabilityCases()
{
    static const std::vector<StabilityCase> k = {
        {"coords-float-path", "coordinates", coordsFloatPath},
        {"coords-float-storage", "coordinates", coordsFloatStorage},
        {"coords-continuity", "coordinates", coordsContinuity},
        {"coords-periodic", "coordinates", coordsPeriodic},
        {"negative", "coordinates", negativeCoords},
        {"lattice", "coordinates", latticeZero},
        {"time4d", "coordinates", time4d},
        {"fractal", "fractals", fractalExtremes},
        {"bandlimit", "voxel sizes", bandLimitVoxels},
        {"displace", "displacement", displacementAmplitudes},
        {"scene", "bad parameters", sceneParameters},
        {"cli", "bad parameters", cliParameters},
        {"glsl-hash", "GLSL hash", glslHash},
    };
    return k;
}

std::vector<StabilityRow> runStabilityCase(const StabilityCase& c, StabilityContext& ctx)
{
    try {
        return c.run(ctx);
    } catch (const std::exception& e) {
        return {row(c.id + "/error", "the case runs to the end", std::string("exception: ") + e.what(), false)};
    }
}

void writeStabilityFiles(const std::vector<std::pair<std::string, StabilityRow>>& rows, const std::string& dir,
                         const std::string& header)
{
    std::ostringstream csv, md;
    csv << "id,group,property,value,pass\n";
    int failed = 0;
    for (const auto& [group, r] : rows) {
        csv << csvField(r.id) << "," << csvField(group) << "," << csvField(r.property) << "," << csvField(r.value) << ","
            << (r.pass ? "pass" : "FAIL") << "\n";
        if (!r.pass) ++failed;
    }
    md << header << "\n"
       << rows.size() << " rows, " << (rows.size() - size_t(failed)) << " pass, " << failed << " fail.\n\n";
    std::string current;
    for (const auto& [group, r] : rows) {
        if (group != current) {
            current = group;
            md << "\n## " << group << "\n\n| id | property | measured | result |\n|---|---|---|---|\n";
        }
        md << "| " << mdCell(r.id) << " | " << mdCell(r.property) << " | " << mdCell(r.value) << " | "
           << (r.pass ? "pass" : "**FAIL**") << " |\n";
    }
    writeText(dir + "/stability.csv", csv.str());
    writeText(dir + "/stability.md", md.str());
}

}  // namespace voxnoise::report
