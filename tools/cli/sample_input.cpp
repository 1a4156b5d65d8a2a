/// @file sample_input.cpp  `voxnoise sample`'s input parser (sample_input.h).
#include "sample_input.h"

#include <voxnoise/io/error.h>

#include <cerrno>
#include <cstdlib>

namespace voxnoise::tools {

namespace {

std::string lineText(size_t lineNo) { return "line " + std::to_string(lineNo); }

/// A token for a message: at most 40 bytes, printable ASCII only (the rest as \xHH).
std::string quoted(const std::string& token)
{
    std::string out = "'";
    for (size_t i = 0; i < token.size() && i < 40; ++i) {
        const unsigned char c = static_cast<unsigned char>(token[i]);
        if (c >= 0x20 && c < 0x7f) {
            out += char(c);
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", c);
            out += hex;
        }
    }
    if (token.size() > 40) out += "...";
    return out + "'";
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r'; }

}  // namespace

void SampleParser::feed(const char* data, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        const char c = data[i];
        if (c == '\n') {
            endLine();
            continue;
        }
        const unsigned char u = static_cast<unsigned char>(c);
        if ((u < 0x20 && c != '\t' && c != '\r') || u == 0x7f) {
            char what[64];
            if (u == 0) std::snprintf(what, sizeof what, "a NUL byte");
            else std::snprintf(what, sizeof what, "the control byte 0x%02x", u);
            throw io::InputError(lineText(mLineNo + 1) + ", column " + std::to_string(mLine.size() + 1) + ": " + what +
                                 "; the input must be text, one point of 1 to 4 numbers per line");
        }
        if (mLine.size() >= kMaxLineBytes) {
            mTooLong = true;
            continue;
        }
        mLine += c;
    }
}

void SampleParser::finish()
{
    if (!mLine.empty() || mTooLong) endLine();
}

void SampleParser::endLine()
{
    ++mLineNo;
    if (mTooLong)
        throw io::InputError(lineText(mLineNo) + ": longer than " + std::to_string(kMaxLineBytes) +
                             " bytes; a point is 1 to 4 numbers on one line");
    const std::string line = std::move(mLine);
    mLine.clear();
    size_t b = 0;
    while (b < line.size() && isSpace(line[b])) ++b;
    if (b == line.size() || line[b] == '#') return;

    double v[4];
    int count = 0;
    size_t i = b;
    while (i < line.size()) {
        while (i < line.size() && isSpace(line[i])) ++i;
        if (i == line.size()) break;
        size_t e = i;
        while (e < line.size() && !isSpace(line[e])) ++e;
        const std::string tok = line.substr(i, e - i);
        i = e;
        char* end = nullptr;
        const double x = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0')
            throw io::InputError(lineText(mLineNo) + ": " + quoted(tok) + " is not a number");
        if (count == 4)
            throw io::InputError(lineText(mLineNo) + ": more than 4 numbers; a point has 1 to 4 coordinates");
        v[count++] = x;
    }
    if (mDims == 0) {
        mDims = count;
        mFirstLine = mLineNo;
    } else if (count != mDims) {
        throw io::InputError(lineText(mLineNo) + ": " + std::to_string(count) + " numbers, but " + lineText(mFirstLine) +
                             " had " + std::to_string(mDims) + "; every point must have the same dimension");
    }
    mPoints.insert(mPoints.end(), v, v + count);
}

void readSampleInput(std::FILE* in, const std::string& what, SampleParser& parser)
{
    char buf[1 << 16];
    for (;;) {
        const size_t n = std::fread(buf, 1, sizeof buf, in);
        if (n > 0) parser.feed(buf, n);
        if (n < sizeof buf) {
            if (std::ferror(in)) throw io::IoError("cannot read " + what + ": " + io::errnoText(errno));
            if (std::feof(in)) break;
        }
    }
    parser.finish();
}

}  // namespace voxnoise::tools
