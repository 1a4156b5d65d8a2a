/// @file test_stability.cpp  Every case of the stability suite (tools/report/stability.h) is a test: all its rows must pass.
#include "report/stability.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <ostream>
#include <string>
#include <unistd.h>

namespace voxnoise::report {
// gtest prints a parameter in the test's name; the case id says which case it is.
void PrintTo(const StabilityCase& c, std::ostream* os) { *os << c.id; }
}  // namespace voxnoise::report

namespace {

using voxnoise::report::StabilityCase;

std::string scratch()
{
    static const std::string dir = [] {
        std::string t = "/tmp/voxnoise-test-stability-" + std::to_string(getpid()) + "-XXXXXX";
        return std::string(mkdtemp(t.data()));
    }();
    return dir;
}

class Stability : public ::testing::TestWithParam<StabilityCase> {};

TEST_P(Stability, EveryRowPasses)
{
    voxnoise::report::StabilityContext ctx;
    ctx.voxnoiseExe = VOXNOISE_EXE;
    ctx.scratchDir = scratch();
    const auto rows = voxnoise::report::runStabilityCase(GetParam(), ctx);
    ASSERT_FALSE(rows.empty());
    for (const auto& r : rows) {
        EXPECT_TRUE(r.pass) << r.id << "\n  property: " << r.property << "\n  measured: " << r.value;
        // A passing row's value does not read as a failure ("NOT usable | pass").
        EXPECT_EQ(r.value.find("NOT "), std::string::npos) << r.id << ": " << r.value;
    }
}

std::string caseName(const ::testing::TestParamInfo<StabilityCase>& info)
{
    std::string n = info.param.id;
    for (char& c : n)
        if (!isalnum(static_cast<unsigned char>(c))) c = '_';
    return n;
}

INSTANTIATE_TEST_SUITE_P(Suite, Stability, ::testing::ValuesIn(voxnoise::report::stabilityCases()), caseName);

TEST(StabilityHarness, AFailingCaseBecomesAFailingRow)
{
    // The harness must not swallow an exception as a pass.
    const StabilityCase broken{"broken", "test", [](voxnoise::report::StabilityContext&) -> std::vector<voxnoise::report::StabilityRow> {
                                   throw std::runtime_error("boom");
                               }};
    voxnoise::report::StabilityContext ctx;
    const auto rows = voxnoise::report::runStabilityCase(broken, ctx);
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_FALSE(rows[0].pass);
    EXPECT_NE(rows[0].value.find("boom"), std::string::npos);
}

TEST(StabilityHarness, CliRowsFailWithoutTheBinary)
{
    voxnoise::report::StabilityContext ctx;
    ctx.voxnoiseExe = "/nonexistent/voxnoise";
    ctx.scratchDir = scratch();
    for (const auto& c : voxnoise::report::stabilityCases()) {
        if (c.id != "cli") continue;
        const auto rows = voxnoise::report::runStabilityCase(c, ctx);
        int failed = 0;
        for (const auto& r : rows) failed += !r.pass;
        EXPECT_EQ(failed, int(rows.size())) << "a missing binary must fail every CLI row";
    }
}

}  // namespace
