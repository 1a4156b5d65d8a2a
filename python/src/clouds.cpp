/// @file clouds.cpp  `voxnoise.Scene`, `voxnoise.cloud`, `voxnoise.read_grid` and `voxnoise.info`.
///
/// cloud() runs the frame loop of `voxnoise cloud` (tools/cli/cmd_cloud.cpp) on the same library
/// calls: loadSceneFile / parseScene, estimateMemory against the budget, the other-scene check,
/// removeStaleTemporaries, FrameSequenceWriter (its alreadyComplete for the rerun skip), which writes
/// each frame through io::AtomicFile.  So its files hold the command line's voxels (the bytes too,
/// but the header's random UUID).  It does not install the command line's signal handlers (they
/// would exit the interpreter, or Blender): Ctrl-C raises KeyboardInterrupt once the frame in
/// hand is written, and the frame lock of DIR/.voxnoise.lock is the command line's alone.
#include "bindings.h"

#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/volumes/scene.h>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cerrno>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <sstream>

#include <unistd.h>

namespace voxnoise::python {

namespace {

std::string mib(uint64_t b)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(b) / 1048576.0);
    return buf;
}

uint64_t halfTheRam()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : (uint64_t(4) << 30);
}

struct FrameResult {
    volumes::FrameStats stats;
    std::string file;
    bool skipped = false;
};

py::dict toDict(const FrameResult& r)
{
    py::dict d;
    d["frame"] = r.stats.frame;
    d["file"] = r.file;
    d["skipped"] = r.skipped;
    if (!r.skipped) {
        d["time"] = r.stats.time;
        d["active_voxels"] = r.stats.activeVoxels;
        d["min"] = r.stats.minValue;
        d["max"] = r.stats.maxValue;
        d["octaves"] = r.stats.octaves;
        d["file_bytes"] = r.stats.fileBytes;
        d["fill_seconds"] = r.stats.fillSeconds;
        d["write_seconds"] = r.stats.writeSeconds;
    }
    return d;
}

py::list cloud(const volumes::Scene& scene, const std::string& outDir, int first, int last, int threads, bool force,
               uint64_t budget, const py::object& progress)
{
    using namespace voxnoise::volumes;
    if (last < first)
        throw std::invalid_argument("frames: first frame " + std::to_string(first) + " is after last frame " +
                                    std::to_string(last));
    if (threads < 0) throw std::invalid_argument("threads: must be 0 (all cores) or more, got " + std::to_string(threads));
    if (budget == 0) budget = halfTheRam();
    io::MadeFolders made(outDir);
    if (::access(outDir.c_str(), W_OK) != 0) throw io::IoError(io::fileMessage(outDir, "the output folder is not writable", errno));
    // The bound depends on the folder's file system (framesStream); a refusal leaves no folder it made.
    const MemoryEstimate est = estimateMemory(scene, framesStream(scene, outDir), threads);
    if (est.bytes > budget) {
        throw std::invalid_argument("the scene needs up to " + mib(est.bytes) + " per frame (" + std::to_string(est.leaves) +
                                    " leaves of the shape's bounding box in a domain of " +
                                    std::to_string(domainIndexBox(scene).voxels()) + " voxels" +
                                    (est.streamed ? ", streamed to the file" : "") + "), more than the budget of " +
                                    mib(budget) + "; use a larger /domain/voxelSize, a smaller shape, or raise max_memory" +
                                    streamingHint(scene, est, budget, outDir, threads));
    }
    made.keep();

    auto outputFile = [&](int frame) { return (std::filesystem::path(outDir) / framePath(scene.path, frame)).string(); };
    if (!force)
        for (int frame = first; frame <= last; ++frame)
            if (const std::string why = otherSceneInFile(outputFile(frame), scene); !why.empty())
                throw std::invalid_argument(why);
    for (int frame = first; frame <= last; ++frame) removeStaleTemporaries(outputFile(frame));

    std::vector<FrameResult> results;
    std::exception_ptr pyError;  // from the progress callback or a signal: stops after the frame in hand
    const int total = last - first + 1;
    // Runs with the GIL held; reports every frame, in order, once its file is complete (or skipped).
    auto report = [&](const FrameResult& r) {
        results.push_back(r);
        if (pyError) return;
        py::gil_scoped_acquire gil;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!progress.is_none()) progress(int(results.size()), total, toDict(r));
        } catch (...) {
            pyError = std::current_exception();
        }
    };
    {
        py::gil_scoped_release nogil;
        auto limit = limitThreads(threads);
        FrameSequenceWriter writer([&](const FrameStats& st, const std::string& file) { report({st, file, false}); });
        for (int frame = first; frame <= last && !pyError; ++frame) {
            const std::string file = outputFile(frame);
            if (!force && writer.alreadyComplete(scene, frame, file)) {
                FrameResult r;
                r.stats.frame = frame;
                r.file = file;
                r.skipped = true;
                report(r);
                continue;
            }
            writer.submit(scene, frame, file);
        }
        writer.finish();
    }
    if (pyError) std::rethrow_exception(pyError);
    py::list out;
    for (const FrameResult& r : results) out.append(toDict(r));
    return out;
}

