/// @file test_sample_cli.cpp  End-to-end tests of `voxnoise sample` (its input contract): values, format, exit codes, messages.
///
/// Each test runs the real binary (VOXNOISE_EXE) through the shell with files for stdin, stdout
/// and stderr, and compares with the library linked into this test.
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>
#include <voxnoise/version.h>

#include "cli_test_util.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace voxnoise::noise;

namespace {

struct Result {
    int code;
    std::string out, err;
};

/// Run `voxnoise <args> < input`; file names carry the pid and a counter, since ctest -j runs
/// the tests of this binary in parallel processes.
Result run(const std::string& args, const std::string& input)
{
    static int counter = 0;
    const std::string base = ::testing::TempDir() + "/vn_cli_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
    const std::string in = base + ".in", out = base + ".out", err = base + ".err";
    std::ofstream(in) << input;
    const std::string cmd = std::string(VOXNOISE_EXE) + " " + args + " < " + in + " > " + out + " 2> " + err;
    const int status = std::system(cmd.c_str());
    Result r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, vtest::slurp(out), vtest::slurp(err)};
    std::remove(in.c_str());
    std::remove(out.c_str());
    std::remove(err.c_str());
    return r;
}

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> r;
    std::istringstream s(text);
    std::string l;
    while (std::getline(s, l)) r.push_back(l);
    return r;
}

std::string fmt17(double v)
{
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

/// Bad input: exit code 2, nothing on stdout, and a message on stderr containing every word.
void expectRefused(const std::string& args, const std::string& input, std::initializer_list<const char*> words)
{
    const Result r = run(args, input);
    EXPECT_EQ(r.code, 2) << "voxnoise " << args << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << "voxnoise " << args << " printed values: " << r.out;
    EXPECT_FALSE(r.err.empty()) << "voxnoise " << args;
    for (const char* w : words) EXPECT_NE(r.err.find(w), std::string::npos) << "voxnoise " << args << ": '" << w << "' missing in: " << r.err;
}

}  // namespace

// ---- values ----

TEST(SampleCli, SpotValuesFromTheSpec)
{
    Result r = run("sample --noise modified --hash pcg --precision double", "0.3 1.7 -2.2\n");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(std::stod(r.out), 0.18683778150133792, 1e-12);
    r = run("sample --noise modified --hash bbs61 --precision double", "0.3 1.7 -2.2 5.5\n0.3\n");
    EXPECT_EQ(r.code, 2) << "a changing dimension is refused";
    r = run("sample --noise modified --precision double", "0.3 1.7 -2.2 5.5\n");  // default hash bbs61
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(std::stod(r.out), 0.3527657683727874, 1e-12);
    r = run("sample --noise modified --hash perm289 --mode factored --precision double", "0.3 1.7 -2.2\n");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(std::stod(r.out), -0.21164623011409947, 1e-12);
    r = run("sample --noise modified --hash pcg", "0.3 1.7\n");  // default precision float
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(std::stod(r.out), -0.53938512096, 2e-6);
    r = run("sample --noise improved --precision double", "# comment\n\n3.14 42 7\n-4.2 10 6\n0.1 0.1 0.1\n0.5 0.5 0.5\n");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto v = lines(r.out);
    ASSERT_EQ(v.size(), 4u);
    EXPECT_NEAR(std::stod(v[0]), 0.13691995878400012, 1e-12);
    EXPECT_NEAR(std::stod(v[1]), 0.14208000000000043, 1e-12);
    EXPECT_NEAR(std::stod(v[2]), 0.1861607143544832, 1e-12);
    EXPECT_NEAR(std::stod(v[3]), -0.25, 1e-12);
}

