/// @file test_fault_injection.cpp  Every writing command under a file size limit and into a read-only folder.
///
/// Each command runs twice: (a) under RLIMIT_FSIZE with SIGXFSZ ignored, so that write(2) fails
/// with EFBIG part way (a full disk, without filling one), and (b) into a folder it may not write
/// (mode 0555; as root, the command runs without the capabilities that let root ignore folder modes).
/// Both times it must exit 1, say on at most 4 KiB of stderr which file and why, print no
/// terminal colour codes, and leave nothing in the folder: no file at the target, no partial,
/// temporary (.NAME.tmp-*) or empty file.
#include <gtest/gtest.h>

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const std::string kExe = VOXNOISE_EXE;
const std::string kRenderExe = (fs::path(VOXNOISE_EXE).parent_path() / "voxnoise-render").string();

/// A small animated sphere (tests/volumes' scene): one 128^3 partition block, so tile 1 of 2 holds it.
const char* kScene = R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.04},
  "noise": {"offset": [0.25, 1.5, -3.25, 0.5]},
  "fractal": {"kind": "fbm", "frequency": 2.0, "octaves": 5},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9, "falloff": 0.5,
            "height": {"enabled": true, "base": -0.6, "width": 0.3}},
  "density": {"amplitude": 2.5, "coverage": 1.3, "erosion": 0.3, "threshold": 0.02, "remap": [0.0, 0.7]},
  "animation": {"frames": [1, 48], "fps": 48, "evolution": 0.5, "wind": [0.2, 0.0, 0.1]},
  "outputs": {"temperature": true}
})";

struct Result {
    int code = -1;  ///< exit status; -1 when killed by a signal
    int signal = 0;
    std::string out, err;
};

/// Runs `bash -c SCRIPT` with stdout and stderr on pipes (a file would be under the same size limit).
Result runScript(const std::string& script, int timeoutSeconds = 300)
{
    // O_CLOEXEC: only fds 1 and 2 reach the command, so a server it leaves behind cannot hold the
    // pipes open (an Xvfb orphaned by xvfb-run once kept a case waiting for the 300 s timeout).
    int outPipe[2], errPipe[2];
    if (::pipe2(outPipe, O_CLOEXEC) != 0 || ::pipe2(errPipe, O_CLOEXEC) != 0) return {};
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::setpgid(0, 0);
        const int in = ::open("/dev/null", O_RDONLY);
        ::dup2(in, 0);
        ::dup2(outPipe[1], 1);
        ::dup2(errPipe[1], 2);
        ::close(outPipe[0]);
        ::close(errPipe[0]);
        ::execl("/bin/bash", "bash", "-c", script.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    ::close(outPipe[1]);
    ::close(errPipe[1]);
    Result r;
    pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
    std::string* sinks[2] = {&r.out, &r.err};
    int open = 2, waited = 0;
    while (open > 0) {
        const int n = ::poll(fds, 2, 1000);
        if (n == 0 && ++waited > timeoutSeconds) {
            ::kill(-pid, SIGKILL);
            break;
        }
        for (int i = 0; i < 2; ++i) {
            if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP))) continue;
            char buf[65536];
            const ssize_t k = ::read(fds[i].fd, buf, sizeof buf);
            if (k > 0) {
                if (sinks[i]->size() < (size_t(64) << 20)) sinks[i]->append(buf, size_t(k));
            } else {
                ::close(fds[i].fd);
                fds[i].fd = -1;
                --open;
            }
        }
    }
    for (auto& f : fds)
        if (f.fd >= 0) ::close(f.fd);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    return r;
}

