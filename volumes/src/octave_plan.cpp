/// @file octave_plan.cpp  The noise plan (octave_plan.h): octaves, their bounds, and each octave's coordinates cut into exact grids.
#include "octave_plan.h"

#include <cmath>
#include <cstring>

namespace voxnoise::volumes::detail {

namespace {


/// @a x moved by @a k units in the last place (away from 0 for k > 0): a candidate only, each
/// is checked exactly, so no edge (0, infinities) needs care.
double ulpsAway(double x, int k)
{
    uint64_t b;
    std::memcpy(&b, &x, 8);
    b += uint64_t(int64_t(k));
    std::memcpy(&x, &b, 8);
    return x;
}

/// The longest exact grid from q[0]: out.count = how many of q[0, n) are origin + double(first +
/// i) * step, for the best of the candidates near what the spacing suggests (a few ulps of the
/// two step estimates; first 0 with origin q[0], or @a firstHint with origins within 8 ulps of
/// q[0] - firstHint step); each candidate is checked up to its first mismatch.  0 where q[0] is -0
/// (-0 + 0 is +0: no grid gives it).
void longestExact(const double* q, int n, double stepHint, int64_t firstHint, AxisPiece& out)
{
    out.count = 0;
    if (q[0] == 0.0 && std::signbit(q[0])) return;
    out.origin = q[0];
    out.step = stepHint;
    out.first = 0;
    out.count = 1;
    if (n == 1) return;
    auto prefix = [&](double origin, double step, int64_t first) {
        int i = 0;
        while (i < n && origin + double(first + i) * step == q[i]) ++i;
        if (i > out.count) {
            out.origin = origin;
            out.step = step;
            out.first = first;
            out.count = i;
        }
        return i == n;
    };
    const double spacing = (q[n - 1] - q[0]) / double(n - 1);
    for (double base : {stepHint, spacing})
        for (int k : {0, -1, 1, -2, 2, -3, 3}) {
            const double step = ulpsAway(base, k);
            if (prefix(q[0], step, 0)) return;
            const double o0 = q[0] - double(firstHint) * step;
            for (int j = -8; j <= 8; ++j)  // +-2 ulps left octave 3 of the default in pieces of 7 (measured)
                if (prefix(ulpsAway(o0, j), step, firstHint)) return;
        }
}

/// Cuts q[0, n) into windows that are exact grids (greedily, the longest from each start);
/// false where a coordinate is in none (then the point path is taken).
bool exactPieces(const double* q, int n, double stepHint, int64_t firstHint, std::vector<AxisPiece>& pieces)
{
    pieces.clear();
    for (int i = 0; i < n;) {
        AxisPiece p{};
        longestExact(q + i, n - i, stepHint, firstHint + i, p);
        if (p.count == 0) return false;
        p.begin = i;
        pieces.push_back(p);
        i += p.count;
    }
    return true;
}

}  // namespace

OctavePlan::OctavePlan(const DensityModel& m, double threshold) : limit(m.transferParams(), threshold)
{
    const noise::Fractal& fr = m.base();
    const noise::FractalSpec& fs = fr.spec();
    double freq = 1;  // as Fractal's constructor forms it: L^i by repeated products
    for (int i = 0; i < fr.octavesRequested(); ++i) {
        if (fr.octaveWeight(i) > 0) octaves.push_back({i, freq, fr.octaveWeight(i)});
        freq *= fs.lacunarity;
    }
    rest.assign(octaves.size() + 1, 0.0);
    for (size_t k = octaves.size(); k-- > 0;) rest[k] = rest[k + 1] + octaves[k].weight;
    absValue = fs.kind == noise::FractalKind::Turbulence;
    const bool kind = fs.kind == noise::FractalKind::Fbm || fs.kind == noise::FractalKind::None || absValue;
    enabled = kind && octaves.size() >= 2 && noise::batchVectorised(fr.noise().spec(), fr.dims());
    margin = 1e-6 * (1.0 + rest[0]) + 1e-9;
}
/// One axis of one octave over the domain's index range: the octave coordinate of each index

void OctavePlan::buildTables(const DensityModel& m, const IndexBox& domain)
{
    if (!enabled) return;
    const int64_t o[3] = {domain.lo[0], domain.lo[1], domain.lo[2]};
    const noise::GridSpec g = m.runGrid(o, 1, false);  // origin and step: the same for every run
    dims = g.dims;
    axes.resize(octaves.size());
    qw.resize(octaves.size());
    splits.resize(octaves.size());
    split.assign(octaves.size(), false);
    const noise::NoiseSpec& base = m.base().noise().spec();
    for (size_t k = 0; k < octaves.size(); ++k) {
        const Octave& oc = octaves[k];
        noise::NoiseSpec ns = base;
        for (int a = 0; a < 4; ++a) {
            const uint64_t K = base.period[size_t(a)];
            ns.period[size_t(a)] = K == 0 ? 0 : uint64_t(std::llround(double(K) * oc.freq));
        }
        noises.push_back(std::make_unique<noise::Noise>(ns, dims));
        qw[k] = dims == 4 ? noise::octaveCoordinate(g.origin[3], base.period[3], oc.freq, oc.index, 3) : 0.0;
        for (int a = 0; a < 3; ++a) {
            AxisTable& t = axes[k][size_t(a)];
            t.lo = domain.lo[size_t(a)];
            const int64_t n = domain.hi[size_t(a)] - t.lo + 1;
            t.q.resize(size_t(n));
            for (int64_t i = 0; i < n; ++i)
                t.q[size_t(i)] = noise::octaveCoordinate(g.origin[a] + double(t.lo + i) * g.step[a], base.period[size_t(a)],
                                                         oc.freq, oc.index, a);
            t.exact = exactPieces(t.q.data(), int(n), g.step[a] * oc.freq, t.lo, t.pieces);
        }
        bool ok = true;
        for (int a = 0; a < 3; ++a) ok = splits[k][size_t(a)].assign(*noises[k], a, axes[k][size_t(a)].q.data(), axes[k][size_t(a)].q.size()) && ok;
        if (dims == 4) ok = splits[k][3].assign(*noises[k], 3, &qw[k], 1) && ok;
        split[k] = ok;
    }
}

}  // namespace voxnoise::volumes::detail
