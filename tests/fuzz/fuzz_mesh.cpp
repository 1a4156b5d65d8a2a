/// @file fuzz_mesh.cpp  libFuzzer target: io::readMesh on any bytes, as .obj, .ply and .stl.
///
/// Each input is written to a temporary file once per extension (readMesh picks the checks and
/// Assimp's reader by the extension) and read; an InputError is the expected answer to damage,
/// anything else (a crash, a leak, an ASan or UBSan report, another exception) is a finding.
#include <voxnoise/io/error.h>
#include <voxnoise/io/mesh.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static const std::string stem = [] {
        const char* tmp = std::getenv("TMPDIR");
        return std::string(tmp && *tmp ? tmp : "/tmp") + "/voxnoise_fuzz_mesh_" + std::to_string(::getpid());
    }();
    for (const char* ext : {".obj", ".ply", ".stl"}) {
        const std::string path = stem + ext;
        FILE* f = std::fopen(path.c_str(), "wb");
        if (!f) std::abort();
        if (size && std::fwrite(data, 1, size, f) != size) std::abort();
        std::fclose(f);
        try {
            const voxnoise::io::Mesh m = voxnoise::io::readMesh(path);
            // What readMesh returns has been checked: make the checks themselves part of the target.
            for (const auto& t : m.triangles)
                for (uint32_t c : t)
                    if (c >= m.points.size()) std::abort();
            for (const auto& p : m.points)
                for (double x : p)
                    if (!std::isfinite(x)) std::abort();
        } catch (const voxnoise::io::InputError&) {
        }
        std::remove(path.c_str());
    }
    return 0;
}
