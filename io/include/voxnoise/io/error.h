/// @file error.h  The two kinds of error every reader and writer of the project throws.
///
/// The exit-code convention of every executable follows them: an InputError (bad usage, a missing,
/// unreadable or damaged input file, an out-of-range request) exits 2; an IoError (a failure while
/// working: a write that fails, a full disk, a folder that cannot be written) exits 1.  Both carry a
/// message that names the file and says what is wrong; the command line prints it as it is.
#pragma once

#include <stdexcept>
#include <string>

namespace voxnoise::io {

/// The input was wrong: a file that is missing, unreadable or damaged, or a request it cannot serve.
struct InputError : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

/// Working failed: writing, renaming or syncing a file, or a resource the program needs.
struct IoError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// "'PATH': WHAT" with errno's text for @a err (0: none).
std::string fileMessage(const std::string& path, const std::string& what, int err = 0);

/// strerror(@a err) with an added hint for the causes users meet (full disk, file size limit,
/// read-only or missing folder, permission).
std::string errnoText(int err);

}  // namespace voxnoise::io
