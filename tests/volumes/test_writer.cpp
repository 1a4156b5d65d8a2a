/// @file test_writer.cpp  FrameSequenceWriter: frames filled while the previous file is written.
#include "volumes_test_util.h"
#include "vdb_serialize.h"  // VOXNOISE_FAST_IO (volumes/src, as for test_serialize.cpp)

#include <voxnoise/noise/batch.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/io/File.h>
#include <openvdb/tools/Count.h>

#include <vector>

using namespace voxnoise;

namespace {

const char* kSmall = R"({"domain": {"min": [-1.2, -1.2, 0], "max": [1.2, 1.2, 2.4], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 1.2], "radius": 1.0}, "animation": {"frames": [1, 4]}})";

}  // namespace

// The writer builds the file itself (leaf data compressed once, in parallel: vdb_serialize.cpp);
// its bytes must be those OpenVDB's io::File writes for the same grids and metadata, the delayed-load
// sizes and the statistics included, all but the header's random UUID.
TEST(Writer, FilesHaveTheBytesOfOpenVdbsWriter)
{
    const vntest::TempDir dir;
    const std::string small = kSmall;
    const std::string body = small.substr(1, small.size() - 2);
    const std::pair<const char*, std::string> cases[] = {
        {"blosc", small},
        {"temperature, half", "{" + body + R"(, "outputs": {"temperature": true, "half": true}})"},
        {"codec none, temperature", "{" + body + R"(, "outputs": {"codec": "none", "temperature": true}})"},
        {"temperature, velocity", "{" + body + R"(, "outputs": {"temperature": true}, "velocity": {"enabled": true}})"},
        {"default cumulus", "{}"},
    };
    for (const auto& [name, json] : cases) {
        SCOPED_TRACE(name);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const std::string ours = dir / "ours.vdb", theirs = dir / "theirs.vdb";
        const volumes::FrameStats st = volumes::writeFrame(s, 1, ours);
        ASSERT_GT(st.activeLeaves, 1u);

        openvdb::io::File in(ours);
        in.open(/*delayLoad=*/false);
        const openvdb::GridPtrVecPtr grids = in.getGrids();
        const openvdb::MetaMap::Ptr meta = in.getMetadata();
        in.close();
        ASSERT_EQ(grids->size(), 1u + s.temperature + s.velocity);
        openvdb::io::File out(theirs);
        out.setCompression(s.codec == volumes::Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK
                                                            : openvdb::io::COMPRESS_NONE);
        out.write(*grids, *meta);
        out.close();

        EXPECT_EQ(vtest::vdbDifference(vtest::slurp(ours), vtest::slurp(theirs)), "");
    }
}

// The per-frame summary (active voxels, leaves, value range) is gathered in the leaf loop; it must
// be what OpenVDB computes on the written grid.
TEST(Writer, FrameStatsAreThoseOfTheWrittenGrid)
{
    const vntest::TempDir dir;
    for (const char* json : {kSmall, "{}"}) {
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const std::string file = dir / "stats.vdb";
        const volumes::FrameStats st = volumes::writeFrame(s, 2, file);
        const auto grid = vntest::readVdb(file).density;
        ASSERT_TRUE(grid);
        const auto mm = openvdb::tools::minMax(grid->tree());
        EXPECT_EQ(st.activeVoxels, grid->activeVoxelCount());
        EXPECT_EQ(st.activeLeaves, grid->tree().leafCount());
        EXPECT_EQ(st.minValue, double(mm.min()));
        EXPECT_EQ(st.maxValue, double(mm.max()));
        EXPECT_GT(st.maxValue, st.minValue);
    }
}

