/// @file test_scene_corpus.cpp  Damaged scene files through the real `voxnoise cloud`.
///
/// From each of examples/*.json and the default scene the test makes truncations at 16 offsets and
/// 64 one-byte changes (fixed seed), plus empty, garbage and NUL-byte files.  Every one goes through
/// `voxnoise cloud SCENE --print-scene`, and a sample of them through a real one-frame run: each
/// exits 0 or 2 (never 1, never a signal), writes at most 4 KiB to standard error, names the scene
/// file (with the line for a JSON syntax error), and leaves no output when it fails.
#include "process_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <random>
#include <regex>
#include <string>
#include <vector>

using vtest::Proc;
using vtest::runProcess;

namespace {

const std::string kExe = VOXNOISE_EXE;

struct Mutant {
    std::string name, bytes;
    bool run;  ///< also a real one-frame run (a sample: a run takes about a second)
};

std::vector<Mutant> mutants(const std::string& base, const std::string& text, uint32_t seed)
{
    std::vector<Mutant> m;
    for (int i = 1; i <= 16; ++i) {
        const size_t at = text.size() * size_t(i) / 17;
        m.push_back({base + ".cut" + std::to_string(at), text.substr(0, at), i % 8 == 4});
    }
    std::mt19937 rng(seed);
    for (int i = 0; i < 64; ++i) {
        std::string t = text;
        const size_t at = rng() % t.size();
        t[at] = char(rng() % 256);
        m.push_back({base + ".flip" + std::to_string(i) + "at" + std::to_string(at), t, i % 16 == 3});
    }
    std::string nul = text;
    nul[nul.size() / 2] = '\0';
    m.push_back({base + ".nul", nul, true});
    return m;
}

/// A JSON syntax error (as the scene parser reads JSON: comments allowed)?
bool jsonSyntaxError(const std::string& bytes)
{
    try {
        const nlohmann::json j = nlohmann::json::parse(bytes, nullptr, true, /*ignore_comments=*/true);
        (void)j;
    } catch (const nlohmann::json::parse_error&) {
        return true;
    } catch (const nlohmann::json::exception&) {
        return false;  // a number beyond a double: its key is named instead of a position
    }
    return false;
}

void checkRun(const Proc& p, const std::string& what, const std::string& scenePath, const std::string& bytes)
{
    EXPECT_EQ(p.signal, 0) << what << ": signal " << p.signal << (p.timedOut ? " (ran past the limit)" : "");
    EXPECT_TRUE(p.code == 0 || p.code == 2) << what << ": exit " << p.code << "\n" << p.err.substr(0, 1000);
    EXPECT_LE(p.err.size(), 4096u) << what;
    EXPECT_EQ(p.err.find('\x1b'), std::string::npos) << what;
    if (p.code != 0) {
        EXPECT_NE(p.err.find(scenePath), std::string::npos) << what << ": the message does not name the file: " << p.err;
        if (jsonSyntaxError(bytes)) {
            const std::regex withLine(std::regex_replace(scenePath, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") + ":[0-9]+:");
            EXPECT_TRUE(std::regex_search(p.err, withLine)) << what << ": a JSON error without its line: " << p.err;
        }
    }
}

std::string defaultSceneText(const std::string& scratch)
{
    const Proc p = runProcess({kExe, "cloud", "--print-scene"}, scratch);
    EXPECT_EQ(p.code, 0) << p.err;
    return p.out;
}

class SceneCorpus : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(SceneCorpus, DamagedScenesExit0Or2AndLeaveNothing)
{
    const std::string base = GetParam();
    const vtest::TempDir dir("scenecorpus_" + base);
    const std::string text =
        base == "default" ? defaultSceneText(dir.path) : vtest::readAll(std::string(VOXNOISE_SOURCE_DIR) + "/examples/" + base + ".json");
    ASSERT_GT(text.size(), 20u) << base;
    uint32_t seed = 16;
    for (char c : base) seed = seed * 31 + uint32_t(c);
    size_t refused = 0, ran = 0;
    for (const Mutant& m : mutants(base, text, seed)) {
        const std::string scene = dir.path + "/" + m.name + ".json";
        vtest::writeFile(scene, m.bytes);
        const Proc p = runProcess({kExe, "cloud", scene, "--print-scene"}, dir.path);
        checkRun(p, "cloud " + m.name + " --print-scene", scene, m.bytes);
        if (p.code == 0) {
            EXPECT_FALSE(p.out.empty()) << m.name;
            EXPECT_TRUE(nlohmann::json::accept(p.out)) << m.name << ": --print-scene printed no JSON";
        } else {
            EXPECT_TRUE(p.out.empty()) << m.name << ": printed a scene and failed";
            ++refused;
        }
        if (m.run) {
            const std::string out = dir.path + "/out_" + m.name;
            const Proc r = runProcess({kExe, "cloud", scene, "-o", out, "--frames", "1", "--threads", "2", "--quiet",
                                       "--max-memory", "256M"},
                                      dir.path, "/dev/null", "", 300);
            checkRun(r, "cloud " + m.name, scene, m.bytes);
            if (r.code != 0) {
                EXPECT_EQ(vtest::listFiles(out).size(), 0u) << m.name << ": a refused scene left output";
            } else {
                EXPECT_EQ(p.code, 0) << m.name << ": --print-scene refused a scene that runs";
                ++ran;
            }
            std::filesystem::remove_all(out);
        }
        std::filesystem::remove(scene);
    }
    EXPECT_GT(refused, 0u) << "no mutant was refused: the corpus tests nothing";
}

INSTANTIATE_TEST_SUITE_P(Examples, SceneCorpus, ::testing::Values("default", "cumulus", "loop", "stratus", "wispy"));

TEST(SceneCorpusFixed, EmptyGarbageAndNulFilesAreRefusedWithTheirName)
{
    const vtest::TempDir dir("scenefixed");
    std::mt19937 rng(1616);
    std::string garbage(3000, '\0');
    for (char& c : garbage) c = char(rng() % 256);
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"empty", ""},
        {"spaces", "   \n\n  "},
        {"garbage", garbage},
        {"nul", std::string(64, '\0')},
        {"nul_in_string", std::string("{\"outputs\": {\"grid\": \"den\0sity\"}}", 33)},
        {"nul_after", std::string("{}\0{}", 5)},
        {"array", "[1, 2, 3]"},
        {"deep", std::string(100000, '[') + std::string(100000, ']')},
        {"huge_number", "{\"domain\": {\"voxelSize\": 1e999}}"},
        {"tiny_voxel", "{\"domain\": {\"voxelSize\": 1e-300}}"},
        {"bad_utf8", "{\"outputs\": {\"grid\": \"\xff\xfe\"}}"},
    };
    for (const auto& [name, bytes] : cases) {
        const std::string scene = dir.path + "/" + name + ".json";
        vtest::writeFile(scene, bytes);
        const Proc p = runProcess({kExe, "cloud", scene, "--print-scene"}, dir.path);
        checkRun(p, name + " --print-scene", scene, bytes);
        EXPECT_EQ(p.code, 2) << name << ": " << p.out.substr(0, 200);
        const std::string out = dir.path + "/out_" + name;
        const Proc r = runProcess({kExe, "cloud", scene, "-o", out, "--frames", "1", "--quiet"}, dir.path);
        checkRun(r, name, scene, bytes);
        EXPECT_EQ(r.code, 2) << name;
        EXPECT_EQ(vtest::listFiles(out).size(), 0u) << name << ": a refused scene left output";
    }
}
