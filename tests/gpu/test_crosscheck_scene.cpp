/// @file test_crosscheck_scene.cpp  `voxnoise crosscheck SCENE` end to end (built only when the volumes module is).
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

int runScene(const std::string& sceneJson, const std::string& extra, nlohmann::json* report, std::string* output)
{
    const std::string tag = std::to_string(getpid()) + "_" + std::to_string(std::rand());
    const std::string scene = ::testing::TempDir() + "voxnoise_scene_" + tag + "_" + std::to_string(::getpid()) + ".json";
    const std::string json = ::testing::TempDir() + "voxnoise_scene_report_" + tag + "_" + std::to_string(::getpid()) + ".json";
    const std::string out = ::testing::TempDir() + "voxnoise_scene_out_" + tag + "_" + std::to_string(::getpid()) + ".txt";
    {
        std::ofstream f(scene);
        f << sceneJson;
    }
    const int status = std::system((std::string(VOXNOISE_EXE) + " crosscheck " + scene + " --vertices 4000 --json " + json +
                                    " " + extra + " > " + out + " 2>&1")
                                       .c_str());
    std::ifstream o(out);
    output->assign(std::istreambuf_iterator<char>(o), std::istreambuf_iterator<char>());
    std::ifstream j(json);
    if (j) *report = nlohmann::json::parse(j);
    for (const std::string& p : {scene, json, out}) std::remove(p.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST(CrosscheckScene, DefaultSceneIsAnimated4DAndPasses)
{
    nlohmann::json rep;
    std::string out;
    ASSERT_EQ(runScene("{}", "--frame 7", &rep, &out), 0) << out;
    EXPECT_NE(rep["scene"].get<std::string>().find("frame 7"), std::string::npos) << rep.dump();
    ASSERT_GE(rep["pairs"].size(), 6u);
    for (const auto& p : rep["pairs"]) EXPECT_TRUE(p["pass"].get<bool>()) << p.dump();
}

TEST(CrosscheckScene, SeededFbmScenePasses)
{
    nlohmann::json rep;
    std::string out;
    const std::string scene = R"({"noise": {"hash": "perm289", "seed": 12345},
                                  "fractal": {"kind": "fbm", "octaves": 4, "frequency": 1.7},
                                  "animation": {"evolution": 0}})";
    ASSERT_EQ(runScene(scene, "--table-res 8", &rep, &out), 0) << out;
    for (const auto& p : rep["pairs"]) EXPECT_TRUE(p["pass"].get<bool>()) << p.dump();
}

TEST(CrosscheckScene, BadSceneExitsTwo)
{
    nlohmann::json rep;
    std::string out;
    EXPECT_EQ(runScene(R"({"noise": {"hash": "nope"}})", "", &rep, &out), 2);
    EXPECT_NE(out.find("/noise/hash"), std::string::npos) << out;
    EXPECT_EQ(runScene("{}", "--hash pcg", &rep, &out), 2);
    EXPECT_NE(out.find("conflicts with SCENE"), std::string::npos) << out;
}

// The VDB pair: the displacement stored in a volumes/ grid over the mesh's box, sampled trilinearly
// at the vertices, against the GPU; its error must shrink with the voxel (trilinear: like h^2).
TEST(CrosscheckScene, VdbDisplacementGridMatchesTheGpuAndConverges)
{
    double err[2] = {0, 0};
    const double voxel[2] = {0.08, 0.02};
    for (int k = 0; k < 2; ++k) {
        nlohmann::json rep;
        std::string out;
        const int code = runScene("{}", "--vdb-voxel " + std::to_string(voxel[k]), &rep, &out);
        ASSERT_EQ(code, 0) << out;
        bool found = false;
        for (const auto& p : rep["pairs"])
            if (p["a"] == "vdb-trilinear") {
                found = true;
                EXPECT_TRUE(p["pass"].get<bool>()) << p.dump();
                EXPECT_GT(p["max_abs"].get<double>(), 0.0);
                err[k] = p["rms"].get<double>();
            }
        ASSERT_TRUE(found) << out;
        EXPECT_NE(out.find("voxel sizes"), std::string::npos) << out;
    }
    // 4x finer voxels: the trilinear error falls by well over 4 (16 in the limit, less where the
    // GPU table's own error starts to count).
    EXPECT_GT(err[0] / err[1], 4.0) << err[0] << " vs " << err[1];
}
