/// @file main.cpp  The voxnoise command line: dispatch to the registered subcommands.
#include "command.h"

#include <voxnoise/version.h>

#include <cstdio>
#include <iostream>

int main(int argc, char** argv)
{
    using namespace voxnoise::tools;
    CLI::App app{"voxnoise " VOXNOISE_VERSION_STRING
                 " - fractal 3D/4D noise (Perlin 1985/2002, Olano's modified noise) into sparse OpenVDB volumes"};
    app.set_version_flag("--version", "voxnoise " VOXNOISE_VERSION_STRING);
    app.require_subcommand(1);
    app.footer("Run 'voxnoise <command> --help' for the options of one command.");
    std::function<int()> run;
    std::string selected;
    for (const Command& cmd : commands()) {
        CLI::App* sub = app.add_subcommand(cmd.name, cmd.summary);
        auto fn = cmd.setup(*sub);
        sub->callback([&run, &selected, fn, name = cmd.name] {
            run = fn;
            selected = name;
        });
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : kExitBadInput;
    }
    try {
        return run ? run() : kExitBadInput;
    } catch (const UsageError& e) {
        std::cerr << "voxnoise " << selected << ": " << e.what() << "\n";
        return e.code;
    } catch (const std::invalid_argument& e) {
        std::cerr << "voxnoise " << selected << ": " << e.what() << "\n";
        return kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "voxnoise " << selected << ": error: " << e.what() << "\n";
        return kExitFailure;
    }
}
