/// @file tolerance_scan.cpp  The measurement behind the table tolerances of gpu/README.md (not a test: prints numbers).
///
/// For each periodic hash of the registry, 2D-4D and r = 4, 16, 32: single-octave modified noise at N random
/// points in [-300, 300]^n, GPU table vs CPU table emulation (in units of R 2^-24) and CPU table
/// vs CPU double (times r^2).  Usage: gpu_tolerance_scan [N] (default 200000).
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/gpu_noise.h>

#include <voxnoise/noise/fractal.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

using namespace voxnoise;

int main(int argc, char** argv)
{
    const size_t n = argc > 1 ? size_t(std::atol(argv[1])) : 200000;
    gpu::GlContext ctx;
    std::printf("%-8s %3s %3s %14s %10s %10s %14s %10s\n", "hash", "dim", "r", "gpu-cputable", "/R2^-24", "tol", "cputable-dbl",
                "*r^2");
    for (noise::Hash h : noise::hashList(true))
        for (int dims = 2; dims <= 4; ++dims)
            for (int r : {4, 16, 32}) {
                noise::NoiseSpec s;
                s.hash = h;
                s.mode = noise::Mode::Table;
                s.tableRes = r;
                noise::FractalSpec none;
                none.kind = noise::FractalKind::None;
                gpu::GpuNoise g(ctx, s, none, dims);
                const noise::Fractal table(s, none, dims);
                noise::NoiseSpec exact = s;
                exact.mode = noise::Mode::Direct;
                exact.precision = noise::Precision::Double;
                const noise::Fractal dbl(exact, none, dims);
                std::mt19937_64 rng(7);
                std::uniform_real_distribution<double> u(-300, 300);
                std::vector<double> pts(n * size_t(dims));
                for (double& p : pts) p = u(rng);
                const std::vector<double> gv = g.evalPoints(pts.data(), n);
                double m1 = 0, m2 = 0;
                for (size_t i = 0; i < n; ++i) {
                    const double tv = table.eval(&pts[i * size_t(dims)]), dv = dbl.eval(&pts[i * size_t(dims)]);
                    m1 = std::max(m1, std::fabs(gv[i] - tv));
                    m2 = std::max(m2, std::fabs(tv - dv));
                }
                const double unit = double(noise::hashPeriod(h)) * std::ldexp(1.0, -24);
                std::printf("%-8s %3d %3d %14.4g %10.3f %10.4g %14.4g %10.3f\n", noise::toString(h), dims, r, m1, m1 / unit,
                            gpu::toleranceFilter(s, dims), m2, m2 * r * r);
            }
    return 0;
}
