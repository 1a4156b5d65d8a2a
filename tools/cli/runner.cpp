/// @file runner.cpp  The command-line runner shared by voxnoise, voxnoise-gpu and voxnoise-render.
#include "runner.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/noise/debug.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <new>

namespace voxnoise::tools {

const char* const kExitStatusHelp =
    "Exit status: 0 success, 2 bad input or usage, 1 failure while working (I/O error, disk full, GL failure).";

std::string cleanMessage(const std::string& text, size_t maxBytes)
{
    std::string out;
    out.reserve(std::min(text.size(), maxBytes + 64));
    for (size_t i = 0; i < text.size() && out.size() <= maxBytes; ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c == 0x1b) {
            // A terminal escape (VTK's colour codes): ESC [ parameters final-byte, or ESC and one byte.
            if (i + 1 < text.size() && text[i + 1] == '[') {
                i += 2;
                while (i < text.size() && !(text[i] >= 0x40 && text[i] <= 0x7e)) ++i;
            } else {
                ++i;
            }
            continue;
        }
        if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7f) continue;
        out += char(c);
    }
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    if (out.size() > maxBytes) {
        size_t cut = maxBytes;
        while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xc0) == 0x80) --cut;  // whole UTF-8 characters
        out.resize(cut);
        out += " ... (message cut at " + std::to_string(maxBytes) + " bytes)";
    }
    return out;
}

