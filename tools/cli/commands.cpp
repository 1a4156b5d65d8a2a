/// @file commands.cpp  The one list of subcommands compiled into this build.
#include "command.h"

#include <cmath>
#include <cstdlib>

namespace voxnoise::tools {

CommandSetup sampleCommand();
#ifdef VOXNOISE_HAVE_VOLUMES
CommandSetup cloudCommand();
CommandSetup infoCommand();
CommandSetup mergeCommand();
CommandSetup farmCommand();
CommandSetup reportCommand();
#endif
#ifdef VOXNOISE_HAVE_GPU
CommandSetup crosscheckCommand();
#endif

// voxnoise-gpu (VOXNOISE_GPU_EXE) holds the commands that link gpu/ (OSMesa); voxnoise forwards to it.
#if defined(VOXNOISE_HAVE_GPU) && !defined(VOXNOISE_GPU_EXE)
#define VOXNOISE_FORWARD_GPU 1
namespace {
constexpr const char* kNoGpu = "this build has no GPU executable (package libosmesa6-dev, -DVOXNOISE_BUILD_GPU=ON)";
}
#endif
#ifdef VOXNOISE_HAVE_RENDER
CommandSetup renderCommand();
CommandSetup sliceCommand();
CommandSetup displaceCommand();
#endif

const std::vector<Command>& commands()
{
    static const std::vector<Command> kCommands = {
#ifdef VOXNOISE_GPU_EXE
#ifdef VOXNOISE_HAVE_VOLUMES
        {"report", "Accuracy against run time of every evaluation path, and the stability suite", reportCommand()},
#endif
        {"crosscheck", "Compare GPU (OSMesa) noise and displacement against the CPU and the voxels", crosscheckCommand()},
#else
        {"sample", "Evaluate a noise at points read from standard input, one value per line", sampleCommand()},
#ifdef VOXNOISE_HAVE_VOLUMES
        {"cloud", "Fill sparse OpenVDB grids with an animated cloud scene (the main job)", cloudCommand()},
        {"info", "Describe the grids of a .vdb file", infoCommand()},
        {"merge", "Join the spatial tiles of each frame (voxnoise cloud --tile) into the frame file, bit-identically",
         mergeCommand()},
        {"farm", "Run a scene's frames and tiles as a Slurm job array (farm slurm), and follow it (farm status)",
         farmCommand()},
#ifdef VOXNOISE_FORWARD_GPU
        {"report", "Accuracy against run time of every evaluation path, and the stability suite (runs voxnoise-gpu)",
         forwardCommand("voxnoise-gpu", "report", kNoGpu)},
#else
        {"report", "Accuracy against run time of every evaluation path, and the stability suite", reportCommand()},
#endif
#endif
#ifdef VOXNOISE_FORWARD_GPU
        {"crosscheck", "Compare GPU (OSMesa) noise and displacement against the CPU and the voxels (runs voxnoise-gpu)",
         forwardCommand("voxnoise-gpu", "crosscheck", kNoGpu)},
#endif
#ifdef VOXNOISE_HAVE_RENDER
        {"render", "Volume-render a .vdb (or a cloud_####.vdb sequence) or a mesh to PNG (runs voxnoise-render)",
         renderCommand()},
        {"slice", "Cut a slice of a .vdb grid to a colour-mapped PNG or an exact EXR (runs voxnoise-render)", sliceCommand()},
        {"displace", "Displace a mesh by fractal noise (vertex or volume path), or write an EXR map (runs voxnoise-render)",
         displaceCommand()},
#endif
#endif  // VOXNOISE_GPU_EXE
    };
    return kCommands;
}

std::vector<double> parseNumberList(const std::string& text, const std::string& what)
{
    std::vector<double> out;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t comma = text.find(',', start);
        const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || end == item.c_str() || *end != '\0')
            throw UsageError(what + ": '" + item + "' is not a number (expected a comma-separated list such as 0,0,0,48)");
        if (!std::isfinite(v)) throw UsageError(what + ": '" + item + "' is not finite");
        out.push_back(v);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

}  // namespace voxnoise::tools
