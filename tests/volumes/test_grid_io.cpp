/// @file test_grid_io.cpp  grid_io.h, the one .vdb reader: real files read back exactly, and a damaged-file
/// corpus made here from a real cloud frame and a real tile (16 cuts, 64 bit flips, 5000 bytes overwritten,
/// empty, random bytes) through every reader: the API, `voxnoise info`, `slice` (PNG and EXR), `render`,
/// `merge` and the rerun check of `cloud`.  Each refusal exits 1 or 2 (never by a signal), writes at
/// most 4 KiB to stderr, names the file and leaves no output behind.
#include "volumes_test_util.h"

#include "grid_read.h"

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/volumes/scene.h>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <dirent.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <random>
#include <thread>
#include <vector>

using namespace voxnoise;

namespace {

/// A small sphere of fbm noise: 41^3 voxels, two grids, about 190 KB (tiles of 128^3 blocks split it in two).
const char* kTinyScene = R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.06},
  "noise": {"offset": [0.25, 1.5, -3.25, 0.5]},
  "fractal": {"kind": "fbm", "frequency": 2.0, "octaves": 5},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9, "falloff": 0.5,
            "height": {"enabled": true, "base": -0.6, "width": 0.3}},
  "density": {"amplitude": 2.5, "coverage": 1.3, "erosion": 0.3, "threshold": 0.02, "remap": [0.0, 0.7]},
  "animation": {"frames": [1, 1], "fps": 48, "evolution": 0.5, "wind": [0.2, 0.0, 0.1]},
  "outputs": {"temperature": true}
})";

struct Damaged {
    std::string name, bytes;
    bool mayBeValid = false;  ///< a bit flip can leave a file that reads (a changed value)
};

/// The corpus: cuts at 16 offsets, 64 single bit flips (fixed seed), 5000 bytes overwritten in the
/// middle, an empty file and 4096 random bytes.
std::vector<Damaged> corpusOf(const std::string& good)
{
    std::vector<Damaged> out;
    const size_t n = good.size();
    for (int i = 0; i < 16; ++i) out.push_back({"cut" + std::to_string(i), good.substr(0, n * size_t(i + 1) / 17)});
    std::mt19937 rng(16);
    for (int i = 0; i < 64; ++i) {
        std::string b = good;
        b[size_t(rng() % n)] ^= char(1 << (rng() % 8));
        out.push_back({"flip" + std::to_string(i), b, true});
    }
    std::string over = good;
    over.replace(n / 2, std::min<size_t>(5000, n - n / 2), std::min<size_t>(5000, n - n / 2), 'A');
    out.push_back({"overwritten", over});
    out.push_back({"empty", ""});
    std::string garbage(4096, '\0');
    for (char& c : garbage) c = char(rng());
    out.push_back({"garbage", garbage});
    return out;
}

void writeBytes(const std::string& path, const std::string& bytes)
{
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

bool folderEmpty(const std::string& dir, std::string* what)
{
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        *what = e.path().filename().string();
        return false;
    }
    return true;
}

/// One cloud frame and the two tiles of the same frame, made once for the whole suite.
class GridIo : public ::testing::Test {
protected:
    static std::string root, frame, tile1, tile2;
    static std::string good, goodTile;

    static void SetUpTestSuite()
    {
        root = (std::filesystem::temp_directory_path() / ("vn_gridio_" + std::to_string(::getpid()))).string();
        std::filesystem::remove_all(root);
        std::filesystem::create_directories(root + "/tiles");
        const std::string scene = root + "/tiny.json";
        std::ofstream(scene) << kTinyScene;
        auto r = vtest::runVoxnoise("cloud " + scene + " -o " + root + "/frame", root + "/_");
        ASSERT_EQ(r.code, 0) << r.err;
        frame = root + "/frame/cloud_0001.vdb";
        for (const char* t : {"1/2", "2/2"}) {
            r = vtest::runVoxnoise("cloud " + scene + " -o " + root + "/tiles --tile " + t, root + "/_");
            ASSERT_EQ(r.code, 0) << r.err;
        }
        tile1 = root + "/tiles/cloud_0001.tile0001-of-0002.vdb";
        tile2 = root + "/tiles/cloud_0001.tile0002-of-0002.vdb";
        good = vtest::slurp(frame);
        goodTile = vtest::slurp(tile1);
        ASSERT_GT(good.size(), 10000u);
        ASSERT_GT(goodTile.size(), 10000u);
    }
    static void TearDownTestSuite() { std::filesystem::remove_all(root); }

