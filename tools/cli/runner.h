/// @file runner.h  The one command-line runner of voxnoise, voxnoise-gpu and voxnoise-render: one
/// command table type, one CLI11 setup, one error type and the one place that turns an exception
/// into a message and an exit status.
///
/// Exit status (every executable, every command): 0 success; 2 bad input or usage (unknown command,
/// bad option, missing, unreadable or damaged input file, out-of-range index, invalid scene); 1 a
/// failure while working (I/O error, disk full, GL failure).  io::InputError and std::invalid_argument
/// are the first kind, io::IoError and any other exception the second; UsageError carries its own.
#pragma once

#include <CLI/CLI.hpp>

#include <exception>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxnoise::tools {

/// Exit codes shared by every command.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2 };

/// The sentence every --help ends with (and README.md's "The command line").
extern const char* const kExitStatusHelp;

/// A user-facing error with its exit code: the message is printed as "voxnoise <command>: <message>".
/// Prefer io::InputError (2) and io::IoError (1); this one is for the code a command picks itself.
struct UsageError : std::runtime_error {
    int code;
    explicit UsageError(const std::string& what, int exitCode = kExitBadInput) : std::runtime_error(what), code(exitCode) {}
};

/// A command adds its options to @a sub and returns the function that runs it.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub)>;

/// One row of an executable's command table.
struct Command {
    const char* name;
    const char* summary;
    CommandSetup setup;
};

/// What the runner needs to know about the executable.
struct Program {
    std::string exe;          ///< its file name, for "(voxnoise --help lists the commands)"
    std::string description;  ///< the first line of --help
    std::string version;      ///< what --version prints
};

/// Parse @a argv against @a table, run the chosen command and return the exit status.  Prints
/// every error as "voxnoise <command>: <message>" on standard error (no colour codes, at most
/// kMaxMessageBytes); installs io::installInterruptCleanup() first.
int runCommandLine(const Program& program, const std::vector<Command>& table, int argc, char** argv);

/// The one mapping from an exception to an exit status and the message to print.
int exitCodeOf(std::exception_ptr error, std::string& message);

/// A message made safe for a terminal and a log: control bytes (terminal colour codes included)
/// dropped, at most @a maxBytes.
constexpr size_t kMaxMessageBytes = 2048;
std::string cleanMessage(const std::string& text, size_t maxBytes = kMaxMessageBytes);

/// Levenshtein distance (insertions, deletions, substitutions, each 1).
size_t editDistance(const std::string& a, const std::string& b);

/// The command of @a table nearest to @a name, or "" when none is close (at most 2 edits, and
/// less than half the name).
std::string nearestCommand(const std::string& name, const std::vector<Command>& table);

}  // namespace voxnoise::tools
