/// @file fuzz_scene.cpp  libFuzzer target: the scene parser (volumes/src/scene.cpp) on any bytes.
///
/// Properties: parseScene either returns a scene or throws SceneError whose message names the
/// source; no other exception, no crash, no UB; a returned scene's canonical JSON (what
/// --print-scene prints) parses back to the same JSON.
#include <voxnoise/volumes/scene.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    using namespace voxnoise::volumes;
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const Scene s = parseScene(text, "fuzz.json");
        (void)domainIndexBox(s).voxels();
        const Scene again = parseScene(s.json, "printed.json");
        if (again.json != s.json) {
            std::fprintf(stderr, "the printed scene does not read back to itself\n");
            std::abort();
        }
    } catch (const SceneError& e) {
        if (std::string(e.what()).find("fuzz.json") == std::string::npos) {
            std::fprintf(stderr, "a scene error without the file name: %s\n", e.what());
            std::abort();
        }
    }
    return 0;
}