    /// A fresh, empty folder for one run's outputs.
    static std::string outDir(const std::string& name)
    {
        const std::string d = root + "/" + name;
        std::filesystem::remove_all(d);
        std::filesystem::create_directories(d);
        return d;
    }

    /// The checks every run on a damaged file must pass.
    static void expectRefusal(const vtest::Result& r, const Damaged& c, const std::string& file, const std::string& out)
    {
        SCOPED_TRACE(c.name);
        ASSERT_NE(r.code, -1) << "killed by a signal; stderr: " << r.err.substr(0, 400);
        EXPECT_LT(r.code, 128) << "the shell reports a signal: " << r.err.substr(0, 400);
        EXPECT_LE(r.err.size(), 4096u) << r.err.substr(0, 400);
        if (r.code == 0) {
            EXPECT_TRUE(c.mayBeValid) << "a " << c.name << " file was accepted";
            return;
        }
        EXPECT_TRUE(r.code == 1 || r.code == 2) << r.code << ": " << r.err;
        EXPECT_NE(r.err.find(file), std::string::npos) << "the message does not name the file: " << r.err;
        std::string left;
        EXPECT_TRUE(folderEmpty(out, &left)) << "left behind: " << left;
    }
};

std::string GridIo::root, GridIo::frame, GridIo::tile1, GridIo::tile2, GridIo::good, GridIo::goodTile;

TEST_F(GridIo, MissingFileFolderAndNonVdbAreInputErrorsNamingThem)
{
    const std::string missing = root + "/nothing.vdb";
    try {
        volumes::checkVdbFile(missing);
        FAIL() << "no error";
    } catch (const io::InputError& e) {
        EXPECT_EQ(std::string(e.what()), "'" + missing + "': no such file");
    }
    EXPECT_THROW(volumes::checkVdbFile(root), io::InputError);
    const std::string text = root + "/text.vdb";
    writeBytes(text, "this is not a grid file, just some words");
    try {
        volumes::readDenseVolume(text, "density", 1000);
        FAIL() << "no error";
    } catch (const io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("'" + text + "': is not a .vdb file"), std::string::npos) << e.what();
    }
    // Every reader command: exit 2 and the file named.
    std::vector<std::string> commands = {"info " + missing};
#ifdef VOXNOISE_TEST_RENDER
    commands.push_back("slice " + missing + " -o " + root + "/x.png");
    commands.push_back("render " + missing + " -o " + root + "/x.png");
#endif
    for (const std::string& args : commands) {
        SCOPED_TRACE(args);
        const auto r = vtest::runVoxnoise(args, root + "/_");
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find("'" + missing + "': no such file"), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
}

TEST_F(GridIo, ListingAndMissingGridNameTheGrids)
{
    const volumes::VdbLayout layout = volumes::checkVdbFile(frame);
    ASSERT_EQ(layout.grids.size(), 2u);
    EXPECT_EQ(layout.grids[0].name, "density");
    EXPECT_EQ(layout.grids[0].type, "Tree_float_5_4_3");
    EXPECT_EQ(layout.grids[1].name, "temperature");
    EXPECT_EQ(layout.fileBytes, good.size());
    EXPECT_EQ(volumes::sceneOfVdb(frame), volumes::parseScene(kTinyScene, "tiny.json").json);
    try {
        volumes::readSlice(frame, "foo", 2, {});
        FAIL() << "no error";
    } catch (const io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("grid 'foo' not found; the file has: density, temperature"), std::string::npos)
            << e.what();
    }
}