// Every registered variant, hash, mode, precision and dimension: the command prints exactly the
// library's value, in %.17g, which reads back to the same double.
TEST(SampleCli, EqualsTheLibraryBitForBitInPercent17g)
{
    const std::string input = "0.3 1.7 -2.2 5.5\n-12.75 3.125 1e3 -0.5\n1e9 0.25 -7 2\n";
    const double pts[3][4] = {{0.3, 1.7, -2.2, 5.5}, {-12.75, 3.125, 1e3, -0.5}, {1e9, 0.25, -7, 2}};
    int runs = 0;
    for (const VariantInfo& info : variantRegistry())
        for (Hash h : hashList())
            for (Mode m : {Mode::Direct, Mode::Factored, Mode::Table, Mode::Rows})
                for (Precision prec : {Precision::Float, Precision::Double})
                    for (int n = info.minDims; n <= info.maxDims; ++n) {
                        if (!info.usesHash && h != Hash::Bbs61) continue;
                        NoiseSpec s;
                        s.variant = info.variant;
                        s.hash = h;
                        s.mode = m;
                        s.precision = prec;
                        s.tableRes = 4;
                        try {
                            validate(s, n);
                        } catch (const std::invalid_argument&) {
                            continue;
                        }
                        if (n == 2 && prec == Precision::Double) continue;  // keep the run count modest
                        std::string in, args = std::string("sample --noise ") + info.name + " --mode " + toString(m) +
                                                " --precision " + toString(prec);
                        if (info.usesHash) args += std::string(" --hash ") + toString(h);
                        if (m == Mode::Table) args += " --table-res 4";
                        for (const auto& p : pts) {
                            for (int a = 0; a < n; ++a) in += fmt17(p[a]) + (a + 1 < n ? " " : "\n");
                        }
                        const Result r = run(args, in);
                        ASSERT_EQ(r.code, 0) << args << ": " << r.err;
                        const auto out = lines(r.out);
                        ASSERT_EQ(out.size(), 3u) << args;
                        const Noise noise(s, n);
                        for (int i = 0; i < 3; ++i) {
                            const double want = noise.eval(pts[i]);
                            EXPECT_EQ(out[size_t(i)], fmt17(want)) << args << " point " << i;
                            EXPECT_EQ(std::strtod(out[size_t(i)].c_str(), nullptr), want) << args << " (round trip)";
                        }
                        ++runs;
                    }
    EXPECT_GT(runs, 30);
}

TEST(SampleCli, FractalsEqualTheLibrary)
{
    struct Case {
        const char* kind;
        FractalKind k;
        double octaves, L, gain, footprint, freq;
    };
    const Case cases[] = {{"fbm", FractalKind::Fbm, 4, 2, 0.5, 0, 1},
                          {"turbulence", FractalKind::Turbulence, 3.5, 1.9, 0.6, 0, 2},
                          {"ridged", FractalKind::Ridged, 5, 2.5, 0.45, 0, 0.5},
                          {"fbm", FractalKind::Fbm, 8, 2, 0.5, 0.01, 1}};
    const double pts[2][3] = {{0.3, 1.7, -2.2}, {10.5, -3.25, 7}};
    for (const Case& c : cases) {
        char args[300];
        std::snprintf(args, sizeof args,
                      "sample --noise modified --hash pcg --precision double --fractal %s --octaves %.17g "
                      "--lacunarity %.17g --gain %.17g --frequency %.17g%s",
                      c.kind, c.octaves, c.L, c.gain, c.freq, c.footprint > 0 ? " --footprint 0.01" : "");
        const Result r = run(args, "0.3 1.7 -2.2\n10.5 -3.25 7\n");
        ASSERT_EQ(r.code, 0) << args << ": " << r.err;
        const auto out = lines(r.out);
        ASSERT_EQ(out.size(), 2u);
        NoiseSpec ns;
        ns.hash = Hash::Pcg;
        ns.precision = Precision::Double;
        FractalSpec fs;
        fs.kind = c.k;
        fs.octaves = c.octaves;
        fs.lacunarity = c.L;
        fs.gain = c.gain;
        fs.footprint = c.footprint;
        const Fractal fr(ns, fs, 3);
        for (int i = 0; i < 2; ++i) {
            const double q[3] = {pts[i][0] * c.freq, pts[i][1] * c.freq, pts[i][2] * c.freq};
            EXPECT_EQ(std::strtod(out[size_t(i)].c_str(), nullptr), fr.eval(q)) << args;
        }
    }
}

