/// @file noise.h  The runtime face of noise/: names, validation and a point evaluator for every variant.
///
/// The registry below is the one list that the command line, the tests and the benchmarks
/// enumerate, so that a variant added here shows up in all three.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <voxnoise/noise/hash.h>

namespace voxnoise::noise {

enum class Variant { ValueLinear, ValueCubic, Perlin1985, Improved, Modified };
enum class Mode { Direct, Factored, Table, Rows };
enum class Precision { Float, Double };

/// What one noise is: variant, hash, evaluation mode and precision, and integer axis periods.
struct NoiseSpec {
    Variant variant = Variant::Modified;
    Hash hash = Hash::Bbs61;          ///< used by `modified` and `value-*`
    Mode mode = Mode::Direct;         ///< `factored`, `table` and `rows` exist for `modified` only
    int tableRes = 16;                ///< r, texels per lattice unit, for Mode::Table
    Precision precision = Precision::Float;
    std::array<uint64_t, 4> period{}; ///< K per axis in lattice units; 0 = not periodic
};

/// One row of the registry.
struct VariantInfo {
    Variant variant;
    const char* name;
    int minDims, maxDims;
    bool usesHash;     ///< --hash applies
    bool hasModes;     ///< factored / table exist
    bool periodic;     ///< accepts axis periods
};

const std::vector<VariantInfo>& variantRegistry();
const VariantInfo& variantInfo(Variant v);

const char* toString(Variant v);
const char* toString(Hash h);
const char* toString(Mode m);
const char* toString(Precision p);
std::optional<Variant> parseVariant(const std::string& s);
std::optional<Hash> parseHash(const std::string& s);
std::optional<Mode> parseMode(const std::string& s);
std::optional<Precision> parsePrecision(const std::string& s);
/// All names of a kind joined by ", " for messages and --help.
std::string variantNames();
/// hashNames(true): the periodic hashes only (those with a table).
std::string hashNames(bool periodicOnly = false);
std::string modeNames();

/// The natural period of a hash (HashInfo::period), 0 for none.
uint64_t hashPeriod(Hash h);
/// Dimensions in which @a mode exists for modified noise.
int modeMinDims(Mode m);

/// Throws std::invalid_argument with a message a user can act on when the spec cannot run in
/// @a dims dimensions (unknown combination, mode or hash the variant lacks, table res < 1, ...).
void validate(const NoiseSpec& spec, int dims);

/// Whether Noise::evalGrad runs for this spec: `modified` in modes direct (1D-4D), factored
/// (3D, 4D) and rows (2D-4D), and `improved` (1D-4D), both precisions.  Mode `table` has none: its bilinear texels
/// give a gradient that jumps at every texel edge, not the noise's; the factored mode is the same
/// function without the table's quantisation.  value-* and perlin1985 have none yet.
bool hasGradient(const NoiseSpec& spec, int dims);

struct ModifiedTable;

/// A point evaluator, built once from a validated spec.  Values are in [-1, 1], except `improved`
/// in 4D, which is Perlin's unscaled ImprovedNoise4D (measured -1.09..1.03 on 2e5 samples,
/// tests/noise/test_perlin.cpp; its bound is 3, the sum of three gradient terms); a point with a
/// non-finite coordinate gives 0 (never NaN).  The float path splits the lattice in double and
/// then computes in float; its value is returned widened to double (exactly).
class Noise {
public:
    Noise(const NoiseSpec& spec, int dims);  ///< validates; builds the table for Mode::Table

    const NoiseSpec& spec() const { return mSpec; }
    int dims() const { return mDims; }

    double eval(const double* p) const { return mFn(*this, p, mSpec.period.data()); }
    /// As eval, with other axis periods (the fractal scales them per octave).
    double eval(const double* p, const uint64_t* period) const { return mFn(*this, p, period); }
    /// The value and its gradient in one call: returns exactly eval(p) and writes the dims()
    /// partial derivatives d value / d p_a (noise units) into @a grad, computed in the spec's
    /// precision (float: widened exactly).  A non-finite point gives 0 and a zero gradient.
    /// Throws std::invalid_argument when !hasGradient(spec(), dims()).
    double evalGrad(const double* p, double* grad) const { return evalGrad(p, mSpec.period.data(), grad); }
    /// As evalGrad, with other axis periods (the fractal scales them per octave).
    double evalGrad(const double* p, const uint64_t* period, double* grad) const;
    /// n points stored as n * dims() interleaved coordinates.
    void evalPoints(const double* pts, size_t n, double* out) const;

    /// The (T, Gz, Gw) table of Mode::Table, shared with the GPU path; null in other modes.
    const ModifiedTable* table() const { return mTable.get(); }

    using KernelFn = double (*)(const Noise&, const double*, const uint64_t*);
    using GradFn = double (*)(const Noise&, const double*, const uint64_t*, double*);

private:
    NoiseSpec mSpec;
    int mDims;
    KernelFn mFn;
    GradFn mGradFn = nullptr;  ///< null where !hasGradient()
    std::shared_ptr<const ModifiedTable> mTable;
};

/// The table for a periodic hash at r texels per unit, built once per (hash, r) and cached.
std::shared_ptr<const ModifiedTable> sharedTable(Hash h, int res);

}  // namespace voxnoise::noise
