/// @file test_exit_codes.cpp  One exit-code convention for every command of voxnoise, voxnoise-gpu and
/// voxnoise-render (tools/cli/runner.h), and `voxnoise sample` on hostile standard input.
///
/// 0 success; 2 bad input or usage (unknown command, bad option, missing input file, out-of-range
/// index); 1 failure while working.  Never a signal, never more than 4 KiB on standard error.
#include "process_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

using vtest::Proc;
using vtest::runProcess;

namespace {

const std::string kExe = VOXNOISE_EXE;

/// The messages every failing run must obey: exit code, no signal, short stderr without colour codes.
void expectRefusal(const Proc& p, int code, const std::string& what, std::initializer_list<const char*> words = {})
{
    EXPECT_EQ(p.signal, 0) << what << " died of signal " << p.signal;
    EXPECT_EQ(p.code, code) << what << "\nstderr: " << p.err;
    EXPECT_LE(p.err.size(), 4096u) << what;
    EXPECT_EQ(p.err.find('\x1b'), std::string::npos) << what << ": terminal escape codes in " << p.err;
    EXPECT_FALSE(p.err.empty()) << what << ": no message";
    for (const char* w : words) EXPECT_NE(p.err.find(w), std::string::npos) << what << ": '" << w << "' missing in: " << p.err;
}

std::vector<std::string> commands()
{
    std::vector<std::string> c = {"sample"};
#ifdef VOXNOISE_TEST_HAVE_VOLUMES
    for (const char* n : {"cloud", "info", "merge", "farm", "report", "displace"}) c.push_back(n);
#endif
#ifdef VOXNOISE_TEST_HAVE_GPU
    c.push_back("crosscheck");
#endif
#ifdef VOXNOISE_TEST_HAVE_RENDER
    for (const char* n : {"render", "slice"}) c.push_back(n);
#endif
    return c;
}

}  // namespace

TEST(ExitCodes, UnknownCommandSuggestsTheNearest)
{
    const vtest::TempDir dir("unknown");
    Proc p = runProcess({kExe, "sampel"}, dir.path);
    expectRefusal(p, 2, "voxnoise sampel", {"unknown command 'sampel'", "did you mean 'sample'?", "voxnoise --help"});
#ifdef VOXNOISE_TEST_HAVE_VOLUMES
    p = runProcess({kExe, "clod"}, dir.path);
    expectRefusal(p, 2, "voxnoise clod", {"unknown command 'clod'; did you mean 'cloud'? (voxnoise --help lists the commands)"});
#endif
    // Nothing near: no suggestion, but still the pointer to --help.
    p = runProcess({kExe, "xyzzy-frobnicate"}, dir.path);
    expectRefusal(p, 2, "voxnoise xyzzy-frobnicate", {"unknown command 'xyzzy-frobnicate'", "--help"});
    EXPECT_EQ(p.err.find("did you mean"), std::string::npos) << p.err;
    EXPECT_TRUE(p.out.empty());
#ifdef VOXNOISE_TEST_HAVE_RENDER
    p = runProcess({VOXNOISE_RENDER_EXE, "slcie"}, dir.path);
    expectRefusal(p, 2, "voxnoise-render slcie", {"unknown command 'slcie'", "did you mean 'slice'?"});
#endif
#ifdef VOXNOISE_TEST_HAVE_GPU
    p = runProcess({VOXNOISE_GPU_EXE, "crosschek"}, dir.path);
    expectRefusal(p, 2, "voxnoise-gpu crosschek", {"unknown command 'crosschek'", "did you mean 'crosscheck'?"});
#endif
}

TEST(ExitCodes, NoCommandPrintsTheCommandListAndExits2)
{
    const vtest::TempDir dir("nocommand");
    const Proc p = runProcess({kExe}, dir.path);
    expectRefusal(p, 2, "voxnoise", {"sample", "Exit status: 0 success, 2 bad input or usage"});
    for (const std::string& c : commands()) EXPECT_NE(p.err.find(c), std::string::npos) << c << " missing in " << p.err;
}

TEST(ExitCodes, BadOptionOfEveryCommandExits2AndPointsToItsHelp)
{
    const vtest::TempDir dir("badoption");
    for (const std::string& c : commands()) {
        const Proc p = runProcess({kExe, c, "--no-such-option-at-all"}, dir.path);
        expectRefusal(p, 2, "voxnoise " + c + " --no-such-option-at-all", {"--no-such-option-at-all"});
        EXPECT_NE(p.err.find("voxnoise " + c), std::string::npos) << c << ": " << p.err;
        EXPECT_NE(p.err.find("--help"), std::string::npos) << c << ": " << p.err;
        EXPECT_TRUE(p.out.empty()) << c << ": " << p.out;
    }
    const Proc top = runProcess({kExe, "--no-such-option-at-all"}, dir.path);
    expectRefusal(top, 2, "voxnoise --no-such-option-at-all", {"--help"});
}

