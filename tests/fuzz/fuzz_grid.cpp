/// @file fuzz_grid.cpp  libFuzzer target for the .vdb reader (volumes/grid_io.h): any bytes are a grid
/// or one io::InputError, never a crash, a leak or undefined behaviour.
///
/// The structural check runs in this process, so the fuzzer sees its coverage.  OpenVDB itself
/// reads in a forked child (a crash there is the defence working, reported as InputError); with
/// VOXNOISE_DEBUG=read-in-process it reads here instead, to fuzz OpenVDB 10 directly.
/// Seeds: tests/fuzz/corpus/grid/ (small real cloud frames).
#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_io.h>

#include <sanitizer/common_interface_defs.h>

#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>

#include <pthread.h>
#include <unistd.h>

namespace {
// The reader's child (runIsolated) crashing on damaged bytes is the defence working, and it dies
// by the signal (the child resets the fatal signals' handlers). What ASan finds there (a heap
// overflow inside OpenVDB: no signal) would still call libFuzzer's death callback, which writes a
// crash input per such child: 1229 of them in one 30 s run before this. In the child the callback
// goes; this process keeps it, so a finding here is still an artifact. run_fuzzer.sh fails a run
// that leaves an artifact.
[[maybe_unused]] const int kChildQuiet = ::pthread_atfork(nullptr, nullptr, [] { __sanitizer_set_death_callback(nullptr); });
}  // namespace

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
