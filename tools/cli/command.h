/// @file command.h  The registry of voxnoise subcommands: one entry per command, which also makes the help.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace voxnoise::tools {

/// Exit codes shared by every command.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2 };

/// A user-facing error: the message is printed as "voxnoise <command>: <message>".
struct UsageError : std::runtime_error {
    int code;
    explicit UsageError(const std::string& what, int exitCode = kExitBadInput) : std::runtime_error(what), code(exitCode) {}
};

/// A command adds its options to @a sub and returns the function that runs it.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub)>;

/// A subcommand that runs @a sub of the sibling executable @a exe (same folder) with the remaining
/// arguments (--help included); @a missing says what to do when that executable is not there.
CommandSetup forwardCommand(const char* exe, const char* sub, const char* missing);

struct Command {
    const char* name;
    const char* summary;
    CommandSetup setup;
};

/// Every command compiled into this build (see commands.cpp).
const std::vector<Command>& commands();

/// Parse "a,b,c" into numbers, checking each one is finite; @a what names the option in errors.
std::vector<double> parseNumberList(const std::string& text, const std::string& what);

}  // namespace voxnoise::tools
