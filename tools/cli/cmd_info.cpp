/// @file cmd_info.cpp  `voxnoise info FILE.vdb`: grids, class, bounding boxes, voxel size, active voxels, memory, range, metadata.
#include "command.h"

#include <voxnoise/volumes/grid_io.h>

#include <iostream>
#include <stdexcept>

namespace voxnoise::tools {

CommandSetup infoCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto file = std::make_shared<std::string>();
        auto scene = std::make_shared<bool>(false);
        sub.add_option("FILE", *file, "A .vdb file")->required();
        sub.add_flag("--scene", *scene, "Print only the scene JSON stored in a voxnoise file (a scene to rerun)");
        return [file, scene]() -> int {
            // grid_io: a missing, damaged or truncated file is an io::InputError (exit 2) naming it.
            if (*scene) {
                const std::string json = volumes::sceneOfVdb(*file);
                if (json.empty()) throw UsageError(*file + " has no voxnoise_scene metadata (not written by voxnoise cloud)", kExitBadInput);
                std::cout << json << "\n";
                return kExitOk;
            }
            volumes::describeVdb(*file, std::cout);
            return kExitOk;
        };
    };
}

}  // namespace voxnoise::tools
