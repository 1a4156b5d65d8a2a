/// @file gpu_main.cpp  voxnoise-gpu: the commands that link gpu/ (OSMesa); `voxnoise crosscheck` and
/// `voxnoise report` run it (forward.cpp says why), through the shared runner (runner.h).
#include "command.h"

#include <voxnoise/version.h>

namespace voxnoise::tools {

CommandSetup crosscheckCommand();
#ifdef VOXNOISE_HAVE_VOLUMES
CommandSetup reportCommand();
#endif

namespace {

const std::vector<Command>& gpuCommands()
{
    static const std::vector<Command> kCommands = {
#ifdef VOXNOISE_HAVE_VOLUMES
        {"report", "Accuracy against run time of every evaluation path, and the stability suite", reportCommand()},
#endif
        {"crosscheck", "Compare GPU (OSMesa) noise and displacement against the CPU and the voxels", crosscheckCommand()},
    };
    return kCommands;
}

}  // namespace

}  // namespace voxnoise::tools

int main(int argc, char** argv)
{
    using namespace voxnoise::tools;
    return runCommandLine({"voxnoise-gpu", "voxnoise-gpu " VOXNOISE_VERSION_STRING " - the GPU (OSMesa) commands of voxnoise",
                           "voxnoise-gpu " VOXNOISE_VERSION_STRING},
                          gpuCommands(), argc, argv);
}
