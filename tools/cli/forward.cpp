/// @file forward.cpp  Subcommands that run a sibling executable: voxnoise-render (VTK, libGL) and
/// voxnoise-gpu (OSMesa).
///
/// One process must never load both libGL and libOSMesa, and the main command should not pay for
/// either: loading libOSMesa (with libLLVM) alone costs about 0.1 s at every start.  So the VTK code
/// and the GPU code are executables of their own, and these commands forward their arguments.
#include "command.h"

#include <string>
#include <unistd.h>
#include <vector>

namespace voxnoise::tools {

namespace {

std::string siblingExe(const std::string& name)
{
    char self[4096];
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return name;
    self[n] = '\0';
    std::string dir(self);
    return dir.substr(0, dir.rfind('/') + 1) + name;
}

}  // namespace

CommandSetup forwardCommand(const char* exeName, const char* sub, const char* missing)
{
    return [exeName, sub, missing](CLI::App& app) -> std::function<int()> {
        app.set_help_flag();  // --help goes to the executable that knows the options
        app.prefix_command();
        app.allow_extras();
        return [exeName, sub, missing, &app]() -> int {
            const std::string exe = siblingExe(exeName);
            if (access(exe.c_str(), X_OK) != 0) throw UsageError("'" + exe + "' is missing: " + missing, kExitFailure);
            std::vector<std::string> args = {"voxnoise", sub};  // argv[0]: usage lines read "voxnoise SUB"
            for (const std::string& a : app.remaining()) args.push_back(a);
            std::vector<char*> cargs;
            for (auto& a : args) cargs.push_back(a.data());
            cargs.push_back(nullptr);
            execv(exe.c_str(), cargs.data());
            throw UsageError("could not run '" + exe + "'", kExitFailure);
        };
    };
}

#ifdef VOXNOISE_HAVE_RENDER
namespace {
constexpr const char* kNoRender = "this build has no VTK renderer (build with -DVOXNOISE_BUILD_RENDER=ON, package libvtk9-dev)";
}
CommandSetup renderCommand() { return forwardCommand("voxnoise-render", "render", kNoRender); }
CommandSetup sliceCommand() { return forwardCommand("voxnoise-render", "slice", kNoRender); }
#endif

}  // namespace voxnoise::tools