TEST(SampleCli, PeriodLoopsInW)
{
    const Result r = run("sample --noise modified --hash pcg --period 0,0,0,48 --fractal fbm --octaves 3",
                         "0.3 1.7 -2.2 5.5\n0.3 1.7 -2.2 53.5\n0.3 1.7 -2.2 6.5\n");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto v = lines(r.out);
    ASSERT_EQ(v.size(), 3u);
    EXPECT_EQ(v[0], v[1]);
    EXPECT_NE(v[0], v[2]);
}

TEST(SampleCli, BlankAndCommentLinesAreSkipped)
{
    const Result r = run("sample --noise modified --precision double",
                         "# header\n\n   \n\t\n0.3 1.7 -2.2\n  # indented comment\n#0 0 0 0 0\n1 2 3\r\n\n4.5\t5.5  6.5\n");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto v = lines(r.out);
    ASSERT_EQ(v.size(), 3u) << r.out;
    EXPECT_NEAR(std::stod(v[0]), -0.1231272597196118, 1e-12);
    EXPECT_EQ(std::stod(v[1]), 0.0) << "a lattice point of gradient noise";
    const Result empty = run("sample --noise modified", "# nothing\n\n");
    EXPECT_EQ(empty.code, 0) << empty.err;
    EXPECT_TRUE(empty.out.empty());
}

TEST(SampleCli, NonFiniteCoordinatesGiveZero)
{
    const Result r = run("sample --noise modified --precision double", "nan 1 2\n1 inf 2\n1 2 -inf\n0.3 1.7 -2.2\n");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto v = lines(r.out);
    ASSERT_EQ(v.size(), 4u);
    EXPECT_EQ(v[0], "0");
    EXPECT_EQ(v[1], "0");
    EXPECT_EQ(v[2], "0");
    EXPECT_NE(v[3], "0");
}

TEST(SampleCli, VersionAndHelp)
{
    Result r = run("--version", "");
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find(VOXNOISE_VERSION_STRING), std::string::npos) << r.out;
    r = run("--help", "");
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("sample"), std::string::npos) << r.out;
    r = run("sample --help", "");
    EXPECT_EQ(r.code, 0);
    for (const char* opt : {"--noise", "--hash", "--mode", "--table-res", "--precision", "--period", "--frequency", "--fractal",
                            "--octaves", "--lacunarity", "--gain"})
        EXPECT_NE(r.out.find(opt), std::string::npos) << opt << " missing from sample --help";
    EXPECT_TRUE(r.err.empty()) << r.err;
}

// ---- bad input: exit 2, no values, a message naming the line and the problem ----

TEST(SampleCli, ColumnCountErrorsNameTheLine)
{
    expectRefused("sample --noise modified", "1 2 3\n4 5\n", {"line 2", "2 numbers", "line 1", "3"});
    expectRefused("sample --noise modified", "# c\n\n1 2\n\n0.5 0.5\n1 2 3\n", {"line 6", "3 numbers", "line 3"});
    expectRefused("sample --noise modified", "1 2 3 4 5\n", {"line 1", "more than 4"});
    expectRefused("sample --noise modified", "0 0\n1 2 3 4 5 6\n", {"line 2", "more than 4"});
}

TEST(SampleCli, NonNumbersNameTheLineAndTheToken)
{
    expectRefused("sample --noise modified", "1 2 x\n", {"line 1", "'x'", "not a number"});
    expectRefused("sample --noise modified", "0.5 0.5 0.5\n1 2 3\n1 2 3abc\n", {"line 3", "'3abc'"});
    expectRefused("sample --noise modified", "1,2,3\n", {"line 1", "'1,2,3'"});
    expectRefused("sample --noise value-cubic", "\n\n# c\n1 2 --\n", {"line 4", "'--'"});
}

TEST(SampleCli, UnknownNamesAreRefused)
{
    expectRefused("sample --noise simplex", "1 2 3\n", {"simplex", "modified"});
    expectRefused("sample --noise modified --hash md5", "1 2 3\n", {"md5", "bbs61"});
    expectRefused("sample --noise modified --mode fast", "1 2 3\n", {"fast", "factored"});
    expectRefused("sample --noise modified --precision half", "1 2 3\n", {"half", "double"});
    expectRefused("sample --noise modified --fractal billow", "1 2 3\n", {"billow", "fbm"});
    expectRefused("sample", "1 2 3\n", {"--noise"});
    expectRefused("sample --noise modified --no-such-option", "1 2 3\n", {"no-such-option"});
    expectRefused("nosuchcommand", "", {"unknown command 'nosuchcommand'"});
}