TEST(Writer, SequenceGivesWriteFrameFilesInOrder)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kSmall, "small.json");
    std::vector<int> order;
    {
        volumes::FrameSequenceWriter w([&](const volumes::FrameStats& st, const std::string& file) {
            order.push_back(st.frame);
            EXPECT_TRUE(std::filesystem::exists(file)) << file;  // complete when reported
            EXPECT_GT(st.fileBytes, 0u);
            EXPECT_GT(st.activeVoxels, 0u);
        });
        for (int f = 1; f <= 4; ++f) w.submit(s, f, dir / ("seq_" + std::to_string(f) + ".vdb"));
        w.finish();
    }
    EXPECT_EQ(order, (std::vector<int>{1, 2, 3, 4}));
    for (int f = 1; f <= 4; ++f) {
        const std::string one = dir / ("one_" + std::to_string(f) + ".vdb");
        volumes::writeFrame(s, f, one);
        std::string why;
        EXPECT_TRUE(vntest::sameVoxels(*vntest::readVdb(one).density,
                                       *vntest::readVdb(dir / ("seq_" + std::to_string(f) + ".vdb")).density, &why))
            << "frame " << f << ": " << why;
        EXPECT_TRUE(volumes::frameComplete(dir / ("seq_" + std::to_string(f) + ".vdb"), s, f));
    }
    // No temporary file is left.
    for (const auto& e : std::filesystem::directory_iterator(dir.path))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Writer, AWriteErrorReachesTheCallerAndLeavesNothing)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kSmall, "small.json");
    int reported = 0;
    volumes::FrameSequenceWriter w([&](const volumes::FrameStats&, const std::string&) { ++reported; });
    w.submit(s, 1, dir / "missing_folder/cloud_0001.vdb");  // the write fails in the background
    EXPECT_THROW(w.finish(), std::runtime_error);
    EXPECT_EQ(reported, 0);
    w.submit(s, 2, dir / "cloud_0002.vdb");  // the writer goes on after an error
    w.finish();
    EXPECT_EQ(reported, 1);
    EXPECT_FALSE(std::filesystem::exists(dir / "missing_folder"));
}

namespace {

/// FNV-1a over the active voxels (coordinates and value bits, in tree order) of every grid.
uint64_t voxelHash(const std::string& file)
{
    const vntest::VdbFile f = vntest::readVdb(file);
    uint64_t h = 1469598103934665603ULL;
    auto mix = [&](const void* p, size_t n) {
        for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(p)[i]) * 1099511628211ULL;
    };
    for (const auto& base : *f.grids) {
        const auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
        if (!g) continue;
        for (auto it = g->cbeginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            const float v = *it;
            mix(c.data(), 3 * sizeof(int32_t));
            mix(&v, sizeof v);
        }
    }
    return h;
}

/// Sets the process-wide writer for a scope.
struct WriterScope {
    volumes::VdbWriter saved = volumes::vdbWriter();
    explicit WriterScope(volumes::VdbWriter w) { volumes::setVdbWriter(w); }
    ~WriterScope() { volumes::setVdbWriter(saved); }
};

}  // namespace

// The fill's passes (fill.cpp: candidates, runs, envelope, base noise, erosion, leaves) give the
// voxels of the commit that made the transfer smooth and added the domain fade (docs/SCENES.md,
// "How density is made"), in mode direct: these hashes were taken then, after the restated
// formula of test_cloud_cli.cpp and test_density.cpp matched the fill bit for bit.  The same
// scenes in mode rows (the default since; its own last bits) were taken when rows became the
// default, after CloudCli.ModeRowsGivesItsFormulaForAnyThreadCountAndOtherLastBitsThanDirect
// matched the fill to the point evaluator in that mode.  A speed change keeps all four.
TEST(Writer, PassesGiveTheVoxelsOfTheStartingCommit)
{
    const vntest::TempDir dir;
    const std::string small = kSmall;
    const std::string body = small.substr(1, small.size() - 2);
    const std::pair<std::string, uint64_t> cases[] = {
        {R"({"noise": {"mode": "direct"}})", 13380042566006364247ULL},
        {"{" + body + R"(, "noise": {"mode": "direct"}, "outputs": {"temperature": true}})", 16527401395696835642ULL},
        {"{}", 2630404790712263077ULL},
        {"{" + body + R"(, "outputs": {"temperature": true}})", 1282094349168083675ULL},
    };
    for (const auto& [json, hash] : cases) {
        SCOPED_TRACE(json);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        volumes::writeFrame(s, 2, dir / "f.vdb");
        EXPECT_EQ(voxelHash(dir / "f.vdb"), hash);
    }
}