TEST_F(GridIo, SliceHoldsTheVoxelsAndRefusesAnIndexOutsideWithTheRange)
{
    const vntest::VdbFile v = vntest::readVdb(frame);
    ASSERT_TRUE(v.density);
    const openvdb::CoordBBox box = v.density->evalActiveVoxelBoundingBox();
    volumes::SlicePosition at;
    at.kind = volumes::SlicePosition::Kind::Index;
    at.index = box.min().y() + 3;
    const volumes::GridSlice s = volumes::readSlice(frame, "density", 1, at);
    EXPECT_EQ(s.k, at.index);
    EXPECT_EQ(s.axisU, 0);
    EXPECT_EQ(s.axisV, 2);
    ASSERT_EQ(s.width, box.dim().x());
    ASSERT_EQ(s.height, box.dim().z());
    auto acc = v.density->getConstAccessor();
    size_t nonzero = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            const float want = acc.getValue(openvdb::Coord(s.originX + x, at.index, s.originY + y));
            ASSERT_EQ(s.values[size_t(y) * size_t(s.width) + size_t(x)], want) << x << ", " << y;
            nonzero += want != 0;
        }
    EXPECT_GT(nonzero, 0u);
    at.index = box.max().y() + 1;
    try {
        volumes::readSlice(frame, "density", 1, at);
        FAIL() << "no error";
    } catch (const io::InputError& e) {
        const std::string range = "index " + std::to_string(box.min().y()) + " to " + std::to_string(box.max().y());
        EXPECT_NE(std::string(e.what()).find(range), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find(frame), std::string::npos) << e.what();
    }
#ifdef VOXNOISE_TEST_RENDER
    const auto r = vtest::runVoxnoise("slice " + frame + " --axis y --index " + std::to_string(at.index) + " -o " + root + "/o.png",
                                      root + "/_");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("outside the active voxels"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(root + "/o.png"));
#endif
}

TEST_F(GridIo, DenseVolumeIsTheBoxFilterOfTheVoxels)
{
    const vntest::VdbFile v = vntest::readVdb(frame);
    const openvdb::CoordBBox box = v.density->evalActiveVoxelBoundingBox();
    auto acc = v.density->getConstAccessor();
    const volumes::DenseVolume full = volumes::readDenseVolume(frame, "density", 1u << 30);
    EXPECT_EQ(full.stride, 1);
    EXPECT_EQ(full.activeVoxels, v.density->activeVoxelCount());
    ASSERT_EQ(full.dims[0], box.dim().x());
    for (int k = 0; k < full.dims[2]; ++k)
        for (int j = 0; j < full.dims[1]; ++j)
            for (int i = 0; i < full.dims[0]; ++i)
                ASSERT_EQ(full.values[(size_t(k) * size_t(full.dims[1]) + size_t(j)) * size_t(full.dims[0]) + size_t(i)],
                          acc.getValue(box.min() + openvdb::Coord(i, j, k)));
    const volumes::DenseVolume small = volumes::readDenseVolume(frame, "density", 1000);
    ASSERT_GT(small.stride, 1);
    EXPECT_LE(uint64_t(small.dims[0]) * small.dims[1] * small.dims[2], 1000u * 8);
    const int s = small.stride;
    double sum = 0;
    for (int dk = 0; dk < s; ++dk)
        for (int dj = 0; dj < s; ++dj)
            for (int di = 0; di < s; ++di) sum += acc.getValue(box.min() + openvdb::Coord(s + di, s + dj, s + dk));
    const size_t at = (size_t(1) * size_t(small.dims[1]) + 1) * size_t(small.dims[0]) + 1;
    EXPECT_NEAR(small.values[at], sum / (s * s * s), 1e-5);
    EXPECT_NEAR(small.origin[0], (box.min().x() + 0.5 * (s - 1)) * small.voxelSize, 1e-9);
}

