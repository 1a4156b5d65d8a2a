/// @file command.h  What the voxnoise and voxnoise-gpu commands share: the runner's types, forwarding
/// to a sibling executable, and option helpers.
#pragma once

#include "runner.h"

#include <string>
#include <vector>

namespace voxnoise::tools {

/// A subcommand that runs @a sub of the sibling executable @a exe (same folder) with the remaining
/// arguments (--help included); @a missing says what to do when that executable is not there.
CommandSetup forwardCommand(const char* exe, const char* sub, const char* missing);

/// Parse "a,b,c" into numbers, checking each one is finite; @a what names the option in errors.
std::vector<double> parseNumberList(const std::string& text, const std::string& what);

}  // namespace voxnoise::tools
