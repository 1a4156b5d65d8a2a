/// @file accuracy.h  `voxnoise report accuracy`: the error of every evaluation path against double direct, and its run time.
///
/// All paths evaluate the scene's base fractal at the same voxel centres (a block of the scene's
/// voxel grid at frame 1); the reference is `modified`-as-configured in double, mode direct,
/// every octave (no band limit).  Times are medians of a few repetitions on one thread.
#pragma once

#include <voxnoise/volumes/scene.h>

#include <string>
#include <vector>

namespace voxnoise::report {

struct AccuracyOptions {
    volumes::Scene scene = volumes::defaultScene();
    bool quick = false;   ///< 16 x 16 x 8 voxels and 3 timing samples instead of 64 x 64 x 16 and 7
    bool gpu = true;      ///< run the GPU rows (when gpu/ is compiled in)
    std::vector<int> tableRes = {2, 4, 8, 16, 32, 64};
};

struct AccuracyRow {
    std::string path;     ///< short label (plot and table)
    std::string detail;   ///< mode, precision, what differs
    size_t points = 0;
    int octaves = 0;      ///< octaves evaluated
    double maxAbs = 0, rms = 0;
    double nsPerPoint = 0;
    bool pareto = false;  ///< no other row is both faster and more accurate (max abs)
    bool reference = false;
};

struct AccuracyReport {
    std::vector<AccuracyRow> rows;
    std::vector<std::string> notes;  ///< what was left out and why, how things were timed
    std::string grid;                ///< where the points are
};

/// Runs every path.  Throws std::invalid_argument when the scene's noise has no double reference.
AccuracyReport runAccuracy(const AccuracyOptions& options);

/// Marks AccuracyRow::pareto on @a rows (minimising ns per point and max abs error; errors within 1% count as equal).
void markPareto(std::vector<AccuracyRow>& rows);

/// accuracy.csv (path,detail,points,octaves,max_abs,rms,ns_per_point,pareto,reference) and accuracy.md.
void writeAccuracyFiles(const AccuracyReport& report, const std::string& dir, const std::string& header);

/// The CSV column names, in order (the plot and the tests read them).
const std::vector<std::string>& accuracyColumns();

}  // namespace voxnoise::report