TEST(ExitCodes, EveryHelpStatesTheConvention)
{
    const vtest::TempDir dir("help");
    const std::string convention =
        "Exit status: 0 success, 2 bad input or usage, 1 failure while working (I/O error, disk full, GL failure).";
    Proc p = runProcess({kExe, "--help"}, dir.path);
    EXPECT_EQ(p.code, 0);
    EXPECT_NE(p.out.find(convention), std::string::npos) << p.out;
    std::vector<std::vector<std::string>> helps;
    for (const std::string& c : commands()) helps.push_back({c});
#ifdef VOXNOISE_TEST_HAVE_VOLUMES
    helps.push_back({"farm", "slurm"});
    helps.push_back({"farm", "status"});
    helps.push_back({"report", "accuracy"});
    helps.push_back({"report", "stability"});
    helps.push_back({"report", "figure"});
#endif
#ifdef VOXNOISE_TEST_HAVE_RENDER
    helps.push_back({"plot"});  // voxnoise-render's own
#endif
    for (const auto& h : helps) {
        const bool own = h[0] == "plot";
        std::vector<std::string> argv = {own ? std::string(VOXNOISE_RENDER_EXE) : kExe};
        argv.insert(argv.end(), h.begin(), h.end());
        argv.push_back("--help");
        p = runProcess(argv, dir.path);
        const std::string what = h[0] + (h.size() > 1 ? " " + h[1] : "") + " --help:\n" + p.out;
        EXPECT_EQ(p.code, 0) << h[0] << ": " << p.err;
        const size_t at = p.out.find(convention);
        EXPECT_NE(at, std::string::npos) << what;
        EXPECT_EQ(p.out.find("Exit status:", at + 1), std::string::npos) << "the exit status twice: " << what;
        EXPECT_EQ(p.out.find("Run '"), std::string::npos) << "the top level's footer: " << what;
        // The usage line names what the user ran: voxnoise, also where a sibling executable answers.
        const std::string usage = "Usage: " + std::string(own ? "voxnoise-render" : "voxnoise") + " " + h[0] + " ";
        EXPECT_NE(p.out.find(usage), std::string::npos) << what;
        EXPECT_EQ(p.out.find(own ? "voxnoise-gpu" : "Usage: voxnoise-"), std::string::npos) << what;
    }
}

TEST(ExitCodes, MissingInputFilesExit2AndNameTheFile)
{
    const vtest::TempDir dir("missing");
    const std::string missing = dir.path + "/no-such-file";
    auto check = [&](std::vector<std::string> args, const std::string& file) {
        std::vector<std::string> argv = {kExe};
        argv.insert(argv.end(), args.begin(), args.end());
        const Proc p = runProcess(argv, dir.path);
        std::string what = "voxnoise";
        for (const auto& a : args) what += " " + a;
        expectRefusal(p, 2, what, {file.c_str()});
    };
#ifdef VOXNOISE_TEST_HAVE_VOLUMES
    check({"info", missing + ".vdb"}, missing + ".vdb");
    check({"merge", missing}, missing);
    check({"cloud", missing + ".json", "-o", dir.path + "/out"}, missing + ".json");
    check({"cloud", missing + ".json", "--print-scene"}, missing + ".json");
#endif
#ifdef VOXNOISE_TEST_HAVE_GPU
    check({"crosscheck", "--mesh", missing + ".obj"}, missing + ".obj");
#endif
#ifdef VOXNOISE_TEST_HAVE_RENDER
    check({"slice", missing + ".vdb"}, missing + ".vdb");
    check({"render", missing + ".vdb", "-o", dir.path + "/r.png"}, missing + ".vdb");
    check({"render", "--mesh", missing + ".obj", "-o", dir.path + "/r.png"}, missing + ".obj");
    check({"displace", "--mesh", missing + ".obj", "-o", dir.path + "/d.obj"}, missing + ".obj");
#endif
    EXPECT_EQ(vtest::listFiles(dir.path).size(), 0u) << "a failed run left output";
}

#if defined(VOXNOISE_TEST_HAVE_RENDER) && defined(VOXNOISE_TEST_HAVE_VOLUMES)
TEST(ExitCodes, SliceIndexOutsideTheGridExits2)
{
    const vtest::TempDir dir("sliceindex");
    vtest::writeFile(dir.path + "/s.json",
                     R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.1},
                         "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.8, "height": {"enabled": false}},
                         "animation": {"frames": [1, 1], "evolution": 0}})");
    Proc p = runProcess({kExe, "cloud", dir.path + "/s.json", "-o", dir.path + "/out", "--quiet"}, dir.path);
    ASSERT_EQ(p.code, 0) << p.err;
    const std::string vdb = dir.path + "/out/cloud_0001.vdb";
    p = runProcess({kExe, "slice", vdb, "--index", "5000", "-o", dir.path + "/far.png"}, dir.path);
    expectRefusal(p, 2, "voxnoise slice --index 5000", {"5000"});
    EXPECT_FALSE(vtest::exists(dir.path + "/far.png"));
    p = runProcess({kExe, "slice", vdb, "--axis", "w"}, dir.path);
    expectRefusal(p, 2, "voxnoise slice --axis w", {"--axis"});
}
#endif

