/// @file debug.h  VOXNOISE_DEBUG: the one environment switch for A/B runs and tests, a comma-separated
/// list of words that each take a slower path with the same result.
///
///   no-stream        frames are written after the fill, not streamed to the file during it
///   no-direct-io     files are written through the page cache (no O_DIRECT)
///   openvdb-writer   openvdb::io::File writes every .vdb (as `voxnoise cloud --vdb-writer openvdb`)
///   read-in-process  .vdb files are read in this process, not in a child (volumes/grid_io.h)
///   simd=LEVEL       the batch kernels' level: AVX-512-VBMI, AVX-512, AVX2, SSE2 or scalar (batch.h)
///
/// `voxnoise` names a word it does not know in one line at its start (unknownDebugWords).
#pragma once

#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace voxnoise::noise {

/// The words of VOXNOISE_DEBUG, as they are written (empty ones left out).
inline std::vector<std::string> debugWords()
{
    std::vector<std::string> words;
    const char* env = std::getenv("VOXNOISE_DEBUG");
    if (!env) return words;
    std::string_view rest(env);
    while (!rest.empty()) {
        const size_t comma = rest.find(',');
        const std::string_view w = rest.substr(0, comma);
        if (!w.empty()) words.emplace_back(w);
        if (comma == std::string_view::npos) break;
        rest.remove_prefix(comma + 1);
    }
    return words;
}

/// Whether VOXNOISE_DEBUG holds @a word.
inline bool debugSwitch(std::string_view word)
{
    for (const std::string& w : debugWords())
        if (w == word) return true;
    return false;
}

/// The value of the word `key=value` in VOXNOISE_DEBUG, or "" where there is none.
inline std::string debugValue(std::string_view key)
{
    for (const std::string& w : debugWords())
        if (w.size() > key.size() && w.compare(0, key.size(), key) == 0 && w[key.size()] == '=') return w.substr(key.size() + 1);
    return "";
}

/// The words above (simd=LEVEL standing for every simd=...).
constexpr std::string_view kDebugWords[] = {"no-stream", "no-direct-io", "openvdb-writer", "read-in-process", "simd=LEVEL"};

/// The words of VOXNOISE_DEBUG that are none of kDebugWords.
inline std::vector<std::string> unknownDebugWords()
{
    std::vector<std::string> unknown;
    for (const std::string& w : debugWords()) {
        const std::string_view bare = w.rfind("simd=", 0) == 0 ? std::string_view("simd=LEVEL") : std::string_view(w);
        bool known = false;
        for (std::string_view k : kDebugWords) known = known || k == bare;
        if (!known) unknown.push_back(w);
    }
    return unknown;
}

}  // namespace voxnoise::noise
