/// @file fuzz_sample.cpp  libFuzzer target: `voxnoise sample`'s input parser (tools/cli/sample_input.h).
///
/// Properties: the parser either takes the input or throws io::InputError naming a line; the
/// result does not depend on how the bytes are split into feed() calls; dims is 0 to 4 and the
/// coordinates a whole number of points.
#include "sample_input.h"

#include <voxnoise/io/error.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct Outcome {
    bool ok = false;
    std::string error;
    std::vector<double> points;
    int dims = 0;
};

Outcome parse(const char* data, size_t size, size_t chunk)
{
    Outcome o;
    voxnoise::tools::SampleParser p;
    try {
        for (size_t at = 0; at < size; at += chunk) p.feed(data + at, std::min(chunk, size - at));
        p.finish();
        o.ok = true;
    } catch (const voxnoise::io::InputError& e) {
        o.error = e.what();
        if (o.error.rfind("line ", 0) != 0) {
            std::fprintf(stderr, "an error that does not name the line: %s\n", e.what());
            std::abort();
        }
    }
    o.points = p.points();
    o.dims = p.dims();
    return o;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b)
{
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size)
{
    const char* data = reinterpret_cast<const char*>(bytes);
    const Outcome whole = parse(data, size, size ? size : 1);
    const size_t chunk = size ? 1 + bytes[0] % 7 : 1;
    const Outcome split = parse(data, size, chunk);
    if (whole.ok != split.ok || whole.error != split.error || whole.dims != split.dims ||
        (whole.ok && !sameBits(whole.points, split.points))) {
        std::fprintf(stderr, "the result depends on the chunk size %zu\n", chunk);
        std::abort();
    }
    if (whole.dims < 0 || whole.dims > 4 || (whole.dims && whole.points.size() % size_t(whole.dims) != 0) ||
        (!whole.dims && !whole.points.empty())) {
        std::fprintf(stderr, "dims %d with %zu coordinates\n", whole.dims, whole.points.size());
        std::abort();
    }
    return 0;
}
