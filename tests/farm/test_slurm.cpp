/// @file test_slurm.cpp  voxnoise farm on a real single-node Slurm cluster (munged, slurmctld, slurmd on localhost).
///
/// The fixture starts the cluster with scripts/slurm-local.sh (as root, or through sudo) and stops it
/// afterwards; a machine without slurm-wlm and munge fails here with the package names, by design.
#include "farm_util.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <thread>

using namespace farmtest;

namespace {

std::string gClusterDir;

std::string sh(const std::string& cmd)
{
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    char buf[4096];
    size_t n;
    while (p && (n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    if (p) pclose(p);
    return out;
}

/// Wait until none of this test's jobs is queued or running (bounded).
bool waitForQueue(int seconds)
{
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (sh("squeue -h -o %i 2>/dev/null").empty()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
    }
    return false;
}

}  // namespace

class Slurm : public ::testing::Test {
protected:
    static void SetUpTestSuite()
    {
        gClusterDir = ::testing::TempDir() + "/voxnoise_slurm_" + std::to_string(::getpid());
        const std::string out =
            sh("bash '" + std::string(VOXNOISE_SOURCE_DIR) + "/scripts/slurm-local.sh' start '" + gClusterDir + "' 2>&1");
        setenv("SLURM_CONF", (gClusterDir + "/slurm.conf").c_str(), 1);
        ASSERT_NE(out.find("export SLURM_CONF="), std::string::npos) << "the local Slurm cluster did not start:\n" << out;
    }
    static void TearDownTestSuite()
    {
        sh("scancel -u \"$(id -un)\" 2>/dev/null; bash '" + std::string(VOXNOISE_SOURCE_DIR) + "/scripts/slurm-local.sh' stop '" +
           gClusterDir + "' 2>&1");
    }
};

TEST_F(Slurm, JobArrayOfFramesAndTilesEqualsLocalRun)
{
    const std::string dir = tempDir("slurm");
    const std::string scene = writeScene(dir, 0.05);
    Result r = run("farm slurm " + scene + " -o " + dir + "/farm_out --tiles 2", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("8 array tasks"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("submitted merge job"), std::string::npos) << r.out;
    ASSERT_TRUE(waitForQueue(180)) << sh("squeue");
    r = run("farm status " + dir + "/farm_out", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("frames complete 4/4"), std::string::npos) << r.out << sh("cat " + dir + "/farm_out/farm/logs/*.log");
    ASSERT_EQ(run("cloud " + scene + " -o " + dir + "/local --quiet", dir).code, 0);
    for (int f = 1; f <= 4; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "/cloud_%04d.vdb", f);
        auto a = readDensity(dir + "/local" + name);
        auto b = readDensity(dir + "/farm_out" + name);
        EXPECT_TRUE(sameGrid(*a, *b)) << "frame " << f;
    }
    // Submitting again finds everything complete.
    r = run("farm slurm " + scene + " -o " + dir + "/farm_out --tiles 2", dir);
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("nothing to submit"), std::string::npos) << r.out;
}

TEST_F(Slurm, CancelledTaskIsResubmittedAndCompletesTheSet)
{
    const std::string dir = tempDir("cancel");
    const std::string scene = writeScene(dir, 0.05);
    // Four tasks on two CPUs: the last one (frame 2, tile 2) is still pending when it is cancelled.
    Result r = run("farm slurm " + scene + " -o " + dir + "/out --tiles 2 --frames 1-2", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string state = slurp(dir + "/out/farm/farm.json");
    const size_t k = state.find("\"array_job\": \"");
    ASSERT_NE(k, std::string::npos) << state;
    const std::string job = state.substr(k + 14, state.find('"', k + 14) - (k + 14));
    sh("scancel " + job + "_3 2>&1");
    ASSERT_TRUE(waitForQueue(180)) << sh("squeue");
    r = run("farm status " + dir + "/out", dir);
    // The merge depended on every task (afterok), so Slurm dropped it: 3 tiles done, no frame merged.
    EXPECT_NE(r.out.find("done 3,"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frames complete 0/2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("missing: frame 2 tile 2 (log: " + dir + "/out/farm/logs/task_" + job + "_3.log)"), std::string::npos)
        << r.out;
    // Each submission's tasks log under its own job: the resubmitted task (array index 0 again)
    // leaves the first submission's task 0 log as it was.
    const std::string firstLog = dir + "/out/farm/logs/task_" + job + "_0.log";
    ASSERT_TRUE(std::filesystem::exists(firstLog)) << sh("ls " + dir + "/out/farm/logs");
    const std::string firstLogText = slurp(firstLog);
    // Resubmit: only the cancelled task and the merge run.
    r = run("farm slurm " + scene + " -o " + dir + "/out --tiles 2 --frames 1-2", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("1 array tasks"), std::string::npos) << r.out;
    ASSERT_TRUE(waitForQueue(180)) << sh("squeue");
    r = run("farm status " + dir + "/out", dir);
    EXPECT_NE(r.out.find("frames complete 2/2"), std::string::npos) << r.out;
    EXPECT_EQ(slurp(firstLog), firstLogText);
    EXPECT_EQ(sh("ls " + dir + "/out/farm/logs | grep -c '^task_.*_0.log$'"), "2\n") << sh("ls " + dir + "/out/farm/logs");
}

// Without a usable Slurm configuration sbatch fails on stderr: the error says what it said. (An
// empty slurm.conf fails at once; a missing one only after sbatch's 60 s of retries.)
TEST(Farm, SbatchFailureSaysWhatSbatchSaid)
{
    const std::string dir = tempDir("noconf");
    const std::string scene = writeScene(dir, 0.05);
    std::ofstream(dir + "/empty-slurm.conf").flush();
    setenv("SLURM_CONF", (dir + "/empty-slurm.conf").c_str(), 1);
    const Result r = run("farm slurm " + scene + " -o " + dir + "/o --frames 1", dir);
    unsetenv("SLURM_CONF");
    EXPECT_EQ(r.code, 1) << r.err;
    const size_t at = r.err.find("sbatch failed: ");
    ASSERT_NE(at, std::string::npos) << r.err;
    EXPECT_GT(r.err.size(), at + 15 + 10) << "nothing after 'sbatch failed:': " << r.err;
    EXPECT_NE(r.err.find("--dry-run"), std::string::npos) << r.err;
}

TEST(Farm, DryRunPrintsTheScriptsAndBadInputIsRefused)
{
    const std::string dir = tempDir("dry");
    const std::string scene = writeScene(dir, 0.05);
    Result r = run("farm slurm " + scene + " -o " + dir + "/o --tiles 3 --frames 2-3 --partition gpu --mem 2G --dry-run", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("#SBATCH --partition=gpu"), std::string::npos);
    EXPECT_NE(r.out.find("#SBATCH --mem=2G"), std::string::npos);
    EXPECT_NE(r.out.find("--dependency=afterok"), std::string::npos);
    EXPECT_NE(r.out.find("6 array tasks"), std::string::npos) << r.out;
    EXPECT_NE(slurp(dir + "/o/farm/tasks.txt").find("3 3"), std::string::npos);
    r = run("farm slurm " + scene + " -o " + dir + "/o --tiles 0 --dry-run", dir);
    EXPECT_EQ(r.code, 2);
    r = run("farm slurm " + dir + "/missing.json -o " + dir + "/o --dry-run", dir);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("scene file not found"), std::string::npos) << r.err;
    r = run("farm status " + dir + "/nowhere", dir);
    EXPECT_EQ(r.code, 2);
}