TEST_F(GridIo, TheReaderProcessTurnsCrashesMemoryAndPrintingIntoOneMessage)
{
    using volumes::detail::runIsolated;
    EXPECT_EQ(runIsolated("f.vdb", 100, [] { return std::string("payload\0bytes", 13); }), std::string("payload\0bytes", 13));
    auto message = [](const std::function<std::string()>& work) {
        try {
            runIsolated("f.vdb", 100, work);
        } catch (const io::InputError& e) {
            return std::string(e.what());
        }
        return std::string("(no error)");
    };
    // The child resets the fatal signals' handlers, ASan's too: it dies by SIGSEGV in both builds.
    const char* segv = "'f.vdb': damaged or truncated .vdb file (OpenVDB crashed reading it: SIGSEGV)";
    EXPECT_NE(message([]() -> std::string {
                  std::raise(SIGSEGV);
                  return "";
              }).find(segv),
              std::string::npos);
    EXPECT_NE(message([]() -> std::string {
                  std::abort();
              }).find("SIGABRT"),
              std::string::npos);
    // A garbage length: far more than the child's address-space budget.
#if !VOXNOISE_SANITIZED  // ASan's allocator aborts on such a request instead of throwing bad_alloc
    EXPECT_NE(message([] { return std::string(size_t(1) << 40, 'x'); }).find("of memory"), std::string::npos);
#endif
    EXPECT_EQ(message([]() -> std::string { throw io::InputError("as it was"); }), "as it was");
    // Gigabytes of message text are cut to one line; what the child prints never reaches us.
    const std::string cut = message([]() -> std::string {
        std::fputs(std::string(1 << 20, 'e').c_str(), stderr);
        throw std::runtime_error(std::string(1 << 20, '\0') + "\nsecond line");
    });
    EXPECT_LT(cut.size(), 400u) << cut.size();
    EXPECT_EQ(cut.find('\n'), std::string::npos);
}

/// A host's crash handler (Blender's, Python's faulthandler, a fuzzer's) ends the process its own
/// way; in the reader's child it must not run: the child dies by the signal, which the parent names.
void hostCrashHandler(int) { _exit(42); }

TEST_F(GridIo, TheReaderProcessDiesByTheSignalWhateverCrashHandlerTheHostInstalled)
{
    using volumes::detail::runIsolated;
    struct sigaction handler{}, oldSegv{}, oldAbrt{}, oldFpe{};
    handler.sa_handler = hostCrashHandler;
    sigemptyset(&handler.sa_mask);
    ASSERT_EQ(::sigaction(SIGSEGV, &handler, &oldSegv), 0);
    ASSERT_EQ(::sigaction(SIGABRT, &handler, &oldAbrt), 0);
    ASSERT_EQ(::sigaction(SIGFPE, &handler, &oldFpe), 0);
    std::vector<std::string> messages;
    for (int sig : {SIGSEGV, SIGABRT, SIGFPE}) {
        try {
            runIsolated("f.vdb", 100, [sig]() -> std::string {
                std::raise(sig);
                return "";
            });
            messages.push_back("(no error)");
        } catch (const io::InputError& e) {
            messages.push_back(e.what());
        }
    }
    ::sigaction(SIGSEGV, &oldSegv, nullptr);
    ::sigaction(SIGABRT, &oldAbrt, nullptr);
    ::sigaction(SIGFPE, &oldFpe, nullptr);
    // The handler's _exit(42) would have left no result: "the reader process ended without a result".
    EXPECT_NE(messages[0].find("OpenVDB crashed reading it: SIGSEGV"), std::string::npos) << messages[0];
    EXPECT_NE(messages[1].find("OpenVDB crashed reading it: SIGABRT"), std::string::npos) << messages[1];
    EXPECT_NE(messages[2].find("OpenVDB crashed reading it: SIGFPE"), std::string::npos) << messages[2];
}

/// Threads of process @a pid now (/proc/PID/task).
int threadsOf(pid_t pid)
{
    DIR* d = ::opendir(("/proc/" + std::to_string(pid) + "/task").c_str());
    if (!d) return -1;
    int n = 0;
    while (const dirent* e = ::readdir(d))
        if (e->d_name[0] != '.') ++n;
    ::closedir(d);
    return n;
}

/// Some TBB work on 3 threads (workers made even on a 1-core machine), as voxnoise's fill does
/// before a read.
void someParallelWork()
{
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 3);
    tbb::task_arena arena(3);
    std::atomic<long> sum{0};
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, 1 << 20, 256), [&](const tbb::blocked_range<int>& r) {
            long s = 0;
            for (int i = r.begin(); i < r.end(); ++i) s += i % 7;
            sum += s;
        });
    });
}

