/// @file json_lines.cpp  A small JSON scanner that only records where values are (nlohmann's parser keeps no positions).
#include "json_lines.h"

#include <cctype>

namespace voxnoise::volumes::detail {

namespace {

class Scanner {
public:
    Scanner(const std::string& t, std::map<std::string, int>& out) : mText(t), mOut(out) {}
    std::string wanted, found;  ///< pointerOfLiteral: the literal looked for, and where it was

    bool value(const std::string& ptr, int line)
    {
        skip();
        if (mPos >= mText.size()) return false;
        mOut.emplace(ptr, line > 0 ? line : mLine);
        const char c = mText[mPos];
        if (c == '{' || c == '[') {
            // Each level is a stack frame and a longer pointer string: 100 kB of '[' took 2.6 GB and
            // 140 s, then overflowed the stack (found by tests/fuzz/fuzz_json_lines.cpp). Scenes
            // nest a few levels; deeper text stops the scan here (nlohmann's parser, which is not
            // recursive, then says what is wrong with it).
            if (mDepth >= kMaxDepth) return false;
            ++mDepth;
            const bool ok = c == '{' ? object(ptr) : array(ptr);
            --mDepth;
            return ok;
        }
        if (c == '"') return string(nullptr);
        const size_t start = mPos;
        while (mPos < mText.size() && !std::isspace(static_cast<unsigned char>(mText[mPos])) && mText[mPos] != ',' &&
               mText[mPos] != '}' && mText[mPos] != ']' && mText[mPos] != '/')
            ++mPos;
        // Nothing read (a stray '/' that starts no comment): fail, or array() would ask again forever
        // ("[/]" hung `voxnoise cloud`; found by tests/fuzz/fuzz_json_lines.cpp).
        if (mPos == start) return false;
        if (!wanted.empty() && found.empty() && mText.compare(start, mPos - start, wanted) == 0 && mPos - start == wanted.size())
            found = ptr.empty() ? "/" : ptr;
        return true;
    }

private:
    static std::string escape(const std::string& key)
    {
        std::string r;
        for (char c : key) {
            if (c == '~') r += "~0";
            else if (c == '/') r += "~1";
            else r += c;
        }
        return r;
    }

    void skip()
    {
        while (mPos < mText.size()) {
            const char c = mText[mPos];
            if (c == '\n') {
                ++mLine;
                ++mPos;
            } else if (std::isspace(static_cast<unsigned char>(c))) {
                ++mPos;
            } else if (c == '/' && mPos + 1 < mText.size() && mText[mPos + 1] == '/') {
                while (mPos < mText.size() && mText[mPos] != '\n') ++mPos;
            } else if (c == '/' && mPos + 1 < mText.size() && mText[mPos + 1] == '*') {
                mPos += 2;
                while (mPos + 1 < mText.size() && !(mText[mPos] == '*' && mText[mPos + 1] == '/')) {
                    if (mText[mPos] == '\n') ++mLine;
                    ++mPos;
                }
                mPos += 2;
            } else {
                return;
            }
        }
    }

    bool string(std::string* out)
    {
        ++mPos;  // opening quote
        while (mPos < mText.size() && mText[mPos] != '"') {
            if (mText[mPos] == '\\' && mPos + 1 < mText.size()) {
                if (out) *out += mText[mPos + 1];
                mPos += 2;
                continue;
            }
            if (mText[mPos] == '\n') ++mLine;
            if (out) *out += mText[mPos];
            ++mPos;
        }
        if (mPos >= mText.size()) return false;
        ++mPos;
        return true;
    }

    bool object(const std::string& ptr)
    {
        ++mPos;
        for (;;) {
            skip();
            if (mPos >= mText.size()) return false;
            if (mText[mPos] == '}') {
                ++mPos;
                return true;
            }
            if (mText[mPos] == ',') {
                ++mPos;
                continue;
            }
            if (mText[mPos] != '"') return false;
            const int keyLine = mLine;
            std::string key;
            if (!string(&key)) return false;
            skip();
            if (mPos >= mText.size() || mText[mPos] != ':') return false;
            ++mPos;
            if (!value(ptr + "/" + escape(key), keyLine)) return false;
        }
    }

    bool array(const std::string& ptr)
    {
        ++mPos;
        size_t index = 0;
        for (;;) {
            skip();
            if (mPos >= mText.size()) return false;
            if (mText[mPos] == ']') {
                ++mPos;
                return true;
            }
            if (mText[mPos] == ',') {
                ++mPos;
                continue;
            }
            if (!value(ptr + "/" + std::to_string(index++), 0)) return false;
        }
    }

    const std::string& mText;
    std::map<std::string, int>& mOut;
    size_t mPos = 0;
    int mLine = 1;
    int mDepth = 0;
    static constexpr int kMaxDepth = 64;
};

}  // namespace

std::map<std::string, int> jsonLines(const std::string& text)
{
    std::map<std::string, int> out;
    Scanner(text, out).value("", 0);
    return out;
}

std::string pointerOfLiteral(const std::string& text, const std::string& token)
{
    std::map<std::string, int> lines;
    Scanner sc(text, lines);
    sc.wanted = token;
    sc.value("", 0);
    return sc.found;
}

int lineOfOffset(const std::string& text, size_t offset)
{
    int line = 1;
    for (size_t i = 0; i < offset && i < text.size(); ++i)
        if (text[i] == '\n') ++line;
    return line;
}

}  // namespace voxnoise::volumes::detail