// The base noise is evaluated at little more than the voxels the envelope
// cannot decide (at most 1.10x of them), and the per-octave early exit stops voxels whose partial
// sum cannot reach the threshold; the grids stay those of PassesGiveTheVoxelsOfTheStartingCommit
// (the hashes above) and of the restated formula (test_cloud_cli.cpp).  The counters are exact
// (the same on any machine and thread count), so they can be asserted.
TEST(Writer, BaseNoiseFollowsTheUndecidedVoxelsAndStopsEarly)
{
    const std::string turbulence = R"({"domain": {"voxelSize": 0.04}, "fractal": {"kind": "turbulence", "octaves": 5}})";
    for (const char* json : {"{}", turbulence.c_str()}) {
        SCOPED_TRACE(json);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const volumes::FrameStats st = volumes::fillFrame(s, 2);
        ASSERT_GT(st.undecidedVoxels, 0u);
        EXPECT_GE(st.voxelsEvaluated, st.undecidedVoxels);  // the least: no undecided voxel is left out
        EXPECT_LE(double(st.voxelsEvaluated), 1.10 * double(st.undecidedVoxels));
        const uint64_t full = st.undecidedVoxels * uint64_t(st.octaves);
        EXPECT_GT(st.voxelOctavesSaved, 0u);
        EXPECT_LE(st.voxelOctavesSaved, full);
        EXPECT_GT(st.voxelOctaves, 0u);
        EXPECT_LT(st.voxelOctaves, st.voxelsEvaluated * uint64_t(st.octaves));  // the boxes shrink octave by octave
        EXPECT_GT(st.activeVoxels, 0u);
        EXPECT_LE(st.activeVoxels, st.undecidedVoxels);
        // The same frame on one thread: the same counters (the work does not depend on the threads).
        const auto one = volumes::limitThreads(1);
        const volumes::FrameStats st1 = volumes::fillFrame(s, 2);
        EXPECT_EQ(st1.voxelOctaves, st.voxelOctaves);
        EXPECT_EQ(st1.voxelOctavesSaved, st.voxelOctavesSaved);
        EXPECT_EQ(st1.activeVoxels, st.activeVoxels);
    }
    // Ridged: the fractal is evaluated whole (no octave-wise bound here); the undecided count stays.
    const volumes::Scene r = volumes::parseScene(R"({"domain": {"voxelSize": 0.05}, "fractal": {"kind": "ridged"}})", "r.json");
    const volumes::FrameStats sr = volumes::fillFrame(r, 1);
    EXPECT_EQ(sr.voxelOctaves, 0u);
    EXPECT_EQ(sr.voxelOctavesSaved, 0u);
    EXPECT_GE(sr.voxelsEvaluated, sr.undecidedVoxels);
}

// The octave adds (fill_kernels.h): addPiece512 where the CPU and the batch target are AVX-512, the
// portable addPiece otherwise; both give the sums, the early exit and the next octave's box
// extents of the other, so every batch target writes the same voxels with the same counters
// (turbulence: w |v|; fbm: w v; boxes of any extent).
TEST(Writer, OctaveAddsGiveTheSameFramesOnEveryBatchTarget)
{
    const vntest::TempDir dir;
    const std::string before = noise::batchTarget();
    const char* scenes[] = {R"({"domain": {"voxelSize": 0.04}})",
                            R"({"domain": {"voxelSize": 0.045}, "fractal": {"kind": "fbm", "octaves": 4.5}})"};
    for (const char* json : scenes) {
        SCOPED_TRACE(json);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        uint64_t hash = 0;
        volumes::FrameStats first;
        int targets = 0;
        for (const std::string& t : noise::batchTargets()) {
            if (t == "scalar") continue;  // the octave-wise sum needs the vectorised kernels
            SCOPED_TRACE(t);
            ASSERT_TRUE(noise::setBatchTarget(t));
            const volumes::FrameStats st = volumes::writeFrame(s, 2, dir / "f.vdb");
            const uint64_t h = voxelHash(dir / "f.vdb");
            if (targets++ == 0) {
                hash = h;
                first = st;
                EXPECT_GT(st.voxelOctavesSaved, 0u);
                continue;
            }
            EXPECT_EQ(h, hash);
            EXPECT_EQ(st.voxelOctaves, first.voxelOctaves);
            EXPECT_EQ(st.voxelOctavesSaved, first.voxelOctavesSaved);
            EXPECT_EQ(st.activeVoxels, first.activeVoxels);
        }
        noise::setBatchTarget(before);
        if (targets < 2) GTEST_SKIP() << "one vectorised batch target on this CPU: nothing to compare";
    }
}