TEST(SampleCli, ModesAndDimensionsTheVariantLacks)
{
    expectRefused("sample --noise modified --mode factored", "1 2\n", {"line 1", "factored", "2D"});
    expectRefused("sample --noise modified --mode factored", "# x\n0.5\n", {"line 2", "factored", "1D"});
    expectRefused("sample --noise modified --mode table", "0.5\n", {"line 1", "table", "1D"});
    expectRefused("sample --noise perlin1985", "\n1 2 3 4\n", {"line 2", "perlin1985", "4D"});
    expectRefused("sample --noise modified --mode table --hash pcg", "1 2 3\n", {"table", "pcg"});
    expectRefused("sample --noise modified --mode table --hash pcg", "", {"table", "pcg"});  // before any input
    expectRefused("sample --noise improved --mode factored", "1 2 3\n", {"factored", "improved"});
    expectRefused("sample --noise value-linear --mode table", "1 2 3\n", {"table", "value-linear"});
    expectRefused("sample --noise improved --hash pcg", "1 2 3\n", {"improved", "--hash"});
    expectRefused("sample --noise perlin1985 --hash bbs61", "1 2 3\n", {"perlin1985", "--hash"});
    expectRefused("sample --noise modified --mode table --table-res 0", "1 2 3\n", {"resolution", "0"});
    expectRefused("sample --noise modified --mode table --table-res 300", "1 2 3\n", {"resolution", "300"});
    expectRefused("sample --noise modified --table-res 8", "1 2 3\n", {"--table-res", "table"});
}

TEST(SampleCli, BadPeriodsAreRefused)
{
    expectRefused("sample --noise modified --period 1,x", "1 2 3\n", {"--period", "'x'"});
    expectRefused("sample --noise modified --period 0,0,-3", "1 2 3\n", {"--period", "axis 3"});
    expectRefused("sample --noise modified --period 2.5", "1 2 3\n", {"--period", "axis 1", "whole number"});
    expectRefused("sample --noise modified --period 1,2,3,4,5", "1 2 3 4\n", {"--period", "at most 4"});
    expectRefused("sample --noise modified --period 0,inf", "1 2 3\n", {"--period", "inf"});
    expectRefused("sample --noise modified --period ''", "1 2 3\n", {"--period"});
    expectRefused("sample --noise modified --period 0,0,0,48", "1 2 3\n", {"line 1", "axis 4", "3D"});
    expectRefused("sample --noise improved --period 0,0,0,5", "1 2 3 4\n", {"improved", "period"});
    expectRefused("sample --noise perlin1985 --period 4", "1 2 3\n", {"perlin1985", "period"});
    expectRefused("sample --noise modified --mode table --period 5", "1 2 3\n", {"table", "period"});
    expectRefused("sample --noise modified --period 0,0,48 --fractal fbm --lacunarity 2.5", "1 2 3\n",
                  {"lacunarity", "2.5"});
}

TEST(SampleCli, BadNumbersInOptionsAreRefused)
{
    for (const char* f : {"nan", "inf", "-inf", "0", "-2"})
        expectRefused(std::string("sample --noise modified --frequency ") + f, "1 2 3\n", {"--frequency"});
    expectRefused("sample --noise modified --frequency abc", "1 2 3\n", {"--frequency"});
    expectRefused("sample --noise modified --fractal fbm --octaves nan", "1 2 3\n", {"octaves"});
    expectRefused("sample --noise modified --fractal fbm --octaves 0", "1 2 3\n", {"octaves"});
    expectRefused("sample --noise modified --fractal fbm --lacunarity inf", "1 2 3\n", {"lacunarity"});
    expectRefused("sample --noise modified --fractal fbm --gain -1", "1 2 3\n", {"gain"});
    expectRefused("sample --noise modified --fractal fbm --footprint nan", "1 2 3\n", {"footprint"});
    expectRefused("sample --noise modified --octaves 3", "1 2 3\n", {"--octaves", "--fractal"});
}
