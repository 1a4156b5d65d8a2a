/// @file cmd_render.cpp  `voxnoise render` and `voxnoise slice`: run voxnoise-render from the same folder.
///
/// VTK links libGL and gpu/ links libOSMesa; one process must never have both, so the VTK code is
/// its own executable and these commands only forward their arguments to it.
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

CommandSetup forwardTo(const char* sub)
{
    return [sub](CLI::App& app) -> std::function<int()> {
        app.set_help_flag();  // --help goes to voxnoise-render, which knows the options
        app.prefix_command();
        app.allow_extras();
        return [sub, &app]() -> int {
            const std::string exe = siblingExe("voxnoise-render");
            if (access(exe.c_str(), X_OK) != 0)
                throw UsageError("'" + exe + "' is missing: this build has no VTK renderer (build with -DVOXNOISE_BUILD_RENDER=ON, package libvtk9-dev)",
                                 kExitFailure);
            std::vector<std::string> args = {exe, sub};
            for (const std::string& a : app.remaining()) args.push_back(a);
            std::vector<char*> cargs;
            for (auto& a : args) cargs.push_back(a.data());
            cargs.push_back(nullptr);
            execv(exe.c_str(), cargs.data());
            throw UsageError("could not run '" + exe + "'", kExitFailure);
        };
    };
}

}  // namespace

CommandSetup renderCommand() { return forwardTo("render"); }
CommandSetup sliceCommand() { return forwardTo("slice"); }
CommandSetup displaceCommand() { return forwardTo("displace"); }

}  // namespace voxnoise::tools