py::dict readGrid(const std::string& path, const std::string& grid)
{
    volumes::DenseVolume v;
    {
        py::gil_scoped_release nogil;
        v = volumes::readDenseVolume(path, grid, std::numeric_limits<uint64_t>::max());
    }
    // values[(k * ny + j) * nx + i]: x fastest, so (nz, ny, nx) in C order, returned as [i, j, k].
    py::array_t<float> a({py::ssize_t(v.dims[2]), py::ssize_t(v.dims[1]), py::ssize_t(v.dims[0])});
    std::copy(v.values.begin(), v.values.end(), a.mutable_data());
    py::dict d;
    d["values"] = a.attr("transpose")(2, 1, 0);
    d["index_min"] = v.indexMin;
    d["index_max"] = v.indexMax;
    d["voxel_size"] = v.voxelSize;
    d["active_voxels"] = v.activeVoxels;
    d["min"] = v.minValue;
    d["max"] = v.maxValue;
    return d;
}

}  // namespace

void bindClouds(py::module_& m)
{
    using volumes::Scene;
    py::class_<Scene>(m, "_Scene")
        .def_readonly("json", &Scene::json)
        .def_readonly("frame_start", &Scene::frameStart)
        .def_readonly("frame_end", &Scene::frameEnd)
        .def_readonly("voxel_size", &Scene::voxelSize)
        .def_readonly("path", &Scene::path)
        .def_readonly("grid", &Scene::grid)
        .def_readonly("domain_min", &Scene::domainMin)
        .def_readonly("domain_max", &Scene::domainMax)
        .def_property_readonly("noise_dims", &Scene::noiseDims)
        .def("set_half", [](Scene& s, bool half) { volumes::setHalf(s, half); });
    m.def("_default_scene", [] { return volumes::defaultScene(); });
    m.def("_parse_scene", &volumes::parseScene, py::arg("text"), py::arg("source"));
    m.def("_load_scene_file", &volumes::loadSceneFile, py::arg("path"));
    m.def("_cloud", &cloud, py::arg("scene"), py::arg("out_dir"), py::arg("first"), py::arg("last"), py::arg("threads"),
          py::arg("force"), py::arg("budget"), py::arg("progress"));
    m.def("_frame_path", &volumes::framePath, py::arg("pattern"), py::arg("frame"));
    m.def("read_grid", &readGrid, py::arg("path"), py::arg("grid") = "density",
          "The float grid @a grid of a .vdb file as a dict: values (a dense float32 array over the active voxels' "
          "index box, [i, j, k], 0 where inactive), index_min, index_max, voxel_size, active_voxels, min, max. "
          "Raises ValueError with `voxnoise info`'s message for a missing or damaged file.");
    m.def("info", [](const std::string& path) {
        std::ostringstream os;
        {
            py::gil_scoped_release nogil;
            volumes::describeVdb(path, os);
        }
        return os.str();
    }, py::arg("path"), "What `voxnoise info FILE` prints, as a string.");
}

}  // namespace voxnoise::python
