/// @file leaf_blosc.cpp  Blosc 1.21.3's frame for one buffer of floats, around LZ4 1.9.4's compressor.
///
/// What blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, nbytes, src, dest, nbytes + 16, "lz4", nbytes, 1)
/// does, read from c-blosc v1.21.3 blosc/blosc.c (blosc_compress_ctx, initialize_context_compression,
/// compute_blocksize, split_block, write_compression_header, blosc_compress_context, serial_blosc,
/// blosc_c), for the buffers a leaf gives (nbytes = 4 n, 1 <= n <= 512):
/// - the block is the whole buffer: the forced blocksize nbytes is raised to MIN_BUFFERSIZE (128) and
///   then clamped back to nbytes; one block, no leftover;
/// - the 16-byte header: format version 2, LZ4's format version 1, flags, typesize 4, nbytes, the
///   block size, the total size; then one int32 block start (20);
/// - flags: BLOSC_DOSHUFFLE (bit 0); "don't split" (bit 4) unless the block holds >= 128 elements
///   (split_block in its default BLOSC_FORWARD_COMPAT_SPLIT mode); LZ4's format code 1 at bit 5;
///   BLOSC_MEMCPYED (bit 1) for a buffer under 128 bytes, or when compression fails;
/// - the block is byte-shuffled (plane k holds byte k of every value) and cut into 4 planes (split) or
///   kept whole; each piece is an int32 size, then LZ4_compress_fast(piece, dest, size, maxout, 1)
///   (acceleration 10 - clevel) with maxout the piece size, less where the output would pass
///   nbytes + 16; a piece LZ4 cannot shrink (0, or its own size) is stored as it is;
/// - where even that does not fit, the frame is the header and the values copied (MEMCPYED).
///
/// LZ4_compress_fast clears its 16 KiB table each call (LZ4_initStream). fastReset skips the clear
/// and starts each input at a fresh offset (LZ4_prepareTable), so stale entries lie below the input
/// and are rejected (dictSmall). The output is the same: a cleared table's entries are index 0, the
/// input's first position, which LZ4 enters in the table first; a lookup can only find index 0 in a
/// bucket no position of this input has written, that is a bucket other than the first position's,
/// so its 4 bytes differ from the first position's and the candidate fails the read32 test, exactly
/// as a stale entry fails the range test. (LZ4 1.9.4 lib/lz4.c: LZ4_compress_generic_validated,
/// LZ4_prepareTable, LZ4_compress_fast_extState_fastReset.) tests/volumes/test_leaf_blosc.cpp and
/// the first-use check below compare the bytes with the library's.
#include "leaf_blosc.h"

#include <blosc.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#if VOXNOISE_FAST_IO
#define LZ4_STATIC_LINKING_ONLY  // LZ4_compress_fast_extState_fastReset: liblz4.a (the static library) only
#include <lz4.h>
#endif

namespace voxnoise::volumes {

int bloscLeafByLibrary(const float* values, size_t n, char* out)
{
    const size_t nbytes = n * sizeof(float);
    return blosc_compress_ctx(9, BLOSC_SHUFFLE, sizeof(float), nbytes, values, out, nbytes + BLOSC_MAX_OVERHEAD,
                              BLOSC_LZ4_COMPNAME, nbytes, 1);
}

#if !VOXNOISE_FAST_IO

int bloscLeaf(const float* values, size_t n, char* out) { return bloscLeafByLibrary(values, n, out); }
bool bloscLeafFramedHere() { return false; }

#else

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "Blosc's header words are little-endian, as memcpy writes them here");

namespace {

constexpr int32_t kHeader = BLOSC_MAX_OVERHEAD;  // 16
constexpr int32_t kMinBuffer = 128;              // blosc.c's MIN_BUFFERSIZE
constexpr size_t kMaxValues = 512;

void put32(uint8_t* p, int32_t v) { std::memcpy(p, &v, 4); }

/// Blosc's byte shuffle for 4-byte values: byte k of value i goes to planes[k n + i].
void shuffle4(const uint8_t* src, size_t n, uint8_t* planes)
{
    size_t i = 0;
#if defined(__SSE2__)
    // 16 values a step: for each byte k, (value >> 8k) & 0xff in 32-bit lanes, narrowed to bytes by
    // two packs (the lanes are 0..255, so neither saturates) in value order.
    const __m128i low = _mm_set1_epi32(0xff);
    for (; i + 16 <= n; i += 16) {
        __m128i v[4];
        for (int j = 0; j < 4; ++j) v[j] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 4 * i + 16 * j));
        for (int k = 0; k < 4; ++k) {
            __m128i b[4];
            for (int j = 0; j < 4; ++j) {
                b[j] = _mm_and_si128(v[j], low);
                v[j] = _mm_srli_epi32(v[j], 8);
            }
            const __m128i p = _mm_packus_epi16(_mm_packs_epi32(b[0], b[1]), _mm_packs_epi32(b[2], b[3]));
            _mm_storeu_si128(reinterpret_cast<__m128i*>(planes + k * n + i), p);
        }
    }
#endif
    for (; i < n; ++i) {
        for (size_t k = 0; k < 4; ++k) planes[k * n + i] = src[4 * i + k];
    }
}

/// This thread's LZ4 state, initialised once (LZ4_initStream); fastReset keeps it usable.
LZ4_stream_t* threadState()
{
    thread_local std::unique_ptr<LZ4_stream_t> state;
    if (!state) {
        state = std::make_unique<LZ4_stream_t>();
        LZ4_initStream(state.get(), sizeof(LZ4_stream_t));
    }
    return state.get();
}

