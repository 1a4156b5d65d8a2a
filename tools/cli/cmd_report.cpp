/// @file cmd_report.cpp  `voxnoise report accuracy|stability|figure`: the error/run-time report, the stability suite, the seed's comparison figure.
///
/// The logic lives in tools/report (accuracy.h, stability.h); this file parses the options,
/// writes the files and runs voxnoise-render for the plot (VTK must stay out of this process:
/// it links libGL and voxnoise links libOSMesa).
#include "command.h"

#include "report/accuracy.h"
#include "report/figure.h"
#include "report/report_io.h"
#include "report/stability.h"

#include <voxnoise/io/folder.h>
#include <voxnoise/volumes/scene.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <unistd.h>

namespace voxnoise::tools {

namespace {

/// The command line of this process, as the user typed it (from /proc/self/cmdline), program name shortened.
std::string commandLine()
{
    std::ifstream f("/proc/self/cmdline", std::ios::binary);
    std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::string out;
    size_t start = 0;
    bool first = true;
    while (start < all.size()) {
        size_t end = all.find('\0', start);
        if (end == std::string::npos) end = all.size();
        std::string arg = all.substr(start, end - start);
        if (first) {
            arg = "voxnoise";
            first = false;
        }
        if (!out.empty()) out += ' ';
        out += arg;
        start = end + 1;
    }
    return out;
}

std::string header(const std::string& title)
{
    std::ostringstream h;
    h << "# " << title << "\n\n"
      << "Command: `" << commandLine() << "`\n\n"
      << "Machine: " << report::machineDescription() << "\n\n"
      << "Run: " << report::utcNow() << "\n";
    return h.str();
}

volumes::Scene loadScene(const std::string& path)
{
    try {
        return volumes::loadSceneFile(path);
    } catch (const volumes::SceneError& e) {
        throw UsageError(e.what());
    }
}

/// The report's folder, made if needed; taken back (when still empty) if the report fails.
std::unique_ptr<io::MadeFolders> outputFolder(const std::string& dir)
{
    try {
        return std::make_unique<io::MadeFolders>(dir);
    } catch (const std::exception& e) {
        throw UsageError(e.what(), kExitFailure);
    }
}

int runAccuracy(const std::string& scenePath, const std::string& dir, bool quick, bool noGpu, bool noPlot)
{
    report::AccuracyOptions opt;
    opt.scene = loadScene(scenePath);
    opt.quick = quick;
    opt.gpu = !noGpu;
    const auto made = outputFolder(dir);
    report::AccuracyReport rep = report::runAccuracy(opt);
    std::string plotLine;
    const std::string render = report::selfDir() + "voxnoise-render";
    bool plotted = false;
    if (noPlot) {
        rep.notes.push_back("accuracy.png not drawn (--no-plot)");
    } else if (access(render.c_str(), X_OK) != 0) {
        rep.notes.push_back("accuracy.png not drawn: '" + render +
                            "' is missing (this build has no VTK renderer: -DVOXNOISE_BUILD_RENDER=ON, package libvtk9-dev)");
    }
    // Write the CSV first: the plot reads it.
    report::writeAccuracyFiles(rep, dir, header("Accuracy against run time"));
    if (!noPlot && access(render.c_str(), X_OK) == 0) {
        const report::ProcessResult r =
            report::runProcess({render, "plot", dir + "/accuracy.csv", "-o", dir + "/accuracy.png"}, "");
        plotted = r.code == 0;
        if (!plotted)
            rep.notes.push_back("accuracy.png not drawn: voxnoise-render plot exited " + std::to_string(r.code) + ": " +
                                r.err.substr(0, r.err.find('\n')));
    }
    std::string head = header("Accuracy against run time");
    if (plotted) head += "\n![error against run time](accuracy.png)\n";
    report::writeAccuracyFiles(rep, dir, head);
    std::cout << "accuracy: " << rep.rows.size() << " paths -> " << dir << "/accuracy.csv, accuracy.md"
              << (plotted ? ", accuracy.png" : "") << "\n";
    for (const auto& r : rep.rows)
        std::cout << "  " << r.path << ": max " << report::num(r.maxAbs) << ", rms " << report::num(r.rms) << ", "
                  << report::num(r.nsPerPoint) << " ns/voxel" << (r.pareto ? "  [pareto]" : "") << "\n";
    for (const auto& s : rep.notes) std::cout << "  note: " << s << "\n";
    made->keep();
    return kExitOk;
}

int runStability(const std::string& dir, bool noGpu)
{
    const auto made = outputFolder(dir);
    report::StabilityContext ctx;
    ctx.voxnoiseExe = report::selfDir() + "voxnoise";
    ctx.scratchDir = dir;
    ctx.gpu = !noGpu;
    std::vector<std::pair<std::string, report::StabilityRow>> rows;
    int failed = 0;
    for (const auto& c : report::stabilityCases()) {
        for (auto& r : report::runStabilityCase(c, ctx)) {
            if (!r.pass) {
                ++failed;
                std::cout << "FAIL " << r.id << ": " << r.value << "\n";
            }
            rows.emplace_back(c.group, std::move(r));
        }
    }
    std::string head = header("Numerical stability on stiff and extreme cases");
    if (!noGpu && !report::stabilityHasGpu()) head += "\nThe GPU rows are left out: this build has no gpu/.\n";
    if (noGpu) head += "\nThe GPU rows are left out (--no-gpu).\n";
    report::writeStabilityFiles(rows, dir, head);
    for (const char* f : {"bad_voxelSize-zero.json", "bad_voxelSize-nan.json", "bad_gain-inf.json", "good.json"})
        std::remove((dir + "/" + f).c_str());
    made->keep();
    std::cout << "stability: " << rows.size() << " rows, " << failed << " failed -> " << dir << "/stability.csv, stability.md\n";
    return failed == 0 ? kExitOk : kExitFailure;
}

int runFigureReport(const std::string& dir)
{
    const auto made = outputFolder(dir);
    const report::FigureReport rep = report::runFigure();
    report::writeFigureFiles(rep, dir, header("Perlin 1985, improved and modified noise side by side"));
    made->keep();
    std::cout << "figure: " << rep.slices.size() << " slices -> " << dir << "/figure.png, figure.md\n" << rep.verdict << "\n";
    return kExitOk;
}

}  // namespace

CommandSetup reportCommand()
{
    return [](CLI::App& app) -> std::function<int()> {
        struct Opts {
            std::string scene, dir = "report";
            bool quick = false, noGpu = false, noPlot = false;
        };
        auto o = std::make_shared<Opts>();
        app.require_subcommand(1);
        auto* acc = app.add_subcommand("accuracy", "Max and RMS error of every evaluation path against double direct, and ns per voxel");
        acc->add_option("scene", o->scene, "Scene JSON (default: the default cloud scene)");
        acc->add_option("-o,--output", o->dir, "Folder for accuracy.csv, accuracy.md and accuracy.png")->capture_default_str();
        acc->add_flag("--quick", o->quick, "2048 voxels and 3 repetitions (tests)");
        acc->add_flag("--no-gpu", o->noGpu, "Leave out the GPU (OSMesa) rows");
        acc->add_flag("--no-plot", o->noPlot, "Do not draw accuracy.png");
        acc->footer("The plot is drawn by voxnoise-render plot (VTK), found next to this program.");
        auto* stab = app.add_subcommand("stability", "Stiff and extreme cases, each with its property, value and pass/fail");
        stab->add_option("-o,--output", o->dir, "Folder for stability.csv and stability.md")->capture_default_str();
        stab->add_flag("--no-gpu", o->noGpu, "Leave out the GPU (OSMesa) rows");
        stab->footer("Exits 1 when a row fails.");
        auto* fig = app.add_subcommand("figure", "Slices of Perlin 1985, improved and modified noise (perm289, bbs61) at a generic and an integer z, with histograms, gradients on the lattice plane and direct against factored");
        fig->add_option("-o,--output", o->dir, "Folder for figure.png and figure.md")->capture_default_str();
        return [o, acc, fig]() -> int {
            if (fig->parsed()) return runFigureReport(o->dir);
            if (acc->parsed()) return runAccuracy(o->scene, o->dir, o->quick, o->noGpu, o->noPlot);
            return runStability(o->dir, o->noGpu);
        };
    };
}

}  // namespace voxnoise::tools