// oneTBB is not fork-safe: a worker holding a scheduler lock at the fork leaves it held in the
// child, whose parallel calls then hang until the alarm (python.module once read a sound frame as
// "damaged ... took longer than 120 s").  The reader ends the workers before it forks: the parent
// has one thread while the child runs, and the child's own TBB work completes.
TEST_F(GridIo, TheReaderForksWithNoTbbWorkerAlive)
{
    // The threads that are not TBB's (OpenVDB's log4cplus keeps a pool of 4): those left once
    // TBB's workers are ended.
    {
        oneapi::tbb::task_scheduler_handle handle{oneapi::tbb::attach{}};
        ASSERT_TRUE(oneapi::tbb::finalize(handle, std::nothrow));
    }
    const int others = threadsOf(::getpid());
    someParallelWork();
    ASSERT_GT(threadsOf(::getpid()), others) << "the parallel work made no TBB worker: nothing is tested";
    const std::string reply = volumes::detail::runIsolated("f.vdb", 100, [] {
        const pid_t parent = ::getppid();
        std::atomic<long> sum{0};
        tbb::parallel_for(tbb::blocked_range<int>(0, 1 << 16), [&](const tbb::blocked_range<int>& r) { sum += long(r.size()); });
        return std::to_string(::getpid() != parent) + " " + std::to_string(threadsOf(parent)) + " " + std::to_string(sum.load());
    });
    EXPECT_EQ(reply, "1 " + std::to_string(others) + " 65536");
    // TBB works on in the parent afterwards: its workers come back.
    someParallelWork();
    EXPECT_GT(threadsOf(::getpid()), others);
}

// Where another thread is inside TBB when a read starts, the workers cannot be ended: the read
// runs in this process (after the structural check), not in a child that could hang.
TEST_F(GridIo, TheReaderReadsInProcessWhileAnotherThreadRunsTbb)
{
    std::atomic<bool> stop{false}, running{false};
    std::thread busy([&] {
        while (!stop) {
            someParallelWork();
            running = true;
        }
    });
    while (!running) std::this_thread::yield();
    std::string reply;
    EXPECT_NO_THROW(reply = volumes::detail::runIsolated("f.vdb", 100, [] { return std::to_string(::getpid()); }));
    stop = true;
    busy.join();
    EXPECT_EQ(reply, std::to_string(::getpid()));
}

TEST_F(GridIo, EveryDamagedFileIsOneInputErrorThroughTheApi)
{
    const std::string dir = outDir("api");
    int refused = 0;
    for (const Damaged& c : corpusOf(good)) {
        SCOPED_TRACE(c.name);
        const std::string f = dir + "/" + c.name + ".vdb";
        writeBytes(f, c.bytes);
        try {
            std::ostringstream info;
            volumes::describeVdb(f, info);
            volumes::readDenseVolume(f, "density", 5000);
            volumes::readSlice(f, "temperature", 0, {});
            EXPECT_TRUE(c.mayBeValid);
        } catch (const io::InputError& e) {
            ++refused;
            const std::string m = e.what();
            EXPECT_EQ(m.rfind("'" + f + "': ", 0), 0u) << m;
            EXPECT_EQ(m.find('\n'), std::string::npos) << m;
            EXPECT_LT(m.size(), 600u) << m;
        }
        EXPECT_FALSE(volumes::frameComplete(f, volumes::parseScene(kTinyScene, "tiny.json"), 1) && !c.mayBeValid);
    }
    EXPECT_GE(refused, 19 + 64 / 4);  // every cut and special file, and many of the flips
}

TEST_F(GridIo, InfoOnTheCorpus)
{
    const std::string dir = outDir("info_in"), out = outDir("info_out");
    for (const Damaged& c : corpusOf(good)) {
        const std::string f = dir + "/" + c.name + ".vdb";
        writeBytes(f, c.bytes);
        expectRefusal(vtest::runVoxnoise("info " + f, out + "/../_info_"), c, f, out);
    }
}

#ifdef VOXNOISE_TEST_RENDER  // voxnoise slice and render run voxnoise-render (VTK)
TEST_F(GridIo, SlicePngOnTheCorpus)
{
    const std::string dir = outDir("png_in"), out = outDir("png_out");
    for (const Damaged& c : corpusOf(good)) {
        const std::string f = dir + "/" + c.name + ".vdb";
        writeBytes(f, c.bytes);
        expectRefusal(vtest::runVoxnoise("slice " + f + " -o " + out + "/s.png", out + "/../_png_"), c, f, out);
        std::filesystem::remove(out + "/s.png");
    }
}

