/// @file headless.cpp  Re-exec under xvfb-run when no X display is set.
#include "headless.h"

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

namespace voxnoise::render {

namespace {
bool onPath(const std::string& exe)
{
    const char* path = std::getenv("PATH");
    std::string p = path ? path : "/usr/bin:/bin";
    size_t start = 0;
    while (start <= p.size()) {
        const size_t colon = p.find(':', start);
        const std::string dir = p.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
        if (!dir.empty() && access((dir + "/" + exe).c_str(), X_OK) == 0) return true;
        if (colon == std::string::npos) break;
        start = colon + 1;
    }
    return false;
}
}  // namespace

void ensureDisplay(int argc, char** argv)
{
    const char* display = std::getenv("DISPLAY");
    if (display && *display) return;
    if (std::getenv("VOXNOISE_UNDER_XVFB"))
        throw std::runtime_error("xvfb-run started but no DISPLAY is set; check that Xvfb runs (xvfb-run -a true)");
    if (!onPath("xvfb-run") || !onPath("Xvfb"))
        throw std::runtime_error("there is no X display (DISPLAY is unset) and Xvfb is not installed; "
                                 "install it with 'sudo apt-get install xvfb xauth' (or run scripts/setup.sh), "
                                 "or set DISPLAY. Slices (voxnoise slice) need no display.");
    setenv("VOXNOISE_UNDER_XVFB", "1", 1);
    std::vector<std::string> args = {"xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", "/proc/self/exe"};
    // /proc/self/exe of the child would be xvfb-run: resolve our own binary now.
    char self[4096];
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n > 0) {
        self[n] = '\0';
        args[4] = self;
    }
    for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
    std::vector<char*> cargs;
    for (auto& a : args) cargs.push_back(a.data());
    cargs.push_back(nullptr);
    execvp("xvfb-run", cargs.data());
    throw std::runtime_error("could not start xvfb-run");
}

}  // namespace voxnoise::render
