/// @file figure.h  `voxnoise report figure`: the seed's comparison of Perlin 1985, improved and modified noise, as slices, histograms and numbers.
///
/// The seed (Olano, "Modified Noise for Evaluation on Graphics Hardware", 2005) claims that with
/// corner gradients "zconst = noise": at an integer z the fractional z is 0, the corner gradients
/// (+-1, +-1, +-1) project onto the plane as the 2D corner gradients (+-1, +-1), all of one length,
/// so the slice is a proper 2D noise; improved noise's twelve edge-centre gradients project to
/// (+-1, +-1) and to the axis vectors (+-1, 0), (0, +-1): two lengths, a third of them per axis.
/// The figure measures that: the 2D gradient at each lattice point of a slice (the corner's
/// gradient projected, by central differences), its lengths and how many are axis-aligned, and
/// each slice's value histogram, range and variance.  Plus direct against factored modified noise
/// in 3D and 4D (the largest difference on the same points).
#pragma once

#include <voxnoise/noise/noise.h>

#include <string>
#include <vector>

namespace voxnoise::report {

struct FigureOptions {
    int pixels = 256;       ///< a slice's side in pixels (and samples)
    double extent = 8.0;    ///< lattice units per side, from the origin
    double genericZ = 0.37; ///< the slice between lattice planes
    double integerZ = 3.0;  ///< the slice on a lattice plane
    int bins = 32;          ///< histogram bins over [-1, 1]
};

struct SliceStats {
    std::string noise;       ///< "perlin1985", "improved", "modified perm289", "modified bbs61"
    double z = 0;
    size_t samples = 0;
    double minValue = 0, maxValue = 0, mean = 0, variance = 0;
    std::vector<size_t> histogram;  ///< options.bins bins over [-1, 1]
    // The 2D gradient at the slice's lattice points (integer x and y).
    size_t latticePoints = 0;
    double gradMin = 0, gradMax = 0;  ///< its smallest and largest length
    int gradLengths = 0;              ///< distinct lengths (within 1% of each other)
    double axisAligned = 0;           ///< share whose smaller component is below 1% of the larger
    std::vector<float> values;        ///< pixels x pixels, row y = 0 first
};

struct ModeDiff {
    int dims = 3;
    size_t points = 0;
    double maxAbs = 0, rms = 0;  ///< factored against direct, double precision
};

struct FigureReport {
    FigureOptions options;
    std::vector<SliceStats> slices;  ///< per noise: the generic slice, then the integer slice
    std::vector<ModeDiff> modes;     ///< 3D and 4D
    std::string verdict;             ///< whether the numbers bear the seed's claim out, in a sentence or three
};

FigureReport runFigure(const FigureOptions& options = FigureOptions{});

/// figure.png (a column per noise, its name above it, the generic z above the integer z, each
/// slice over its histogram; grey = value from -1 black to 1 white; a title, and each row's z on
/// its left) and figure.md (the numbers) in @a dir.  Throws io::IoError naming the file when a
/// write fails, std::runtime_error when there is no font for the labels (label.h).
void writeFigureFiles(const FigureReport& report, const std::string& dir, const std::string& header);

}  // namespace voxnoise::report