std::string quote(const std::string& s)
{
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

bool isRoot() { return ::geteuid() == 0; }

/// One X server for this test process, started once and stopped at exit: `-displayfd` lets Xvfb
/// pick a free display number itself (no race between shards, unlike `xvfb-run -a`), and `-ac`
/// lets the commands connect without an auth file (none is written, so no file can fail to be
/// cleaned up: CI once saw xvfb-run exit 5, "problem while cleaning up temporary directory",
/// for a command that had exited 1 as it should). The commands run with this DISPLAY and never
/// under xvfb-run, whose files would be under the case's own limits.
class TestDisplay {
public:
    static const std::string& display()
    {
        static TestDisplay d;
        return d.mDisplay;
    }
    ~TestDisplay()
    {
        if (mPid > 0) {
            ::kill(mPid, SIGTERM);
            ::waitpid(mPid, nullptr, 0);
        }
    }

private:
    TestDisplay()
    {
        int fds[2];
        if (::pipe2(fds, O_CLOEXEC) != 0) return;
        mPid = ::fork();
        if (mPid == 0) {
            ::dup2(fds[1], 3);  // dup2 clears FD_CLOEXEC on the copy
            const int null = ::open("/dev/null", O_RDWR);
            ::dup2(null, 0);
            ::dup2(null, 1);
            ::dup2(null, 2);
            ::execlp("Xvfb", "Xvfb", "-displayfd", "3", "-ac", "-nolisten", "tcp", "-screen", "0", "1280x1024x24",
                     static_cast<char*>(nullptr));
            ::_exit(127);
        }
        ::close(fds[1]);
        std::string number;
        char c = 0;
        pollfd p{fds[0], POLLIN, 0};
        while (::poll(&p, 1, 30000) > 0 && ::read(fds[0], &c, 1) == 1 && c != '\n') number += c;
        ::close(fds[0]);
        if (!number.empty()) mDisplay = ":" + number;
    }
    pid_t mPid = -1;
    std::string mDisplay;
};

/// The inputs the cases read, readable by everyone (the read-only cases run without root's
/// override of file modes).  The scene and the mesh are written at once; the files made by real runs
/// (a frame, its two tiles, an accuracy CSV) on first use, so that a shard makes only its own.
struct Inputs {
    std::string dir, scene, mesh;
};

const Inputs& inputs()
{
    static const Inputs in = [] {
        Inputs i;
        i.dir = (fs::temp_directory_path() / ("vn_fault_inputs_" + std::to_string(::getpid()))).string();
        fs::remove_all(i.dir);
        fs::create_directories(i.dir);
        fs::permissions(i.dir, fs::perms(0755));
        i.scene = i.dir + "/scene.json";
        std::ofstream(i.scene) << kScene;
        // An octahedron: 6 vertices, 8 faces, outward winding.
        i.mesh = i.dir + "/mesh.obj";
        std::ofstream(i.mesh) << "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
                                 "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
        for (const std::string& f : {i.scene, i.mesh}) fs::permissions(f, fs::perms(0644));
        return i;
    }();
    return in;
}

/// Runs @a args (voxnoise's) once to make files under the inputs folder; "" when they are there,
/// else what went wrong.  Folders 0755 and files 0644 afterwards, whatever the umask.
std::string makeInput(const std::string& args, const std::vector<std::string>& files)
{
    const Inputs& in = inputs();
    bool have = true;
    for (const std::string& f : files) have = have && fs::exists(in.dir + "/" + f);
    if (have) return "";
    const Result r = runScript(quote(kExe) + " " + args);
    for (const auto& e : fs::recursive_directory_iterator(in.dir))
        fs::permissions(e.path(), e.is_directory() ? fs::perms(0755) : fs::perms(0644));
    for (const std::string& f : files)
        if (!fs::exists(in.dir + "/" + f)) return "'" + args + "' made no " + f + " (exit " + std::to_string(r.code) + "): " + r.err;
    return "";
}

/// The inputs a case's command line names (IN/cloud_0001.vdb, IN/tiles, IN/report), made now.
std::string makeInputsOf(const std::string& args)
{
    const Inputs& in = inputs();
    std::string error;
    if (args.find("IN/cloud_0001.vdb") != std::string::npos) {
        error += makeInput("cloud " + quote(in.scene) + " -o " + quote(in.dir) + " --frames 1 --quiet", {"cloud_0001.vdb"});
        if (error.empty() && fs::file_size(in.dir + "/cloud_0001.vdb") < 20000) error += "the input frame is empty; ";
    }
    if (args.find("IN/tiles") != std::string::npos)
        for (int t = 1; t <= 2; ++t)
            error += makeInput("cloud " + quote(in.scene) + " -o " + quote(in.dir + "/tiles") + " --frames 1 --quiet --tile " +
                                   std::to_string(t) + "/2",
                               {"tiles/cloud_0001.tile000" + std::to_string(t) + "-of-0002.vdb"});
    if (args.find("IN/report") != std::string::npos)
        error += makeInput("report accuracy --quick --no-gpu --no-plot -o " + quote(in.dir + "/report"), {"report/accuracy.csv"});
    return error;
}

/// Removes the inputs when the tests are done.
struct RemoveInputs : ::testing::Environment {
    void TearDown() override
    {
        std::error_code ec;
        fs::remove_all(inputs().dir, ec);
    }
};
::testing::Environment* const kRemoveInputs = ::testing::AddGlobalTestEnvironment(new RemoveInputs);

enum class Fault { FileSizeLimit, ReadOnlyFolder };

struct Case {
    std::string name;
    /// The command line after the executable; OUT stands for the output folder, IN for the inputs.
    std::string args;
    /// The file the command is asked to write, relative to OUT.
    std::string target;
    std::string exe = kExe;
    bool display = false;   ///< VTK: runs on the test's own Xvfb display
    int limitKiB = 1;       ///< the file size limit; 0 for commands whose files are all tiny
    std::string lockedDir;  ///< the folder made read-only, relative to OUT ("" = OUT)
    std::function<void(const std::string& out)> prepare;
    std::string inputs;  ///< inputs that prepare reads (as the command line would name them)
};

std::string expand(std::string s, const std::string& out)
{
    const Inputs& in = inputs();
    for (size_t p; (p = s.find("OUT")) != std::string::npos;) s.replace(p, 3, out);
    for (size_t p; (p = s.find("IN/")) != std::string::npos;) s.replace(p, 3, in.dir + "/");
    return s;
}

void copyTiles(const std::string& out)
{
    for (const auto& e : fs::directory_iterator(inputs().dir + "/tiles")) fs::copy_file(e.path(), out + "/" + e.path().filename().string());
}

Case make(std::string name, std::string args, std::string target, std::string exe = kExe, bool display = false)
{
    Case c;
    c.name = std::move(name);
    c.args = std::move(args);
    c.target = std::move(target);
    c.exe = std::move(exe);
    c.display = display;
    return c;
}

std::vector<Case> cases()
{
    std::vector<Case> c;
    c.push_back(make("Cloud", "cloud IN/scene.json -o OUT --frames 1 --threads 2", "cloud_0001.vdb"));
    c.push_back(make("CloudTile", "cloud IN/scene.json -o OUT --frames 1 --tile 1/2", "cloud_0001.tile0001-of-0002.vdb"));
    c.push_back(make("Merge", "merge OUT --frames 1", "cloud_0001.vdb"));
    c.back().inputs = "IN/tiles";
    c.back().prepare = copyTiles;
#ifdef VOXNOISE_HAVE_RENDER
    const std::string mesh = "displace IN/scene.json --mesh IN/mesh.obj ";
    c.push_back(make("DisplaceVolumeVdb", mesh + "-o OUT/v.obj --volume --voxel-size 0.05 --amplitude 0.2 --vdb OUT/v.vdb", "v.vdb"));
    c.push_back(make("DisplaceMapExr", "displace IN/scene.json --map OUT/m.exr --map-size 64x64", "m.exr"));
    c.push_back(make("RenderVolume", "render IN/cloud_0001.vdb -o OUT/r.png --size 160x120", "r.png", kExe, true));
    c.push_back(make("RenderMesh", "render --mesh IN/mesh.obj -o OUT/r.png --size 160x120", "r.png", kExe, true));
    c.push_back(make("Plot", "plot IN/report/accuracy.csv -o OUT/p.png", "p.png", kRenderExe, true));
    c.push_back(make("RenderLitLightGrid", "render IN/cloud_0001.vdb -o OUT/r.png --size 160x120 --sun 300,35 --light-grid OUT/l.vdb",
                     "l.vdb", kExe, true));
#endif
#ifdef VOXNOISE_HAVE_GPU
    c.push_back(make("CrosscheckPng", "crosscheck --vertices 2000 --image-size 64 --png OUT/c.png", "c.png"));
    c.push_back(make("CrosscheckJson", "crosscheck --vertices 2000 --json OUT/c.json", "c.json"));
    c.push_back(make("CrosscheckVdb", "crosscheck --vertices 2000 --vdb OUT/c.vdb", "c.vdb"));
#endif
    c.push_back(make("ReportAccuracy", "report accuracy --quick --no-gpu --no-plot -o OUT", "accuracy.csv"));
    c.push_back(make("ReportFigure", "report figure -o OUT", "figure.png"));
    // A folder the command makes for its output is taken back when the write fails.
    c.push_back(make("ReportFigureNewFolder", "report figure -o OUT/new/figures", "new/figures/figure.png"));
    c.push_back(make("FarmSlurm", "farm slurm IN/scene.json -o OUT --frames 1-2 --tiles 2 --dry-run", "farm/tasks.txt"));
    c.back().limitKiB = 0;  // its files are a few hundred bytes each
    c.back().lockedDir = "farm";
    c.back().prepare = [](const std::string& out) { fs::create_directories(out + "/farm/logs"); };
    return c;
}

/// The mesh files of `displace` (io's mesh writer) and the slices (PNG and EXR).
std::vector<Case> meshAndSliceCases()
{
    std::vector<Case> c;
#ifdef VOXNOISE_HAVE_RENDER
    const std::string mesh = "displace IN/scene.json --mesh IN/mesh.obj ";
    c.push_back(make("DisplaceObj", mesh + "--subdivide 3 -o OUT/d.obj", "d.obj"));
    c.push_back(make("DisplacePly", mesh + "--subdivide 3 -o OUT/d.ply", "d.ply"));
    c.push_back(make("DisplaceStl", mesh + "--subdivide 3 -o OUT/d.stl", "d.stl"));
    c.push_back(make("DisplaceVolumeMesh", mesh + "-o OUT/v.obj --volume --voxel-size 0.05 --amplitude 0.2", "v.obj"));
    c.push_back(make("SlicePng", "slice IN/cloud_0001.vdb -o OUT/s.png", "s.png"));
    c.push_back(make("SliceExr", "slice IN/cloud_0001.vdb -o OUT/s.exr", "s.exr"));
#endif
    return c;
}

/// Every problem with what a failed run left in @a dir (recursively); empty when there is none.
std::string leftovers(const std::string& dir, const std::vector<std::string>& before)
{
    std::string bad;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        const std::string rel = fs::relative(e.path(), dir).string();
        if (std::find(before.begin(), before.end(), rel) != before.end()) continue;
        if (name.find(".tmp") != std::string::npos) bad += "temporary " + rel + "; ";
        else if (e.is_regular_file() && e.file_size() == 0) bad += "empty file " + rel + "; ";
        else if (e.is_regular_file() && name != ".voxnoise.lock") bad += "new file " + rel + "; ";
        else if (e.is_directory() && fs::is_empty(e.path())) bad += "new empty folder " + rel + "; ";
    }
    return bad;
}

