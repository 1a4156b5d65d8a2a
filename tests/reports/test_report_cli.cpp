/// @file test_report_cli.cpp  `voxnoise report stability|accuracy` end to end: exit codes, files, columns.
#include "report/accuracy.h"
#include "report/report_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace {

std::string tmpDir(const std::string& what)
{
    std::string t = "/tmp/voxnoise-test-report-" + what + "-" + std::to_string(getpid()) + "-XXXXXX";
    return std::string(mkdtemp(t.data()));
}

std::vector<std::string> lines(const std::string& file)
{
    std::ifstream f(file);
    std::vector<std::string> out;
    std::string l;
    while (std::getline(f, l)) out.push_back(l);
    return out;
}

std::string exeDir()
{
    const std::string exe = VOXNOISE_EXE;
    return exe.substr(0, exe.rfind('/') + 1);
}

TEST(ReportCli, StabilityWritesEveryRowAndPasses)
{
    const std::string dir = tmpDir("stability");
    const auto r = voxnoise::report::runProcess({VOXNOISE_EXE, "report", "stability", "-o", dir}, "");
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    const auto csv = lines(dir + "/stability.csv");
    ASSERT_GT(csv.size(), 50u) << "the suite has well over 50 rows";
    EXPECT_EQ(csv[0], "id,group,property,value,pass");
    for (size_t i = 1; i < csv.size(); ++i) {
        EXPECT_EQ(csv[i].substr(csv[i].size() - 5), ",pass") << csv[i];
    }
    const auto md = lines(dir + "/stability.md");
    ASSERT_FALSE(md.empty());
    EXPECT_EQ(md[0].rfind("# Numerical stability", 0), 0u);
    std::ifstream mdf(dir + "/stability.md");
    std::stringstream ss;
    ss << mdf.rdbuf();
    EXPECT_NE(ss.str().find("Command: `voxnoise report stability -o " + dir + "`"), std::string::npos);
    EXPECT_NE(ss.str().find("Machine: "), std::string::npos);
}

TEST(ReportCli, AccuracyQuickWritesCsvMdAndPlot)
{
    const std::string dir = tmpDir("accuracy");
    const auto r = voxnoise::report::runProcess({VOXNOISE_EXE, "report", "accuracy", "-o", dir, "--quick"}, "");
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    const auto csv = lines(dir + "/accuracy.csv");
    ASSERT_GT(csv.size(), 12u);
    std::string head;
    for (const auto& c : voxnoise::report::accuracyColumns()) head += (head.empty() ? "" : ",") + c;
    EXPECT_EQ(csv[0], head);
    std::string all;
    for (const auto& l : csv) all += l + "\n";
    for (const char* p : {"double direct,", "float batch,", "table r=2,", "table r=64,", "half storage,", "band limit on,"})
        EXPECT_NE(all.find(std::string("\n") + p), std::string::npos) << p;
    struct stat st{};
    ASSERT_EQ(stat((dir + "/accuracy.md").c_str(), &st), 0);
    EXPECT_GT(st.st_size, 500);
    if (access((exeDir() + "voxnoise-render").c_str(), X_OK) == 0) {
        ASSERT_EQ(stat((dir + "/accuracy.png").c_str(), &st), 0) << r.out;
        EXPECT_GT(st.st_size, 10000) << "a chart with labels is not a blank image";
    }
}

TEST(ReportCli, BadSceneAndBadFolderAreRejected)
{
    const std::string dir = tmpDir("bad");
    voxnoise::report::writeText(dir + "/bad.json", "{\"domain\": {\"voxelSize\": 0}}\n");
    auto r = voxnoise::report::runProcess({VOXNOISE_EXE, "report", "accuracy", dir + "/bad.json", "-o", dir}, "");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/domain/voxelSize"), std::string::npos) << r.err;
    r = voxnoise::report::runProcess({VOXNOISE_EXE, "report", "stability", "-o", dir + "/bad.json/sub"}, "");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("bad.json"), std::string::npos) << r.err;
    r = voxnoise::report::runProcess({VOXNOISE_EXE, "report"}, "");
    EXPECT_EQ(r.code, 2) << "a subcommand is required";
}

}  // namespace
