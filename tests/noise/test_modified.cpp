/// @file test_modified.cpp  Tests of modified.h: the spec's spot values and factored == direct.
#include <voxnoise/noise/noise.h>

#include <gtest/gtest.h>

#include <random>

using namespace voxnoise::noise;

namespace {

double evalAt(Hash h, Mode m, Precision prec, std::vector<double> p)
{
    NoiseSpec s;
    s.hash = h;
    s.mode = m;
    s.precision = prec;
    Noise n(s, int(p.size()));
    return n.eval(p.data());
}

}  // namespace

TEST(Modified, SpecSpotValuesDouble)
{
    struct Row {
        Hash h;
        double v[4];
    };
    // ../shared/spec/noise.md, "Spot values of modified_n in double precision".
    const Row rows[] = {
        {Hash::Bbs61, {-0.730464, -0.10918793087999998, -0.1231272597196118, 0.3527657683727874}},
        {Hash::Perm289, {-0.2738399999999999, -0.03723312095999991, -0.21164623011409947, -0.11040312820085771}},
        {Hash::Pcg, {0.730464, -0.53938512096, 0.18683778150133792, -0.24629028311485443}},
    };
    const std::vector<double> p = {0.3, 1.7, -2.2, 5.5};
    for (const Row& r : rows)
        for (int n = 1; n <= 4; ++n)
            EXPECT_NEAR(evalAt(r.h, Mode::Direct, Precision::Double, std::vector<double>(p.begin(), p.begin() + n)),
                        r.v[n - 1], 1e-12)
                << toString(r.h) << " " << n << "D";
}

TEST(Modified, FactoredEqualsDirect)
{
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1e4, 1e4);
    for (Hash h : {Hash::Bbs61, Hash::Perm289, Hash::Pcg})
        for (int n = 3; n <= 4; ++n)
            for (Precision prec : {Precision::Double, Precision::Float}) {
                NoiseSpec s;
                s.hash = h;
                s.precision = prec;
                Noise direct(s, n);
                s.mode = Mode::Factored;
                Noise factored(s, n);
                const double tol = prec == Precision::Double ? 1e-12 : 2e-6;
                double worst = 0;
                for (int i = 0; i < 100000; ++i) {
                    double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                    worst = std::max(worst, std::fabs(direct.eval(p) - factored.eval(p)));
                }
                EXPECT_LE(worst, tol) << toString(h) << " " << n << "D " << toString(prec);
            }
}