std::vector<std::string> listing(const std::string& dir)
{
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir)) names.push_back(fs::relative(e.path(), dir).string());
    return names;
}

class WriteFault : public ::testing::TestWithParam<std::tuple<Case, Fault>> {};

TEST_P(WriteFault, ExitsOneNamesTheFileAndTheCauseAndLeavesNothing)
{
    const Case& c = std::get<0>(GetParam());
    const Fault fault = std::get<1>(GetParam());
    ASSERT_EQ(makeInputsOf(c.args + " " + c.inputs), "") << "making the inputs failed";

    const std::string out = (fs::temp_directory_path() / ("vn_fault_" + c.name + "_" + std::to_string(int(fault)) + "_" +
                                                          std::to_string(::getpid())))
                                .string();
    fs::remove_all(out);
    fs::create_directories(out);
    fs::permissions(out, fs::perms(0755));
    if (c.prepare) c.prepare(out);
    const std::vector<std::string> before = listing(out);
    const std::string locked = c.lockedDir.empty() ? out : out + "/" + c.lockedDir;
    const std::string target = out + "/" + c.target;

    const std::string display = c.display ? TestDisplay::display() : std::string();
    ASSERT_TRUE(!c.display || !display.empty()) << "Xvfb (package xvfb) did not start: the VTK cases need it";
    std::string inner = "export MESA_SHADER_CACHE_DISABLE=true; ";
    const std::string command = quote(c.exe) + " " + expand(c.args, out);
    if (fault == Fault::FileSizeLimit) {
        inner += "ulimit -f " + std::to_string(c.limitKiB) + "; trap '' XFSZ; exec " + command;
    } else {
        // Root ignores folder modes through CAP_DAC_OVERRIDE (and CAP_DAC_READ_SEARCH): the command
        // runs without them, as root still, so it reaches the build wherever the checkout is (under
        // /root or a mktemp -d folder, mode 0700, which another user could not enter) and meets the
        // 0555 folder as any user would.
        fs::permissions(locked, fs::perms(0555));
        if (isRoot()) inner += "exec setpriv --bounding-set=-dac_override,-dac_read_search -- " + command;
        else inner += "exec " + command;
    }
    // The VTK commands get this process's own display (not their own re-run under xvfb-run, which
    // would write its auth file under the same limits, nor the display the suite may run under,
    // whose auth file a command without root's override of file modes may not read).
    std::string script = inner;
    if (c.display) {
        script = "export DISPLAY=" + display + "; unset XAUTHORITY; " + inner;
    }
    const Result r = runScript(script);
    fs::permissions(locked, fs::perms(0755));

    SCOPED_TRACE("command: " + command + "\nstdout: " + r.out.substr(0, 2000) + "\nstderr: " + r.err.substr(0, 4096));
    EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal;
    EXPECT_EQ(r.code, 1);
    EXPECT_LE(r.err.size(), 4096u);
    EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << "terminal colour codes on stderr";
    // A read-only folder may be refused before any work, naming the folder (or its lock file).
    const std::string named = fault == Fault::FileSizeLimit ? target : locked;
    EXPECT_NE(r.err.find(named), std::string::npos) << "stderr does not name " << named;
    const char* cause = fault == Fault::FileSizeLimit ? "File too large" : "Permission denied";
    EXPECT_NE(r.err.find(cause), std::string::npos) << "stderr does not say '" << cause << "'";
    EXPECT_FALSE(fs::exists(target)) << target << " exists";
    EXPECT_EQ(r.out.find(target), std::string::npos) << "stdout names the target as if it had been written";
    EXPECT_EQ(leftovers(out, before), "");
    fs::remove_all(out);
}

