/// @file fuzz_grid.cpp  libFuzzer target for the .vdb reader (volumes/grid_io.h): any bytes are a grid
/// or one io::InputError, never a crash, a leak or undefined behaviour.
///
/// The structural check runs in this process, so the fuzzer sees its coverage.  OpenVDB itself
/// reads in a forked child (a crash there is the defence working, reported as InputError); with
/// VOXNOISE_GRID_READ_IN_PROCESS=1 it reads here instead, to fuzz OpenVDB 10 directly.
/// Seeds: tests/fuzz/corpus/grid/ (small real cloud frames).
#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_io.h>

#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const std::string path = "/tmp/voxnoise_fuzz_grid_" + std::to_string(::getpid()) + ".vdb";
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
        if (size) std::fwrite(data, 1, size, f);
        std::fclose(f);
    } else {
        return 0;
    }
    using namespace voxnoise;
    try {
        const volumes::VdbLayout layout = volumes::checkVdbFile(path);
        for (const auto& g : layout.grids) {
            if (g.type != "Tree_float_5_4_3") continue;
            volumes::readDenseVolume(path, g.name, 4096);
            volumes::readSlice(path, g.name, 2, {});
            break;
        }
        std::ostringstream info;
        volumes::describeVdb(path, info);
    } catch (const io::InputError&) {
        // The expected outcome for damaged bytes.
    }
    return 0;
}
