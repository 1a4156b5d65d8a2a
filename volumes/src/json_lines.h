/// @file json_lines.h  Where each value of a JSON text starts: JSON pointer -> line, for error messages.
#pragma once

#include <map>
#include <string>

namespace voxnoise::volumes::detail {

/// Scan @a text (JSON with // and /* */ comments) and map each JSON pointer ("/a/b/0") to the line
/// (1-based) of its key, or of the value for array elements and the root.  Best effort: a text
/// that is not valid JSON gives the entries scanned before the error.
std::map<std::string, int> jsonLines(const std::string& text);

/// The JSON pointer of the first number, true, false or null literal spelled @a token ("" if none).
std::string pointerOfLiteral(const std::string& text, const std::string& token);

/// The line of the first '[' or '{' (outside strings and comments) nested deeper than @a maxDepth;
/// 0 when none is.  Parsing, printing and destroying a JSON value recurse once per level.
int lineTooDeep(const std::string& text, int maxDepth);

/// The 1-based line of byte @a offset in @a text.
int lineOfOffset(const std::string& text, size_t offset);

}  // namespace voxnoise::volumes::detail