std::string caseName(const ::testing::TestParamInfo<std::tuple<Case, Fault>>& info)
{
    return std::get<0>(info.param).name + (std::get<1>(info.param) == Fault::FileSizeLimit ? "_FileSizeLimit" : "_ReadOnlyFolder");
}

INSTANTIATE_TEST_SUITE_P(EveryWriter, WriteFault,
                         ::testing::Combine(::testing::ValuesIn(cases()),
                                            ::testing::Values(Fault::FileSizeLimit, Fault::ReadOnlyFolder)),
                         caseName);
INSTANTIATE_TEST_SUITE_P(MeshAndSliceWriters, WriteFault,
                         ::testing::Combine(::testing::ValuesIn(meshAndSliceCases()),
                                            ::testing::Values(Fault::FileSizeLimit, Fault::ReadOnlyFolder)),
                         caseName);

/// SIGTERM to a long cloud run, at a few moments after its first frame is complete: it exits
/// 128 + 15, the complete frames stay, and no temporary file is left.
TEST(WriteFaultSignal, SigtermDuringALongCloudRunLeavesNoTemporary)
{
    const Inputs& in = inputs();
    for (int delayMs : {0, 30, 90}) {
        const std::string out = (fs::temp_directory_path() / ("vn_fault_sigterm_" + std::to_string(delayMs) + "_" +
                                                              std::to_string(::getpid())))
                                    .string();
        fs::remove_all(out);
        fs::create_directories(out);
        const pid_t pid = ::fork();
        if (pid == 0) {
            const int null = ::open("/dev/null", O_RDWR);
            ::dup2(null, 0);
            ::dup2(null, 1);
            ::dup2(null, 2);
            ::execl(kExe.c_str(), "voxnoise", "cloud", in.scene.c_str(), "-o", out.c_str(), "--frames", "1-48", "--quiet",
                    static_cast<char*>(nullptr));
            ::_exit(127);
        }
        bool started = false;
        for (int i = 0; i < 6000 && !started; ++i) {  // up to 60 s for the first frame
            started = fs::exists(out + "/cloud_0001.vdb");
            if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
        ::kill(pid, SIGTERM);
        int status = 0;
        ::waitpid(pid, &status, 0);
        EXPECT_TRUE(started) << "the first frame never appeared";
        ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
        const int code = WEXITSTATUS(status);
        EXPECT_TRUE(code == 128 + SIGTERM || code == 0) << "exit " << code;  // 0: it finished first
        for (const auto& e : fs::directory_iterator(out)) {
            const std::string name = e.path().filename().string();
            EXPECT_EQ(name.find(".tmp"), std::string::npos) << "left " << name << " (delay " << delayMs << " ms)";
            if (e.is_regular_file() && name != ".voxnoise.lock") {
                EXPECT_GT(e.file_size(), 0u) << name;
            }
        }
        EXPECT_TRUE(fs::exists(out + "/cloud_0001.vdb"));
        fs::remove_all(out);
    }
}

}  // namespace
