/// @file main.cpp  The voxnoise command line: its command table, run by the shared runner (runner.h).
#include "command.h"

#include <voxnoise/version.h>

namespace voxnoise::tools {

CommandSetup sampleCommand();
#ifdef VOXNOISE_HAVE_VOLUMES
CommandSetup cloudCommand();
CommandSetup infoCommand();
CommandSetup mergeCommand();
CommandSetup farmCommand();
CommandSetup displaceCommand();
#if defined(VOXNOISE_HAVE_REPORT) && !defined(VOXNOISE_HAVE_GPU)
CommandSetup reportCommand();
#endif
#endif
#ifdef VOXNOISE_HAVE_RENDER
CommandSetup renderCommand();
CommandSetup sliceCommand();
#endif

namespace {

#ifdef VOXNOISE_HAVE_GPU
// voxnoise-gpu (gpu_main.cpp) holds the commands that link gpu/ (OSMesa); voxnoise forwards to it.
constexpr const char* kNoGpu = "this build has no GPU executable (package libosmesa6-dev, -DVOXNOISE_BUILD_GPU=ON)";
#endif

const std::vector<Command>& voxnoiseCommands()
{
    static const std::vector<Command> kCommands = {
        {"sample", "Evaluate a noise at points read from standard input, one value per line", sampleCommand()},
#ifdef VOXNOISE_HAVE_VOLUMES
        {"cloud", "Fill sparse OpenVDB grids with an animated cloud scene (the main job)", cloudCommand()},
        {"info", "Describe the grids of a .vdb file", infoCommand()},
        {"merge", "Join the spatial tiles of each frame (voxnoise cloud --tile) into the frame file, bit-identically",
         mergeCommand()},
        {"farm", "Run a scene's frames and tiles as a Slurm job array (farm slurm), and follow it (farm status)",
         farmCommand()},
        {"displace", "Displace a mesh by fractal noise (vertex or volume path), or write an EXR map", displaceCommand()},
#if defined(VOXNOISE_HAVE_REPORT) && defined(VOXNOISE_HAVE_GPU)
        {"report", "Accuracy against run time of every evaluation path, and the stability suite (runs voxnoise-gpu)",
         forwardCommand("voxnoise-gpu", "report", kNoGpu)},
#elif defined(VOXNOISE_HAVE_REPORT)
        {"report", "Accuracy against run time of every evaluation path, and the stability suite", reportCommand()},
#endif
#endif
#ifdef VOXNOISE_HAVE_GPU
        {"crosscheck", "Compare GPU (OSMesa) noise and displacement against the CPU and the voxels (runs voxnoise-gpu)",
         forwardCommand("voxnoise-gpu", "crosscheck", kNoGpu)},
#endif
#ifdef VOXNOISE_HAVE_RENDER
        {"render", "Volume-render a .vdb (or a cloud_####.vdb sequence) or a mesh to PNG (runs voxnoise-render)",
         renderCommand()},
        {"slice", "Cut a slice of a .vdb grid to a colour-mapped PNG or an exact EXR (runs voxnoise-render)", sliceCommand()},
#endif
    };
    return kCommands;
}

}  // namespace

}  // namespace voxnoise::tools

int main(int argc, char** argv)
{
    using namespace voxnoise::tools;
    return runCommandLine({"voxnoise",
                           "voxnoise " VOXNOISE_VERSION_STRING
                           " - fractal 3D/4D noise (Perlin 1985/2002, Olano's modified noise) into sparse OpenVDB volumes",
                           "voxnoise " VOXNOISE_VERSION_STRING},
                          voxnoiseCommands(), argc, argv);
}
