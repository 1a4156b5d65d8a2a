/// @file cmd_sample.cpp  `voxnoise sample`: evaluate a noise at points from standard input.
///
/// The contract other tools rely on: one point per line, 1-4 numbers (their count is the
/// dimension, the same on every line), blank and '#' lines skipped; one value per point, %.17g.
/// Any bad input exits 2 with the line and the problem, and prints no values.
#include "command.h"
#include "noise_options.h"

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace voxnoise::tools {

namespace {

/// Read every point first, so that a bad line anywhere prints no values at all.
std::vector<double> readPoints(std::istream& in, int& dims, size_t& firstLine)
{
    std::vector<double> pts;
    std::string line;
    size_t lineNo = 0;
    firstLine = 0;
    dims = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        const size_t b = line.find_first_not_of(" \t\r");
        if (b == std::string::npos || line[b] == '#') continue;
        std::istringstream ss(line);
        std::string tok;
        int count = 0;
        double v[4];
        while (ss >> tok) {
            char* end = nullptr;
            const double x = std::strtod(tok.c_str(), &end);
            if (end == tok.c_str() || *end != '\0')
                throw UsageError("line " + std::to_string(lineNo) + ": '" + tok + "' is not a number");
            if (count == 4)
                throw UsageError("line " + std::to_string(lineNo) + ": more than 4 numbers; a point has 1 to 4 coordinates");
            v[count++] = x;
        }
        if (dims == 0) {
            dims = count;
            firstLine = lineNo;
        } else if (count != dims) {
            throw UsageError("line " + std::to_string(lineNo) + ": " + std::to_string(count) + " numbers, but line " +
                             std::to_string(firstLine) + " had " + std::to_string(dims) +
                             "; every point must have the same dimension");
        }
        pts.insert(pts.end(), v, v + count);
    }
    return pts;
}

}  // namespace

CommandSetup sampleCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto opts = std::make_shared<NoiseOptions>();
        addNoiseOptions(sub, *opts, /*requireNoise=*/true);
        sub.footer("Reads points from standard input: one per line, 1-4 numbers separated by white space\n"
                   "(their count is the dimension); blank lines and lines starting with '#' are skipped.\n"
                   "Writes one value per point, %.17g. Non-finite coordinates give 0.\n"
                   "Example: printf '0.3 1.7 -2.2\\n' | voxnoise sample --noise modified --hash pcg");
        return [opts, &sub]() -> int {
            // Reject bad parameters before reading any input.
            NoiseSetup setup = resolveNoiseOptions(sub, *opts);
            // A combination no dimension can run (table + pcg, a period on perlin1985) is refused
            // here, before any input is read; the rest depends on the points' dimension.
            bool someDims = false;
            for (int d = 1; d <= 4; ++d) {
                try {
                    noise::validate(setup.noise, d);
                    someDims = true;
                } catch (const std::invalid_argument&) {
                }
            }
            if (!someDims) {
                try {
                    noise::validate(setup.noise, noise::variantInfo(setup.noise.variant).maxDims);
                } catch (const std::invalid_argument& e) {
                    throw UsageError(e.what());
                }
            }
            int dims = 0;
            size_t firstLine = 0;
            const std::vector<double> pts = readPoints(std::cin, dims, firstLine);
            if (dims == 0) return kExitOk;  // no points, no values
            std::unique_ptr<noise::Fractal> fractal;
            try {
                fractal = std::make_unique<noise::Fractal>(setup.noise, setup.fractal, dims);
            } catch (const std::invalid_argument& e) {
                // The dimension comes from the input: name the line that set it (issue 2's contract).
                throw UsageError("line " + std::to_string(firstLine) + ": " + std::to_string(dims) + " numbers, a " +
                                 std::to_string(dims) + "D point, but " + e.what());
            }
            const size_t n = pts.size() / size_t(dims);
            std::vector<double> out(n);
            std::vector<double> q(static_cast<size_t>(dims));
            for (size_t i = 0; i < n; ++i) {
                for (int a = 0; a < dims; ++a) q[size_t(a)] = pts[i * size_t(dims) + size_t(a)] * setup.frequency;
                out[i] = fractal->eval(q.data());
            }
            std::string buf;
            char tmp[40];
            for (double v : out) {
                std::snprintf(tmp, sizeof tmp, "%.17g\n", v);
                buf += tmp;
            }
            std::fwrite(buf.data(), 1, buf.size(), stdout);
            return kExitOk;
        };
    };
}

}  // namespace voxnoise::tools
