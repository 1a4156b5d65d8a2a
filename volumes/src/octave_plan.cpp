/// @file octave_plan.cpp  The noise plan (octave_plan.h): octaves, their bounds, each octave's coordinates and their lattice splits.
#include "octave_plan.h"

#include <cmath>

namespace voxnoise::volumes::detail {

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
        }
        bool ok = true;
        for (int a = 0; a < 3; ++a) ok = splits[k][size_t(a)].assign(*noises[k], a, axes[k][size_t(a)].q.data(), axes[k][size_t(a)].q.size()) && ok;
        if (dims == 4) ok = splits[k][3].assign(*noises[k], 3, &qw[k], 1) && ok;
        split[k] = ok;
    }
}

}  // namespace voxnoise::volumes::detail
