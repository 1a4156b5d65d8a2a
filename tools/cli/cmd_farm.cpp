/// @file cmd_farm.cpp  `voxnoise farm slurm|status`: the frames and tiles of a scene as a Slurm job array.
///
/// One array task per (frame, tile) that is not complete yet, each running
///     voxnoise cloud SCENE -o DIR --frames F-F [--tile I/N]
/// and, when tiled, a merge job (`voxnoise merge DIR --frames A-B`) that depends on the array
/// with --dependency=afterok.  Every output is written atomically and carries its scene, so
/// submitting again only submits what is missing: a failed or cancelled task is simply resubmitted.
#include "command.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/tiles.h>

#include <nlohmann/json.hpp>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <unistd.h>

namespace voxnoise::tools {

std::pair<int, int> parseFrameRange(const std::string& text, const std::string& option);

namespace {

namespace fs = std::filesystem;

std::string selfExe()
{
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
    if (n <= 0) return "voxnoise";
    buf[n] = '\0';
    return buf;
}

std::string shellQuote(const std::string& s)
{
    std::string r = "'";
    for (char c : s) r += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return r + "'";
}

/// Run a command, capture stdout (and stderr, with @a withErrors); returns the exit status.
int capture(const std::string& cmdIn, std::string& out, bool withErrors = false)
{
    const std::string cmd = withErrors ? cmdIn + " 2>&1" : cmdIn;
    out.clear();
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return -1;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    const int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// "sbatch failed: WHAT IT SAID", or a hint where it said nothing (no Slurm controller configured).
std::string sbatchFailure(const std::string& what, std::string said)
{
    while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
    if (said.empty()) said = "it printed nothing; is Slurm configured here (slurm.conf, a running slurmctld)?";
    return what + " failed: " + said + " (the scripts are written: --dry-run prints them)";
}

volumes::Scene loadScene(const std::string& path)
{
    try {
        return volumes::loadSceneFile(path);
    } catch (const volumes::SceneError& e) {
        throw UsageError(e.what());
    }
}

struct Task {
    int frame, tile;
};

struct FarmOptions {
    std::string scene, output, frames, partition, mem;
    int tiles = 1, cpus = 1, maxRunning = 0;
    bool dryRun = false;
};

int runSlurm(const FarmOptions& o)
{
    if (o.tiles < 1 || o.tiles > 4096) throw UsageError("--tiles must be 1 to 4096, got " + std::to_string(o.tiles));
    if (o.cpus < 1 || o.cpus > 1024) throw UsageError("--cpus-per-task must be 1 to 1024, got " + std::to_string(o.cpus));
    const std::string sceneAbs = fs::absolute(o.scene).string();
    const volumes::Scene scene = loadScene(sceneAbs);
    int first = scene.frameStart, last = scene.frameEnd;
    if (!o.frames.empty()) std::tie(first, last) = parseFrameRange(o.frames, "--frames");
    std::error_code ec;
    fs::create_directories(fs::path(o.output) / "farm" / "logs", ec);
    if (ec) throw UsageError("cannot create the output folder '" + o.output + "': " + ec.message(), kExitFailure);
    const std::string dir = fs::absolute(o.output).string();
    const std::string farmDir = dir + "/farm";

    // What is still to do: frames not merged (or not written, untiled), tiles not complete.
    std::vector<Task> tasks;
    std::vector<int> toMerge;
    for (int f = first; f <= last; ++f) {
        const std::string framePath = dir + "/" + volumes::framePath(scene.path, f);
        if (volumes::frameComplete(framePath, scene, f)) continue;
        bool anyTile = false;
        for (int t = 1; t <= o.tiles; ++t) {
            const volumes::Tile tile{t, o.tiles};
            if (o.tiles > 1 && volumes::tileComplete(volumes::tilePath(framePath, tile), scene, f, tile)) continue;
            tasks.push_back({f, t});
            anyTile = true;
        }
        if (o.tiles > 1) toMerge.push_back(f);
        (void)anyTile;
    }
    if (tasks.empty() && toMerge.empty()) {
        std::cout << "farm: frames " << first << "-" << last << " of " << o.scene << " are all complete in " << dir
                  << "; nothing to submit\n";
        return kExitOk;
    }
    {
        std::string list;
        for (const Task& t : tasks) list += std::to_string(t.frame) + " " + std::to_string(t.tile) + "\n";
        io::AtomicFile f(farmDir + "/tasks.txt");
        f.write(list);
        f.commit(/*allowEmpty=*/true);  // only merges are left to do
    }
    const std::string exe = selfExe();
    std::string header = "#!/bin/bash\n";
    if (!o.partition.empty()) header += "#SBATCH --partition=" + o.partition + "\n";
    if (!o.mem.empty()) header += "#SBATCH --mem=" + o.mem + "\n";
    std::ostringstream array;
    array << header << "#SBATCH --job-name=voxnoise-cloud\n"
          << "#SBATCH --cpus-per-task=" << o.cpus << "\n"
          << "#SBATCH --output=" << farmDir << "/logs/task_%A_%a.log\n"
          << "# One line of tasks.txt per array index: frame and tile.\n"
          << "set -euo pipefail\n"
          << "read -r frame tile < <(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " << shellQuote(farmDir + "/tasks.txt") << ")\n"
          << "exec " << shellQuote(exe) << " cloud " << shellQuote(sceneAbs) << " -o " << shellQuote(dir)
          << " --frames \"$frame-$frame\"" << (o.tiles > 1 ? " --tile \"$tile/" + std::to_string(o.tiles) + "\"" : "")
          << " --threads " << o.cpus << "\n";
    std::ostringstream merge;
    // A cancelled or failed array task makes afterok unsatisfiable: let Slurm drop the merge then,
    // so that the next submission's merge is the only one.
    merge << header << "#SBATCH --job-name=voxnoise-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --kill-on-invalid-dep=yes\n"
          << "#SBATCH --output=" << farmDir << "/logs/merge_%j.log\n"
          << "exec " << shellQuote(exe) << " merge " << shellQuote(dir) << " --frames " << first << "-" << last << "\n";
    io::writeFileAtomically(farmDir + "/array.sbatch", array.str());
    io::writeFileAtomically(farmDir + "/merge.sbatch", merge.str());
    if (o.maxRunning < 0) throw UsageError("--max-running must be >= 0 (0 = as many as Slurm allows)");
    const std::string arraySpec =
        "0-" + std::to_string(tasks.size() - 1) + (o.maxRunning > 0 ? "%" + std::to_string(o.maxRunning) : "");
    const std::string arrayCmd = "sbatch --parsable --array=" + arraySpec + " " + shellQuote(farmDir + "/array.sbatch");
    std::cout << "farm: " << tasks.size() << " array tasks (" << (last - first + 1) << " frames x " << o.tiles
              << " tiles, complete ones left out)" << (toMerge.empty() ? "" : " and a merge job") << "\n";
    if (o.dryRun) {
        std::cout << "--- " << farmDir << "/array.sbatch\n" << array.str();
        if (!toMerge.empty()) std::cout << "--- " << farmDir << "/merge.sbatch\n" << merge.str();
        std::cout << "--- would run:\n" << (tasks.empty() ? "" : arrayCmd + "\n");
        if (!toMerge.empty())
            std::cout << "sbatch --parsable" << (tasks.empty() ? "" : " --dependency=afterok:<array job>") << " "
                      << shellQuote(farmDir + "/merge.sbatch") << "\n";
        return kExitOk;
    }
    if (std::system("command -v sbatch >/dev/null 2>&1") != 0)
        throw UsageError("sbatch is not on PATH: install Slurm (slurm-wlm) or use --dry-run to see the scripts", kExitFailure);
    nlohmann::json state;
    state["scene"] = sceneAbs;
    state["frames"] = {first, last};
    state["tiles"] = o.tiles;
    state["tasks"] = nlohmann::json::array();
    for (const Task& t : tasks) state["tasks"].push_back({t.frame, t.tile});
    std::string out;
    std::string arrayJob;
    if (!tasks.empty()) {
        if (capture(arrayCmd, out, true) != 0) throw UsageError(sbatchFailure("sbatch", out), kExitFailure);
        arrayJob = out.substr(0, out.find_first_of(";\n"));
        state["array_job"] = arrayJob;
        std::cout << "submitted array job " << arrayJob << "\n";
    }
    if (!toMerge.empty()) {
        const std::string cmd = "sbatch --parsable" + (arrayJob.empty() ? "" : " --dependency=afterok:" + arrayJob) + " " +
                                shellQuote(farmDir + "/merge.sbatch");
        if (capture(cmd, out, true) != 0) throw UsageError(sbatchFailure("sbatch (merge)", out), kExitFailure);
        const std::string mergeJob = out.substr(0, out.find_first_of(";\n"));
        state["merge_job"] = mergeJob;
        std::cout << "submitted merge job " << mergeJob << (arrayJob.empty() ? "" : " (after " + arrayJob + " succeeds)") << "\n";
    }
    io::writeFileAtomically(farmDir + "/farm.json", state.dump(2) + "\n");
    std::cout << "logs: " << farmDir << "/logs/; progress: voxnoise farm status " << o.output << "\n";
    return kExitOk;
}

int runStatus(const std::string& dirIn)
{
    const std::string dir = fs::absolute(dirIn).string();
    std::ifstream in(dir + "/farm/farm.json");
    if (!in) throw UsageError("no farm here: '" + dir + "/farm/farm.json' is missing (submit with voxnoise farm slurm first)");
    nlohmann::json state;
    try {
        in >> state;
    } catch (const std::exception& e) {
        throw UsageError("'" + dir + "/farm/farm.json' is not valid JSON: " + e.what(), kExitFailure);
    }
    const volumes::Scene scene = loadScene(state["scene"].get<std::string>());
    const int first = state["frames"][0], last = state["frames"][1], tiles = state["tiles"];
    // Queue states of this submission's array tasks, by array index.
    std::map<int, std::string> queued;
    std::string out;
    const std::string job = state.value("array_job", "");
    bool haveQueue = std::system("command -v squeue >/dev/null 2>&1") == 0;
    if (!job.empty() && haveQueue && capture("squeue -h -r -j " + job + " -o '%i %T' 2>/dev/null", out) == 0) {
        std::istringstream ss(out);
        std::string id, st;
        while (ss >> id >> st) {
            const size_t u = id.find('_');
            if (u != std::string::npos) queued[std::stoi(id.substr(u + 1))] = st;
        }
    }
    std::map<std::pair<int, int>, int> indexOf;
    int idx = 0;
    for (const auto& t : state["tasks"]) indexOf[{t[0].get<int>(), t[1].get<int>()}] = idx++;
    int done = 0, running = 0, pending = 0, failed = 0, merged = 0;
    std::vector<std::string> failures;
    for (int f = first; f <= last; ++f) {
        const std::string framePath = dir + "/" + volumes::framePath(scene.path, f);
        const bool frameDone = volumes::frameComplete(framePath, scene, f);
        merged += frameDone;
        for (int t = 1; t <= tiles; ++t) {
            const volumes::Tile tile{t, tiles};
            const bool complete = frameDone || (tiles > 1 && volumes::tileComplete(volumes::tilePath(framePath, tile), scene, f, tile));
            if (complete) {
                ++done;
                continue;
            }
            auto it = indexOf.find({f, t});
            const int i = it == indexOf.end() ? -1 : it->second;
            const auto q = queued.find(i);
            if (q != queued.end()) {
                (q->second == "RUNNING" || q->second == "COMPLETING" ? running : pending)++;
            } else {
                ++failed;
                failures.push_back("frame " + std::to_string(f) + " tile " + std::to_string(t) +
                                   (i >= 0 && !job.empty() ? " (log: " + dir + "/farm/logs/task_" + job + "_" + std::to_string(i) + ".log)" : ""));
            }
        }
    }
    const int total = (last - first + 1) * tiles;
    std::cout << "farm " << dir << ": frames " << first << "-" << last << " x " << tiles << " tiles = " << total << " tasks\n"
              << "  done " << done << ", running " << running << ", pending " << pending << ", failed or not submitted "
              << failed << "; frames complete " << merged << "/" << (last - first + 1) << "\n";
    for (const auto& f : failures) std::cout << "  missing: " << f << "\n";
    if (failed) std::cout << "  resubmit with the same voxnoise farm slurm command: only what is missing runs again\n";
    return kExitOk;
}

}  // namespace

CommandSetup farmCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto o = std::make_shared<FarmOptions>();
        auto statusDir = std::make_shared<std::string>();
        sub.require_subcommand(1);
        CLI::App* slurm = sub.add_subcommand("slurm", "Write and submit an sbatch job array: one task per (frame, tile), then a merge");
        slurm->add_option("scene", o->scene, "Scene JSON")->required();
        slurm->add_option("-o,--output", o->output, "Output folder (logs and scripts go to DIR/farm)")->required();
        slurm->add_option("--frames", o->frames, "A-B (default: the scene's frames)");
        slurm->add_option("--tiles", o->tiles, "Spatial tiles per frame (merged by a dependent job)")->capture_default_str();
        slurm->add_option("--partition", o->partition, "Slurm partition");
        slurm->add_option("--cpus-per-task", o->cpus, "CPUs (and voxnoise threads) per task")->capture_default_str();
        slurm->add_option("--mem", o->mem, "Memory per task, as sbatch takes it (e.g. 4G)");
        slurm->add_option("--max-running", o->maxRunning, "At most this many array tasks at once (sbatch --array=...%K; 0 = no limit)")
            ->capture_default_str();
        slurm->add_flag("--dry-run", o->dryRun, "Print the scripts and the sbatch commands instead of submitting");
        CLI::App* status = sub.add_subcommand("status", "Frames and tiles done, running, pending and failed");
        status->add_option("dir", *statusDir, "The output folder of a submission")->required();
        return [o, statusDir, slurm]() -> int { return slurm->parsed() ? runSlurm(*o) : runStatus(*statusDir); };
    };
}

}  // namespace voxnoise::tools