/// The frame of blosc_compress_ctx (the file's comment), for 1 <= n <= 512.
int frameHere(const float* values, size_t n, char* out, LZ4_stream_t* state)
{
    const int32_t nbytes = int32_t(n * sizeof(float)), destsize = nbytes + kHeader;
    const bool split = int32_t(n) >= kMinBuffer;  // split_block: typesize 4 <= 16 and blocksize / 4 >= 128
    auto* d = reinterpret_cast<uint8_t*>(out);
    d[0] = BLOSC_VERSION_FORMAT;
    d[1] = BLOSC_LZ4_VERSION_FORMAT;
    d[3] = uint8_t(sizeof(float));
    put32(d + 4, nbytes);  // the buffer
    put32(d + 8, nbytes);  // the block
    uint8_t flags = uint8_t(BLOSC_DOSHUFFLE | (split ? 0 : 0x10) | (BLOSC_LZ4_FORMAT << 5));
    int32_t total = 0;
    bool copy = nbytes < kMinBuffer;
    if (!copy) {
        alignas(16) uint8_t planes[kMaxValues * sizeof(float)];
        shuffle4(reinterpret_cast<const uint8_t*>(values), n, planes);
        const int32_t pieces = split ? 4 : 1, piece = nbytes / pieces;
        int32_t at = kHeader + 4;
        put32(d + kHeader, at);  // the one block's start
        for (int32_t j = 0; j < pieces && !copy; ++j) {
            at += 4;
            int32_t maxout = piece;
            if (at + maxout > destsize) maxout = destsize - at;
            if (maxout <= 0) {
                copy = true;
                break;
            }
            const char* in = reinterpret_cast<const char*>(planes) + j * piece;
            int32_t c = LZ4_compress_fast_extState_fastReset(state, in, out + at, piece, maxout, 1);
            if (c > maxout || c < 0) return -1;  // Blosc's -1 / -2 (LZ4 never does this)
            if (c == 0 || c == piece) {
                if (at + piece > destsize) {
                    copy = true;
                    break;
                }
                std::memcpy(out + at, in, size_t(piece));
                c = piece;
            }
            put32(d + at - 4, c);
            at += c;
        }
        total = at;
    }
    if (copy) {
        flags |= BLOSC_MEMCPYED;
        std::memcpy(out + kHeader, values, size_t(nbytes));
        total = kHeader + nbytes;
    }
    d[2] = flags;
    put32(d + 12, total);
    return total;
}

/// A few hundred buffers of every kind the frame meets (copied, whole, split; compressible, partly,
/// not at all), in a sequence long enough for fastReset to clear its table on the way, through the
/// frame and through the library: true when every byte agrees.
bool agreesWithLibrary()
{
    const size_t lengths[] = {1, 2, 31, 32, 33, 100, 127, 128, 129, 300, 511, 512};
    std::vector<float> v(kMaxValues);
    std::vector<char> here(kMaxValues * 4 + kHeader), lib(here.size());
    auto state = std::make_unique<LZ4_stream_t>();
    LZ4_initStream(state.get(), sizeof(LZ4_stream_t));
    uint64_t s = 0x9e3779b97f4a7c15ULL;
    auto next = [&s] {  // splitmix64
        uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return z ^ (z >> 31);
    };
    for (int pass = 0; pass < 3; ++pass) {
        for (int kind = 0; kind < 6; ++kind) {
            for (const size_t n : lengths) {
                for (size_t i = 0; i < n; ++i) {
                    const float t = float(i) / 512.0f;
                    switch (kind) {
                    case 0: v[i] = 0.0f; break;
                    case 1: v[i] = 0.25f + 0.5f * t; break;  // a ramp
                    case 2: {
                        const uint32_t bits = uint32_t(next());
                        std::memcpy(&v[i], &bits, 4);  // any bits
                        break;
                    }
                    case 3: v[i] = 0.5f + 0.4f * float(uint32_t(next() >> 40)) / 16777216.0f; break;  // a density's spread
                    case 4: v[i] = (i / 7) % 3 == 0 ? 1.0f : 0.125f * float(i % 5); break;            // runs and repeats
                    default: v[i] = float(next() % 4) * 0.25f; break;                                 // few values
                    }
                }
                const int a = frameHere(v.data(), n, here.data(), state.get());
                const int b = bloscLeafByLibrary(v.data(), n, lib.data());
                if (a != b || a <= 0 || std::memcmp(here.data(), lib.data(), size_t(a)) != 0) return false;
            }
        }
    }
    return true;
}

bool verified()
{
    // The versions read: the frame above is Blosc 1.21.3's; fastReset's behaviour, LZ4 1.9.4's.
    if (std::strcmp(BLOSC_VERSION_STRING, "1.21.3") != 0 || LZ4_VERSION_NUMBER != 10904) return false;
    if (std::strcmp(blosc_get_version_string(), "1.21.3") != 0 || LZ4_versionNumber() != 10904) return false;
    char* lib = nullptr;
    char* version = nullptr;
    if (blosc_get_complib_info(BLOSC_LZ4_COMPNAME, &lib, &version) < 0) return false;
    const bool sameLz4 = version && std::strcmp(version, LZ4_VERSION_STRING) == 0;
    std::free(lib);
    std::free(version);
    // blosc_compress (not _ctx) sets the process's split mode from BLOSC_SPLITMODE.
    return sameLz4 && !std::getenv("BLOSC_SPLITMODE") && agreesWithLibrary();
}

}  // namespace

bool bloscLeafFramedHere()
{
    static const bool here = verified();
    return here;
}

int bloscLeaf(const float* values, size_t n, char* out)
{
    if (n == 0 || n > kMaxValues || !bloscLeafFramedHere()) return bloscLeafByLibrary(values, n, out);
    return frameHere(values, n, out, threadState());
}

#endif  // VOXNOISE_FAST_IO

}  // namespace voxnoise::volumes