TEST_F(GridIo, SliceExrOnTheCorpus)
{
    // The same reader as the PNG slice: the cuts, the special files and every fourth flip (the run
    // time of a slice is mostly starting VTK).
    const std::string dir = outDir("exr_in"), out = outDir("exr_out");
    int flip = 0;
    for (const Damaged& c : corpusOf(good)) {
        if (c.mayBeValid && flip++ % 4 != 0) continue;
        const std::string f = dir + "/" + c.name + ".vdb";
        writeBytes(f, c.bytes);
        expectRefusal(vtest::runVoxnoise("slice " + f + " --grid temperature --axis x -o " + out + "/s.exr", out + "/../_exr_"), c,
                      f, out);
        std::filesystem::remove(out + "/s.exr");
    }
}

#endif

TEST_F(GridIo, MergeOnTheCorpusOfATile)
{
    const std::string tiles = outDir("merge");
    for (const Damaged& c : corpusOf(goodTile)) {
        const std::string t1 = tiles + "/cloud_0001.tile0001-of-0002.vdb";
        writeBytes(t1, c.bytes);
        std::filesystem::copy_file(tile2, tiles + "/cloud_0001.tile0002-of-0002.vdb",
                                   std::filesystem::copy_options::overwrite_existing);
        const auto r = vtest::runVoxnoise("merge " + tiles, root + "/_merge_");
        // The folder holds the two tiles and nothing else (no merged frame, no temporary).
        std::filesystem::remove(tiles + "/cloud_0001.tile0002-of-0002.vdb");
        std::filesystem::remove(t1);
        if (r.code == 0) std::filesystem::remove(tiles + "/cloud_0001.vdb");
        expectRefusal(r, c, t1, tiles);
    }
}

TEST_F(GridIo, CloudRedoesADamagedFrameItFindsInPlace)
{
    const std::string out = outDir("rerun");
    int redone = 0;
    for (const Damaged& c : corpusOf(good)) {
        if (c.mayBeValid && c.name != "flip0" && c.name != "flip1" && c.name != "flip2") continue;
        SCOPED_TRACE(c.name);
        writeBytes(out + "/cloud_0001.vdb", c.bytes);
        const auto r = vtest::runVoxnoise("cloud " + root + "/tiny.json -o " + out, root + "/_rerun_");
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_LE(r.err.size(), 4096u);
        const bool rewritten = vtest::vdbDifference(vtest::slurp(out + "/cloud_0001.vdb"), good).empty();
        if (!c.mayBeValid) {
            EXPECT_TRUE(rewritten) << "a " << c.name << " frame was kept";
        }
        redone += rewritten;
    }
    EXPECT_GE(redone, 19);
}

#ifdef VOXNOISE_TEST_RENDER
TEST_F(GridIo, RenderOnPartOfTheCorpus)
{
    // A render is slow (an X server and VTK): the cuts, the overwrite, empty and random files, and
    // two flips whose damage only OpenVDB finds (the structural check passes them).
    std::vector<Damaged> cases;
    const std::string probe = outDir("render_probe") + "/p.vdb";
    int dataDamage = 0;
    for (const Damaged& c : corpusOf(good)) {
        if (!c.mayBeValid) {
            if (c.name == "cut2" || c.name == "cut8" || c.name == "cut14" || c.name.compare(0, 3, "cut") != 0)
                cases.push_back(c);
            continue;
        }
        if (dataDamage >= 2) continue;
        writeBytes(probe, c.bytes);
        try {
            volumes::checkVdbFile(probe);
            volumes::readDenseVolume(probe, "density", 1000);
        } catch (const io::InputError& e) {
            if (std::string(e.what()).find("(grid 'density':") != std::string::npos) {
                cases.push_back(c);
                ++dataDamage;
            }
        }
    }
    EXPECT_EQ(dataDamage, 2);
    ASSERT_EQ(cases.size(), 8u);
    const std::string dir = outDir("render_in"), out = outDir("render_out");
    for (const Damaged& c : cases) {
        const std::string f = dir + "/" + c.name + ".vdb";
        writeBytes(f, c.bytes);
        const auto r = vtest::runVoxnoise("render " + f + " --size 64x48 -o " + out + "/r.png", root + "/_render_");
        expectRefusal(r, c, f, out);
        EXPECT_NE(r.code, 0) << c.name;
    }
}
#endif

}  // namespace