size_t editDistance(const std::string& a, const std::string& b)
{
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string nearestCommand(const std::string& name, const std::vector<Command>& table)
{
    std::string best;
    size_t bestDistance = SIZE_MAX;
    for (const Command& c : table) {
        const size_t d = editDistance(name, c.name);
        if (d < bestDistance) {
            bestDistance = d;
            best = c.name;
        }
    }
    // "clod" -> "cloud" (1), "rendr" -> "render" (1), "sampel" -> "sample" (2); "xyz" suggests nothing.
    if (bestDistance > 2 || 2 * bestDistance >= name.size()) return "";
    return best;
}

int exitCodeOf(std::exception_ptr error, std::string& message)
{
    try {
        std::rethrow_exception(error);
    } catch (const UsageError& e) {
        message = e.what();
        return e.code;
    } catch (const io::IoError& e) {
        message = e.what();
        return kExitFailure;
    } catch (const CLI::ParseError& e) {
        message = e.what();
        return kExitBadInput;
    } catch (const std::invalid_argument& e) {  // io::InputError among them
        message = e.what();
        return kExitBadInput;
    } catch (const std::bad_alloc&) {
        message = "out of memory; try a smaller job (a larger voxel size, fewer points, --max-memory)";
        return kExitFailure;
    } catch (const std::exception& e) {
        message = std::string("error: ") + e.what();
        return kExitFailure;
    } catch (...) {
        message = "error: an unknown failure";
        return kExitFailure;
    }
}

namespace {

void printError(const std::string& who, const std::string& message)
{
    const std::string line = who + ": " + cleanMessage(message) + "\n";
    std::fwrite(line.data(), 1, line.size(), stderr);
    std::fflush(stderr);
}

const Command* findCommand(const std::string& name, const std::vector<Command>& table)
{
    for (const Command& c : table)
        if (name == c.name) return &c;
    return nullptr;
}

/// The first argument that looks like an option and that @a app (or the nested subcommand it selects)
/// does not know: CLI11 reports a missing required argument before an unknown option, but the
/// unknown option is the mistake to name.
std::string firstUnknownOption(CLI::App* app, int argc, char** argv, int from)
{
    for (int i = from; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--") break;
        if (a.size() < 2 || a[0] != '-') {
            for (CLI::App* s : app->get_subcommands([](CLI::App*) { return true; }))
                if (s->check_name(a)) app = s;
            continue;
        }
        if ((a[1] >= '0' && a[1] <= '9') || a[1] == '.') continue;  // a negative number, a value
        std::string name = a.substr(0, a.find('='));
        if (name[1] != '-') name = name.substr(0, 2);  // -abc: the flag -a
        if (!app->get_option_no_throw(name)) return name;
    }
    return "";
}

/// Every --help ends with the exit status once, nested subcommands' (farm slurm, report accuracy)
/// too.  A subcommand starts with a copy of its parent's footer (CLI11), which may hold it already.
void appendExitStatus(CLI::App* app)
{
    const std::string own = app->get_footer();
    if (own.find(kExitStatusHelp) == std::string::npos)
        app->footer(own.empty() ? std::string(kExitStatusHelp) : own + "\n" + kExitStatusHelp);
    for (CLI::App* s : app->get_subcommands([](CLI::App*) { return true; })) appendExitStatus(s);
}

}  // namespace

int runCommandLine(const Program& program, const std::vector<Command>& table, int argc, char** argv)
{
    static const bool kCleanupInstalled = (io::installInterruptCleanup(), true);
    (void)kCleanupInstalled;
    for (const std::string& w : noise::unknownDebugWords()) {
        std::cerr << program.exe << ": VOXNOISE_DEBUG: '" << w << "' is not a debugging switch (";
        for (std::string_view k : noise::kDebugWords) std::cerr << (k == noise::kDebugWords[0] ? "" : ", ") << k;
        std::cerr << "); ignored\n";
    }

    // Forwarded commands run a sibling executable with argv[0] "voxnoise": point to what the user
    // ran, in the usage lines of --help too.
    std::string helpName = program.exe;
    if (argc > 0 && argv[0]) {
        const std::string self = argv[0];
        const std::string base = self.substr(self.rfind('/') == std::string::npos ? 0 : self.rfind('/') + 1);
        if (base == "voxnoise") helpName = base;
    }

    CLI::App app{program.description, helpName};
    app.set_version_flag("--version", program.version);
    app.require_subcommand(0, 1);
    std::function<int()> run;
    for (const Command& cmd : table) {
        CLI::App* sub = app.add_subcommand(cmd.name, cmd.summary);
        auto fn = cmd.setup(*sub);
        appendExitStatus(sub);
        sub->callback([&run, fn] { run = fn; });
    }
    // After the commands: a subcommand copies its parent's footer when it is made (CLI11).
    app.footer("Run '" + helpName + " <command> --help' for the options of one command.\n" + kExitStatusHelp);

    // The command is the first argument; the top level has only --help and --version.
    const std::string first = argc > 1 ? argv[1] : "";
    if (argc < 2) {
        std::cerr << program.exe << ": no command given\n\n" << app.help() << std::flush;
        return kExitBadInput;
    }
    if (first.empty() || first[0] != '-') {
        if (!findCommand(first, table)) {
            const std::string near = nearestCommand(first, table);
            printError(program.exe, "unknown command '" + first + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
                                        " (" + helpName + " --help lists the commands)");
            return kExitBadInput;
        }
    }
    const std::string who = findCommand(first, table) ? "voxnoise " + first : program.exe;

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        const CLI::App* sub = findCommand(first, table) ? app.get_subcommand(first) : nullptr;
        const std::string see = sub ? helpName + " " + first + " --help" : helpName + " --help";
        const std::string unknown =
            sub ? firstUnknownOption(app.get_subcommand(first), argc, argv, 2) : firstUnknownOption(&app, argc, argv, 1);
        printError(who, (unknown.empty() ? std::string(e.what()) : "unknown option '" + unknown + "'") + "; see " + see);
        return kExitBadInput;
    }
    if (!run) {
        std::cerr << program.exe << ": no command given\n\n" << app.help() << std::flush;
        return kExitBadInput;
    }

    int code = kExitOk;
    try {
        code = run();
    } catch (...) {
        std::string message;
        code = exitCodeOf(std::current_exception(), message);
        printError(who, message);
    }
    // A full disk or a closed file behind standard output is a failure while working, not success.
    std::cout.flush();
    if (std::fflush(stdout) != 0 || std::ferror(stdout) || !std::cout) {
        const int err = errno;
        if (code == kExitOk) {
            printError(who, "cannot write standard output: " + io::errnoText(err));
            code = kExitFailure;
        }
    }
    return code;
}

}  // namespace voxnoise::tools
