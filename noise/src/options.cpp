/// @file options.cpp  resolveNoiseArgs: the checks of the shared noise options.
#include <voxnoise/noise/options.h>

#include <cmath>
#include <stdexcept>

namespace voxnoise::noise {

std::string commandLineName(const std::string& option) { return "--" + option; }

namespace {

[[noreturn]] void refuse(const std::string& text) { throw std::invalid_argument(text); }

void resolvePeriod(const std::vector<double>& k, NoiseSpec& spec, const OptionName& name)
{
    if (k.size() > 4) refuse(name("period") + " takes at most 4 values (X,Y,Z,W), got " + std::to_string(k.size()));
    if (k.empty()) refuse(name("period") + ": '' is not a number (expected a comma-separated list such as 0,0,0,48)");
    for (size_t a = 0; a < k.size(); ++a) {
        if (!std::isfinite(k[a])) refuse(name("period") + ": axis " + std::to_string(a + 1) + " is not finite");
        if (k[a] < 0 || k[a] != std::floor(k[a]) || k[a] > 9007199254740992.0)
            refuse(name("period") + ": axis " + std::to_string(a + 1) + " has '" + std::to_string(k[a]) +
                   "'; a period is a whole number >= 1 (0 = none)");
        spec.period[a] = uint64_t(k[a]);
    }
}

}  // namespace

NoiseSetup resolveNoiseArgs(const NoiseArgs& o, const OptionName& name)
{
    NoiseSetup s;
    if (!o.noise) refuse(name("noise") + " is required; choose one of: " + variantNames());
    auto variant = parseVariant(*o.noise);
    if (!variant) refuse("unknown noise '" + *o.noise + "'; choose one of: " + variantNames());
    s.noise.variant = *variant;
    const VariantInfo& info = variantInfo(*variant);
    const std::string hashText = o.hash.value_or("bbs61");
    auto hash = parseHash(hashText);
    if (!hash) refuse("unknown hash '" + hashText + "'; choose one of: " + hashNames());
    if (o.hash && !info.usesHash)
        refuse(std::string("noise '") + info.name + "' has its own permutation table and takes no " + name("hash"));
    s.noise.hash = *hash;
    const std::string modeText = o.mode.value_or("direct");
    auto mode = parseMode(modeText);
    if (!mode) refuse("unknown mode '" + modeText + "'; choose one of: " + modeNames());
    s.noise.mode = *mode;
    s.noise.tableRes = o.tableRes.value_or(16);
    if (o.tableRes && *mode != Mode::Table) refuse(name("table-res") + " applies to " + name("mode") + " table only");
    const std::string precisionText = o.precision.value_or("float");
    auto prec = parsePrecision(precisionText);
    if (!prec) refuse("unknown precision '" + precisionText + "'; choose float or double");
    s.noise.precision = *prec;
    if (o.period) resolvePeriod(*o.period, s.noise, name);
    const double frequency = o.frequency.value_or(1.0);
    if (!std::isfinite(frequency) || frequency <= 0)
        refuse(name("frequency") + " must be a finite number > 0, got " + std::to_string(frequency));
    s.frequency = frequency;
    const std::string fractalText = o.fractal.value_or("none");
    auto fractal = parseFractal(fractalText);
    if (!fractal) refuse("unknown fractal '" + fractalText + "'; choose none, fbm, turbulence or ridged");
    s.fractal.kind = *fractal;
    if (*fractal == FractalKind::None) {
        const std::pair<const char*, bool> given[] = {
            {"octaves", bool(o.octaves)}, {"lacunarity", bool(o.lacunarity)}, {"gain", bool(o.gain)}, {"footprint", bool(o.footprint)}};
        for (const auto& [opt, set] : given)
            if (set) refuse(name(opt) + " needs " + name("fractal") + " fbm|turbulence|ridged");
    }
    s.fractal.octaves = o.octaves.value_or(6.0);
    s.fractal.lacunarity = o.lacunarity.value_or(2.0);
    s.fractal.gain = o.gain.value_or(0.5);
    s.fractal.footprint = o.footprint.value_or(0.0);
    validate(s.fractal, s.noise);  // throws std::invalid_argument with the library's message
    return s;
}

}  // namespace voxnoise::noise
