/// @file test_mesh_corpus.cpp  Damaged meshes through the real command lines: `voxnoise displace`,
/// `voxnoise render --mesh` and `voxnoise crosscheck --mesh` exit 1 or 2 (never by a signal), say
/// at most 4 KiB, name the file and leave no output; a damaged file that is still a mesh may give
/// exit 0, but then with an output whose coordinates are finite.
///
/// The corpus is made here from real outputs: a UV sphere written by io::writeMesh as OBJ, PLY and
/// STL, then cut at 16 offsets, 64 single bytes flipped (fixed seeds), emptied, replaced by random
/// bytes, and given an index past the vertices, a negative index, and a NaN coordinate.
#include <voxnoise/io/mesh.h>

#include <gtest/gtest.h>

#include "io_test_util.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Variant {
    std::string name, bytes;
    bool mustFail = false;  ///< no reading of these bytes is a mesh
};


void put32(std::string& s, size_t at, uint32_t v) { std::memcpy(&s[at], &v, 4); }

std::vector<Variant> corpus(const std::string& ext, const std::string& dir)
{
    const std::string base = dir + "/sphere." + ext;
    voxnoise::io::writeMesh(iotest::uvSphere(6, 12), base);
    const std::string good = iotest::slurp(base);
    std::vector<Variant> v;
    // A cut binary file always lacks bytes that its header promises; a cut OBJ can be a valid
    // smaller mesh (every prefix that ends after a face line is one).
    for (int k = 0; k < 16; ++k) {
        const size_t cut = good.size() * size_t(k + 1) / 17;
        v.push_back({"cut" + std::to_string(cut), good.substr(0, cut), ext != "obj"});
    }
    std::mt19937 rng(ext == "obj" ? 11u : ext == "ply" ? 12u : 13u);
    for (int k = 0; k < 64; ++k) {
        std::string b = good;
        const size_t at = rng() % b.size();
        b[at] = char(b[at] ^ char(1 + rng() % 255));
        v.push_back({"flip" + std::to_string(k) + "at" + std::to_string(at), b, false});
    }
    v.push_back({"empty", "", true});
    v.push_back({"garbage", iotest::garbage(4096, 99), true});
    if (ext == "obj") {
        const size_t lastF = good.rfind("\nf ") + 3;
        const size_t slash = good.find('/', lastF);
        v.push_back({"past", good.substr(0, lastF) + "999999" + good.substr(slash), true});
        v.push_back({"negative", good.substr(0, lastF) + "-999999" + good.substr(slash), true});
        const size_t firstV = good.find("\nv ") + 3;
        v.push_back({"nan", good.substr(0, firstV) + "nan " + good.substr(firstV), true});
    } else if (ext == "ply") {
        // Faces come last: uchar 3 and three int32 each; the last index is the file's last 4 bytes.
        std::string past = good, negative = good, nan = good;
        put32(past, past.size() - 4, 999999);
        put32(negative, negative.size() - 4, 0xffffffffu);
        const size_t body = good.find("end_header\n") + 11;
        put32(nan, body, 0x7fc00000u);  // vertex 0, x
        v.push_back({"past", past, true});
        v.push_back({"negative", negative, true});
        v.push_back({"nan", nan, true});
    } else {
        std::string nan = good;  // STL has no indices
        put32(nan, 84 + 12, 0x7fc00000u);  // triangle 0, corner 0, x
        v.push_back({"nan", nan, true});
    }
    return v;
}

bool readable(const std::string& path)
{
    try {
        voxnoise::io::readMesh(path);
        return true;
    } catch (const voxnoise::io::InputError&) {
        return false;
    }
}

/// Runs `voxnoise <cmd>` on every variant of the corpus of @a ext (or a subset: @a everyVariant
/// false runs the ones that must fail, every fourth of the others that the reader refuses, and
/// two that it reads, to keep the GL commands' start-up time within a ctest budget).
void runCorpus(const std::string& ext, const std::string& cmd, bool everyVariant)
{
    // A folder per test: ctest runs them in processes of their own, side by side.
    const std::string dir = iotest::testDir("voxnoise_io_corpus_" + cmd + "_" + ext);
    const std::vector<Variant> variants = corpus(ext, dir);
    int ran = 0, failed = 0, refusedSeen = 0, accepted = 0;
    for (const Variant& v : variants) {
        const std::string in = dir + "/" + v.name + "." + ext;
        std::ofstream(in, std::ios::binary) << v.bytes;
        const bool reads = readable(in);
        EXPECT_FALSE(v.mustFail && reads) << in << " must not read as a mesh";
        if (!everyVariant && !v.mustFail) {
            if (reads && accepted >= 2) continue;
            if (!reads && refusedSeen++ % 4 != 0) continue;
        }
        accepted += reads;
        const std::string out = dir + "/out_" + v.name;
        fs::create_directories(out);
        std::string args;
        std::string product;
        if (cmd == "displace") {
            product = out + "/d.obj";
            args = "displace --mesh '" + in + "' -o '" + product + "'";
        } else if (cmd == "render") {
            product = out + "/r.png";
            args = "render --mesh '" + in + "' -o '" + product + "' --size 64x48";
        } else {
            product = out + "/c.json";
            args = "crosscheck --mesh '" + in + "' --json '" + product + "' --table-res 16";
        }
        const vtest::Result r = vtest::runVoxnoise(args, dir + "/");
        ++ran;
        const std::string what = args + "\nexit " + std::to_string(r.code) + "\n" + r.err.substr(0, 600);
        EXPECT_TRUE(r.code == 0 || r.code == 1 || r.code == 2) << "killed by a signal or an odd exit: " << what;
        EXPECT_LE(r.err.size(), 4096u) << what;
        if (r.code == 0) {
            EXPECT_FALSE(v.mustFail) << what;
            EXPECT_TRUE(reads) << "the command took what io::readMesh refuses: " << what;
            ASSERT_TRUE(fs::exists(product)) << what;
            if (cmd == "displace") {
                // readMesh refuses non-finite (and absurd) coordinates: the output has none.
                EXPECT_TRUE(readable(product)) << "garbage coordinates written: " << what;
            }
        } else {
            ++failed;
            EXPECT_NE(r.err.find(in), std::string::npos) << "the message should name the input: " << what;
            std::vector<std::string> left;
            for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
            EXPECT_TRUE(left.empty()) << what << "\nleft behind: " << (left.empty() ? "" : left[0]);
            EXPECT_EQ(r.code, 2) << "a damaged input is bad input: " << what;
        }
    }
    EXPECT_GE(failed, 5) << "the corpus should hold damage that is refused";
    EXPECT_GT(ran, 10);
    std::printf("%s %s: %d runs, %d refused\n", cmd.c_str(), ext.c_str(), ran, failed);
}

}  // namespace

TEST(MeshCorpus, DisplaceObj) { runCorpus("obj", "displace", true); }
TEST(MeshCorpus, DisplacePly) { runCorpus("ply", "displace", true); }
TEST(MeshCorpus, DisplaceStl) { runCorpus("stl", "displace", true); }
TEST(MeshCorpus, RenderObj) { runCorpus("obj", "render", false); }
TEST(MeshCorpus, RenderPly) { runCorpus("ply", "render", false); }
TEST(MeshCorpus, RenderStl) { runCorpus("stl", "render", false); }
TEST(MeshCorpus, CrosscheckObj) { runCorpus("obj", "crosscheck", false); }
TEST(MeshCorpus, CrosscheckPly) { runCorpus("ply", "crosscheck", false); }
TEST(MeshCorpus, CrosscheckStl) { runCorpus("stl", "crosscheck", false); }