// ---- `voxnoise sample` on hostile standard input: exit 0 or 2, never a signal ----

TEST(SampleInput, ControlBytesAndOverlongLinesNameTheLine)
{
    const vtest::TempDir dir("sample");
    auto sample = [&](const std::string& input) {
        vtest::writeFile(dir.path + "/in", input);
        return runProcess({kExe, "sample", "--noise", "modified"}, dir.path, dir.path + "/in");
    };
    Proc p = sample(std::string("0.1 0.2 0.3\n1 2\0 3\n", 19));
    expectRefusal(p, 2, "a NUL byte", {"line 2", "NUL"});
    EXPECT_TRUE(p.out.empty()) << p.out;
    p = sample(std::string("# comment with a NUL \0 here\n1 2 3\n", 35));
    expectRefusal(p, 2, "a NUL in a comment", {"line 1", "NUL"});
    p = sample("1 2 3\n4 5 \x1b[31m6\n");
    expectRefusal(p, 2, "an escape byte", {"line 2", "0x1b"});
    p = sample("1 2 3\n" + std::string(100000, '1') + "\n");
    expectRefusal(p, 2, "a 100000-byte line", {"line 2", "longer than 4096"});
    p = sample("1 2 3\n4 5 6");  // no final newline: still a point
    EXPECT_EQ(p.code, 0) << p.err;
    EXPECT_EQ(std::count(p.out.begin(), p.out.end(), '\n'), 2) << p.out;
    p = sample("1 2 3\r\n4 5 6\r\n");  // CRLF
    EXPECT_EQ(p.code, 0) << p.err;
    EXPECT_EQ(std::count(p.out.begin(), p.out.end(), '\n'), 2) << p.out;
    p = sample("1e999 -1e999 1e-999\n");  // out of range: infinities give 0 (documented), not a crash
    EXPECT_EQ(p.code, 0) << p.err;
}

TEST(SampleInput, RandomAndDamagedInputExit0Or2)
{
    const vtest::TempDir dir("samplecorpus");
    std::mt19937 rng(16);
    std::vector<std::string> corpus = {
        "",
        std::string(1, '\0'),
        std::string(4096, '\0'),
        "1 2 3\n4 5",
        "1 2 3\n4 5 6 7\n",
        "0x1p3 inf nan\n",
        "99999999999999999999999999999999999999999999999999999999 1 2\n",
        "-0 +0 .5\n",
        "1 2 3\n\xff\xfe\n",
        "\xef\xbb\xbf" "1 2 3\n",  // a UTF-8 byte-order mark
        "1 2 3\n1 2 3\n1 2",
        std::string(5000, ' ') + "1\n",
        "#\n#\n\n\n",
    };
    for (int i = 0; i < 24; ++i) {
        std::string s(size_t(rng() % 600), '\0');
        for (char& c : s) c = char(rng() % 256);
        corpus.push_back(s);
    }
    for (int i = 0; i < 8; ++i) {  // printable but wrong
        std::string s(size_t(rng() % 300), ' ');
        for (char& c : s) c = "0123456789 .-+eE\n\t#x"[rng() % 20];
        corpus.push_back(s);
    }
    for (size_t i = 0; i < corpus.size(); ++i) {
        vtest::writeFile(dir.path + "/in", corpus[i]);
        const Proc p = runProcess({kExe, "sample", "--noise", "modified", "--fractal", "fbm"}, dir.path, dir.path + "/in");
        EXPECT_EQ(p.signal, 0) << "input " << i;
        EXPECT_TRUE(p.code == 0 || p.code == 2) << "input " << i << ": exit " << p.code << ": " << p.err;
        EXPECT_LE(p.err.size(), 4096u) << "input " << i;
        if (p.code == 2) {
            EXPECT_TRUE(p.out.empty()) << "input " << i << " printed values and failed";
            EXPECT_NE(p.err.find("line "), std::string::npos) << "input " << i << ": " << p.err;
        }
    }
}

TEST(SampleInput, FullStandardOutputExits1)
{
    const vtest::TempDir dir("samplefull");
    vtest::writeFile(dir.path + "/in", "1 2 3\n");
    const Proc p = runProcess({kExe, "sample", "--noise", "modified"}, dir.path, dir.path + "/in", "/dev/full");
    expectRefusal(p, 1, "sample > /dev/full", {"standard output"});
}