// Both writers (the fast serialiser where built, openvdb::io::File always) write the same frames:
// the same voxels, and where the fast writer is built the same bytes but the header's UUID.
TEST(Writer, FastAndOpenVdbWritersGiveTheSameFrames)
{
    const vntest::TempDir dir;
    const std::string small = kSmall;
    const std::string body = small.substr(1, small.size() - 2);
    // Blosc at full precision (the first two and the default cloud, whose core is 1.0) goes
    // through the fill's leaf bytes (leaves without values, constant leaves as tiles); half
    // floats and no codec through full leaves.
    const std::string cases[] = {
        small,
        "{" + body + R"(, "outputs": {"temperature": true}})",
        "{" + body + R"(, "outputs": {"temperature": true, "half": true}})",
        "{" + body + R"(, "outputs": {"codec": "none", "temperature": true}})",
        "{" + body + R"(, "outputs": {"temperature": true}, "velocity": {"enabled": true}})",
        "{}",
    };
    for (const std::string& json : cases) {
        SCOPED_TRACE(json);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const std::string viaOpenVdb = dir / "openvdb.vdb", viaFast = dir / "fast.vdb";
        {
            WriterScope w(volumes::VdbWriter::OpenVdb);
            volumes::writeFrame(s, 3, viaOpenVdb);
        }
        if (!volumes::fastVdbWriterAvailable()) {
            EXPECT_THROW(volumes::setVdbWriter(volumes::VdbWriter::Fast), std::invalid_argument);
            EXPECT_EQ(vntest::readVdb(viaOpenVdb).density->activeVoxelCount(), volumes::fillFrame(s, 3).activeVoxels);
            continue;
        }
        {
            WriterScope w(volumes::VdbWriter::Fast);
            // Through the sequence writer too (the files of `voxnoise cloud`).
            volumes::FrameSequenceWriter seq([](const volumes::FrameStats&, const std::string&) {});
            seq.submit(s, 3, viaFast);
            seq.finish();
        }
        const auto a = vntest::readVdb(viaOpenVdb), b = vntest::readVdb(viaFast);
        ASSERT_EQ(a.grids->size(), b.grids->size());
        for (size_t g = 0; g < a.grids->size(); ++g) {
            std::string why;
            if (auto fa = openvdb::gridPtrCast<openvdb::FloatGrid>((*a.grids)[g]))
                EXPECT_TRUE(vntest::sameVoxels(*fa, *openvdb::gridPtrCast<openvdb::FloatGrid>((*b.grids)[g]), &why))
                    << (*a.grids)[g]->getName() << ": " << why;
            else
                EXPECT_TRUE(vntest::sameVoxels(*openvdb::gridPtrCast<openvdb::Vec3SGrid>((*a.grids)[g]),
                                               *openvdb::gridPtrCast<openvdb::Vec3SGrid>((*b.grids)[g]), &why))
                    << (*a.grids)[g]->getName() << ": " << why;
        }
        if (!b.meta->getMetadata<openvdb::StringMetadata>(volumes::kHeadPaddingName)) {
            EXPECT_EQ(vtest::vdbDifference(vtest::slurp(viaOpenVdb), vtest::slurp(viaFast)), "");
            continue;
        }
        // The fast writer pads the head to whole blocks (vdb_serialize.h), io::File writes the
        // padding entry as it is given (empty); given the OpenVDB writer's grids and the fast
        // file's metadata, io::File writes the fast file's bytes.
        for (auto it = a.meta->beginMeta(); it != a.meta->endMeta(); ++it) {
            const auto m = b.meta->operator[](it->first);
            ASSERT_TRUE(m) << it->first;
            if (it->first != volumes::kHeadPaddingName) {
                EXPECT_EQ(m->str(), it->second->str()) << it->first;
            }
        }
        EXPECT_EQ(a.meta->metaCount(), b.meta->metaCount());
        const std::string rewritten = dir / "openvdb_padded.vdb";
        openvdb::io::File out(rewritten);
        out.setCompression(s.codec == volumes::Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK
                                                            : openvdb::io::COMPRESS_NONE);
        out.write(*a.grids, *b.meta);
        out.close();
        EXPECT_EQ(vtest::vdbDifference(vtest::slurp(rewritten), vtest::slurp(viaFast)), "");
    }
}

// The fast writer is compiled only for the OpenVDB it was verified against (vdb_serialize.h).
TEST(Writer, FastWriterOnlyForTheVerifiedOpenVdb)
{
    const bool verified = OPENVDB_LIBRARY_MAJOR_VERSION_NUMBER == 10 && OPENVDB_LIBRARY_MINOR_VERSION_NUMBER == 0 &&
                          OPENVDB_ABI_VERSION_NUMBER == 10 && openvdb::OPENVDB_FILE_VERSION == 224;
    EXPECT_EQ(volumes::fastVdbWriterAvailable(), verified && VOXNOISE_FAST_IO);
    EXPECT_EQ(volumes::parseVdbWriter("openvdb"), volumes::VdbWriter::OpenVdb);
    EXPECT_THROW(volumes::parseVdbWriter("Fast"), std::invalid_argument);
    if (!volumes::fastVdbWriterAvailable()) {
        try {
            volumes::parseVdbWriter("fast");
            ADD_FAILURE() << "fast accepted without the fast writer";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("verified against OpenVDB 10.0"), std::string::npos) << e.what();
        }
    }
}
