/// @file fuzz_json_lines.cpp  libFuzzer target: the scanner that maps JSON pointers to lines (volumes/src/json_lines.h).
// jsonLines runs on every scene text before nlohmann's parser does (scene.cpp), so it sees any
// bytes a user gives `voxnoise cloud`: it must end, stay in bounds and give lines inside the text.
#include "json_lines.h"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

using namespace voxnoise::volumes::detail;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    // First byte: length of the literal for pointerOfLiteral (0..15), then the literal, then the text.
    if (size == 0) return 0;
    const size_t tokenSize = std::min<size_t>(data[0] % 16, size - 1);
    const std::string token(reinterpret_cast<const char*>(data + 1), tokenSize);
    const std::string text(reinterpret_cast<const char*>(data + 1 + tokenSize), size - 1 - tokenSize);

    const int lines = lineOfOffset(text, text.size());
    int newlines = 1;
    for (char c : text) newlines += c == '\n';
    if (lines != newlines) std::abort();
    for (const auto& [pointer, line] : jsonLines(text)) {
        if (line < 1 || line > lines) std::abort();                       // a line outside the text
        if (!pointer.empty() && pointer[0] != '/') std::abort();         // not a JSON pointer
    }
    const std::string found = pointerOfLiteral(text, token);
    if (!found.empty() && found[0] != '/') std::abort();
    return 0;
}
