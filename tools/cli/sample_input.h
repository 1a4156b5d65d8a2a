/// @file sample_input.h  The parser of `voxnoise sample`'s input: one point per line, 1-4 numbers.
///
/// It is fed bytes as they come (standard input in chunks, or a fuzz target's buffer) and holds at
/// most one line, so no input can make it hold more than kMaxLineBytes besides the points.  Any bad
/// line throws io::InputError "line N: ..." naming the line and the problem; a NUL or other control
/// byte, an overlong line, a token that is not a number, a count that differs from the first line's.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

namespace voxnoise::tools {

class SampleParser {
public:
    /// A point is at most 4 numbers; no honest line comes near this (4 x %.17g is under 100 bytes).
    static constexpr size_t kMaxLineBytes = 4096;

    /// Parse the next @a n bytes (any split: a line may span calls).
    void feed(const char* data, size_t n);
    /// The input ended: parse a last line without its newline.
    void finish();

    /// Coordinates of every point, dims() per point, in input order.
    const std::vector<double>& points() const { return mPoints; }
    int dims() const { return mDims; }             ///< 0 until the first point
    size_t firstPointLine() const { return mFirstLine; }  ///< the line that set dims()

private:
    void endLine();

    std::vector<double> mPoints;
    std::string mLine;
    size_t mLineNo = 0;  ///< lines completed so far
    bool mTooLong = false;
    int mDims = 0;
    size_t mFirstLine = 0;
};

/// Read all of @a in through a SampleParser.  A read error throws io::IoError naming @a what.
void readSampleInput(std::FILE* in, const std::string& what, SampleParser& parser);

}  // namespace voxnoise::tools
