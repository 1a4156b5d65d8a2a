/// @file leaf_blosc.h  Blosc's bytes for one leaf's active values, framed here around LZ4 (volumes-internal).
///
/// OpenVDB 10's io::bloscToStream compresses a leaf's n active floats with
///   blosc_compress_ctx(9, BLOSC_SHUFFLE, 4, 4 n, values, out, 4 n + BLOSC_MAX_OVERHEAD, "lz4", 4 n, 1).
/// For a buffer of at most 2 KiB that call spends more on set-up than on LZ4 itself: LZ4_compress_fast
/// clears a 16 KiB hash table for each of the (up to) four byte planes, and Blosc allocates a
/// scratch block and reads the environment every call. bloscLeaf writes the same bytes with one
/// LZ4 state per thread, reset the cheap way (LZ4_compress_fast_extState_fastReset), and the Blosc
/// 1.x frame written here. It is compiled only for the Blosc and LZ4 it was verified against
/// (Debian 12: Blosc 1.21.3, LZ4 1.9.4; VOXNOISE_FAST_IO), checks itself against the library
/// on first use, and otherwise calls the library (bloscLeafByLibrary).
#pragma once

#include <cstddef>

namespace voxnoise::volumes {

/// The bytes that blosc_compress_ctx writes for these @a n values (the call above) into @a out, and its
/// return value: their count (always > 0 here: Blosc stores what LZ4 cannot shrink), or < 0 for
/// Blosc's errors. @a out has room for 4 n + 16 bytes; any n (the frame here takes 1..512).
int bloscLeaf(const float* values, size_t n, char* out);

/// The same call, always through blosc_compress_ctx: the fallback, and the tests' reference.
int bloscLeafByLibrary(const float* values, size_t n, char* out);

/// True when bloscLeaf frames the bytes here: built with the verified Blosc and LZ4 headers, run
/// with the same Blosc and LZ4 versions, no BLOSC_SPLITMODE in the environment, and its first-use
/// comparison with blosc_compress_ctx (a few hundred buffers of every kind) passed.
bool bloscLeafFramedHere();

}  // namespace voxnoise::volumes
