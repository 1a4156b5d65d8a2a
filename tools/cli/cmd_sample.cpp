/// @file cmd_sample.cpp  `voxnoise sample`: evaluate a noise at points from standard input.
///
/// The contract other tools rely on: one point per line, 1-4 numbers (their count is the
/// dimension, the same on every line), blank and '#' lines skipped; one value per point, %.17g.
/// Any bad input exits 2 with the line and the problem, and prints no values.
#include "command.h"
#include "noise_options.h"
#include "sample_input.h"

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace voxnoise::tools {

CommandSetup sampleCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto opts = std::make_shared<NoiseOptions>();
        addNoiseOptions(sub, *opts, /*requireNoise=*/true);
        sub.footer("Reads points from standard input: one per line, 1-4 numbers separated by white space\n"
                   "(their count is the dimension); blank lines and lines starting with '#' are skipped.\n"
                   "A NUL or other control byte, or a line over 4096 bytes, is refused (exit 2) with its line.\n"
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
            // Read every point first, so that a bad line anywhere prints no values at all.
            SampleParser parser;
            readSampleInput(stdin, "standard input", parser);
            const int dims = parser.dims();
            const size_t firstLine = parser.firstPointLine();
            const std::vector<double>& pts = parser.points();
            if (dims == 0) return kExitOk;  // no points, no values
            std::unique_ptr<noise::Fractal> fractal;
            try {
                fractal = std::make_unique<noise::Fractal>(setup.noise, setup.fractal, dims);
            } catch (const std::invalid_argument& e) {
                // The dimension comes from the input: name the line that set it (the input contract of docs/CLI.md).
                throw UsageError("line " + std::to_string(firstLine) + ": " + std::to_string(dims) + " numbers, a " +
                                 std::to_string(dims) + "D point, but " + e.what());
            }
            const size_t n = pts.size() / size_t(dims);
            std::vector<double> out(n);
            std::vector<double> q(pts.size());
            for (size_t i = 0; i < q.size(); ++i) q[i] = pts[i] * setup.frequency;
            fractal->evalPoints(q.data(), n, out.data());  // the batch path: eval's values, exactly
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
