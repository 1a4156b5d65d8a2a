/// @file cmd_merge.cpp  `voxnoise merge DIR`: join the spatial tiles of each frame into the frame file.
#include "command.h"

#include <voxnoise/volumes/tiles.h>

#include <climits>
#include <cstdio>
#include <tuple>
#include <iostream>

namespace voxnoise::tools {

/// "A-B" or "A" into [first, last]; throws UsageError naming @a option.
std::pair<int, int> parseFrameRange(const std::string& text, const std::string& option)
{
    int a = 0, b = 0;
    char extra = 0;
    if (std::sscanf(text.c_str(), "%d-%d%c", &a, &b, &extra) == 2) {
    } else if (std::sscanf(text.c_str(), "%d%c", &a, &extra) == 1) {
        b = a;
    } else {
        throw UsageError(option + " '" + text + "' must be A-B or A (frame numbers)");
    }
    if (a > b) throw UsageError(option + " " + text + ": the first frame is after the last");
    return {a, b};
}

CommandSetup mergeCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto dir = std::make_shared<std::string>();
        auto frames = std::make_shared<std::string>();
        sub.add_option("dir", *dir, "Folder with the tile files (NAME.tileIIII-of-NNNN.vdb)")->required();
        sub.add_option("--frames", *frames, "Only these frames, A-B");
        auto remove = std::make_shared<bool>(false);
        sub.add_flag("--remove-tiles", *remove, "Delete the tile files of each frame once it is merged");
        sub.footer("Each merged frame is bit-identical (topology and values) to the untiled run of the same scene.\n"
                   "An incomplete or mismatched set (different scene, version or partition) is refused, naming what is missing.");
        return [dir, frames, remove]() -> int {
            int first = INT_MIN, last = INT_MAX;
            if (!frames->empty()) std::tie(first, last) = parseFrameRange(*frames, "--frames");
            std::vector<volumes::TileSet> sets;
            try {
                sets = volumes::findTileSets(*dir, first, last);
            } catch (const std::runtime_error& e) {
                throw UsageError(e.what());
            }
            if (sets.empty()) throw UsageError("no tile files (NAME.tileIIII-of-NNNN.vdb) in '" + *dir + "'" +
                                               (frames->empty() ? "" : " for frames " + *frames));
            int failed = 0, badInput = 0;
            for (const auto& set : sets) {
                try {
                    const uint64_t active = volumes::mergeTiles(set);
                    std::cout << "frame " << set.frame << ": " << set.count << " tiles -> " << set.framePath << " (" << active
                              << " active voxels)\n";
                    if (*remove)
                        for (const auto& f : set.files) std::remove(f.c_str());
                } catch (const std::invalid_argument& e) {  // io::InputError: a damaged or mismatched tile
                    std::cerr << "voxnoise merge: " << e.what() << "\n";
                    ++badInput;
                } catch (const std::exception& e) {
                    std::cerr << "voxnoise merge: " << e.what() << "\n";
                    ++failed;
                }
            }
            return failed ? kExitFailure : badInput ? kExitBadInput : kExitOk;
        };
    };
}

}  // namespace voxnoise::tools
