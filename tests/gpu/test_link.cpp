/// @file test_link.cpp  No executable may load both libOSMesa and libGL (every GL call would go to glvnd and do nothing).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace {

std::string ldd(const std::string& path)
{
    std::string out;
    FILE* p = popen(("ldd '" + path + "' 2>&1").c_str(), "r");
    if (!p) return out;
    char buf[512];
    while (fgets(buf, sizeof buf, p)) out += buf;
    pclose(p);
    return out;
}

bool loads(const std::string& lddOut, const std::string& lib)
{
    // "libGL.so.1 => ..." but not libGLX/libGLU/libGLdispatch/libglapi.
    size_t pos = 0;
    while ((pos = lddOut.find(lib + ".so", pos)) != std::string::npos) {
        if (pos == 0 || lddOut[pos - 1] == '\t' || lddOut[pos - 1] == ' ' || lddOut[pos - 1] == '/') return true;
        ++pos;
    }
    return false;
}

}  // namespace

TEST(Link, VoxnoiseGpuLoadsOsmesaAndNotLibGL)
{
    // crosscheck and report live in voxnoise-gpu, beside voxnoise (tools/CMakeLists.txt).
    const std::string exe = (std::filesystem::path(VOXNOISE_EXE).parent_path() / "voxnoise-gpu").string();
    const std::string out = ldd(exe);
    EXPECT_TRUE(loads(out, "libOSMesa")) << out;
    EXPECT_FALSE(loads(out, "libGL")) << out;
}

TEST(Link, VoxnoiseLoadsNeitherGlLibrary)
{
    // The main command starts without OSMesa / LLVM (0.1 s) or VTK's libGL: it forwards to the others.
    const std::string out = ldd(VOXNOISE_EXE);
    EXPECT_FALSE(loads(out, "libOSMesa")) << out;
    EXPECT_FALSE(loads(out, "libGL")) << out;
}

TEST(Link, ThisTestLoadsOsmesaAndNotLibGL)
{
    // Resolved here: inside popen, /proc/self would be the shell.
    const std::string out = ldd(std::filesystem::read_symlink("/proc/self/exe").string());
    EXPECT_TRUE(loads(out, "libOSMesa")) << out;
    EXPECT_FALSE(loads(out, "libGL")) << out;
}

TEST(Link, AssimpLoadsNoGlLibrary)
{
    // io/ reads and writes meshes with Assimp in every executable, voxnoise-gpu (OSMesa) and
    // voxnoise-render (VTK, libGL) alike: it must bring neither GL library with it.
    const std::string exe = (std::filesystem::path(VOXNOISE_EXE).parent_path() / "voxnoise-gpu").string();
    const std::string out = ldd(exe);
    const size_t at = out.find("libassimp.so");
    ASSERT_NE(at, std::string::npos) << "voxnoise-gpu should read meshes through Assimp\n" << out;
    const size_t from = out.find("=> ", at), to = out.find(" (", at);
    ASSERT_NE(from, std::string::npos) << out;
    ASSERT_NE(to, std::string::npos) << out;
    const std::string lib = out.substr(from + 3, to - from - 3);
    const std::string libOut = ldd(lib);
    EXPECT_NE(libOut.find("libc.so"), std::string::npos) << lib << "\n" << libOut;  // ldd ran on it
    EXPECT_FALSE(loads(libOut, "libGL")) << lib << "\n" << libOut;
    EXPECT_FALSE(loads(libOut, "libOSMesa")) << lib << "\n" << libOut;
}

TEST(Link, NoBuiltExecutableLoadsBoth)
{
    // Every executable of this build tree: the tools and the test binaries.
    namespace fs = std::filesystem;
    const fs::path root = fs::path(VOXNOISE_EXE).parent_path().parent_path();
    int checked = 0;
    for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied);
         it != fs::recursive_directory_iterator(); ++it) {
        if (!it->is_regular_file() || it->path().string().find("CMakeFiles") != std::string::npos) continue;
        const std::string p = it->path().string();
        if (access(p.c_str(), X_OK) != 0) continue;
        FILE* f = fopen(p.c_str(), "rb");
        char magic[4] = {0, 0, 0, 0};
        const bool elf = f && fread(magic, 1, 4, f) == 4 && magic[0] == 0x7f && magic[1] == 'E' && magic[2] == 'L' && magic[3] == 'F';
        if (f) fclose(f);
        if (!elf) continue;
        const std::string out = ldd(p);
        EXPECT_FALSE(loads(out, "libOSMesa") && loads(out, "libGL")) << p << "\n" << out;
        ++checked;
    }
    EXPECT_GE(checked, 2);
}
