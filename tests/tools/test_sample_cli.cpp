/// @file test_sample_cli.cpp  End-to-end tests of `voxnoise sample`: values, exit codes and messages.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

namespace {

struct Result {
    int code;
    std::string out, err;
};

Result run(const std::string& args, const std::string& input)
{
    const std::string dir = ::testing::TempDir();
    const std::string in = dir + "/vn_in.txt", out = dir + "/vn_out.txt", err = dir + "/vn_err.txt";
    std::ofstream(in) << input;
    const std::string cmd = std::string(VOXNOISE_EXE) + " " + args + " < " + in + " > " + out + " 2> " + err;
    const int status = std::system(cmd.c_str());
    auto slurp = [](const std::string& f) {
        std::ifstream s(f);
        return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
    };
    return {WEXITSTATUS(status), slurp(out), slurp(err)};
}

}  // namespace

TEST(SampleCli, ImprovedReferenceValue)
{
    const Result r = run("sample --noise improved --precision double", "# comment\n\n3.14 42 7\n");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NEAR(std::stod(r.out), 0.13691995878400012, 1e-12);
}

TEST(SampleCli, ChangingColumnCountIsRejectedWithLine)
{
    const Result r = run("sample --noise modified", "1 2 3\n4 5\n");
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(r.out.empty());
    EXPECT_NE(r.err.find("line 2"), std::string::npos) << r.err;
}
