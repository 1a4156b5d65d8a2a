/// @file clouds.cpp  `voxnoise.Scene`, `voxnoise.cloud`, `voxnoise.read_grid` and `voxnoise.info`.
///
/// cloud() is the frame-run service of `voxnoise cloud` (volumes/run.h: the checks, the folder
/// lock, the other-scene check, the rerun skip, FrameSequenceWriter), so its files hold the command
/// line's voxels (the bytes too, but the header's random UUID), and its messages name its keyword
/// arguments.  It does not install the command line's signal handlers (they would exit the
/// interpreter, or Blender): Ctrl-C raises KeyboardInterrupt once the frame in hand is written.
#include "bindings.h"

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/grid_data.h>
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/volumes/run.h>
#include <voxnoise/volumes/scene.h>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <exception>
#include <limits>
#include <sstream>

namespace voxnoise::python {

namespace {

/// What progress() and cloud()'s result hold for a frame: the short line's fields, and the counters.
py::dict toDict(const volumes::FrameReport& r)
{
    const volumes::FrameStats& st = r.stats;
    py::dict d;
    d["frame"] = st.frame;
    d["file"] = r.file;
    d["skipped"] = r.skipped;
    d["done"] = r.done;
    d["total"] = r.total;
    d["line"] = volumes::frameLine(r);
    if (r.skipped) return d;
    d["time"] = st.time;
    d["active_voxels"] = st.activeVoxels;
    d["file_bytes"] = st.fileBytes;
    d["seconds"] = r.seconds();
    d["fill_seconds"] = st.fillSeconds;
    d["write_seconds"] = st.writeSeconds;
    d["min"] = st.minValue;
    d["max"] = st.maxValue;
    d["octaves"] = st.octaves;
    py::dict c;  // the counters `voxnoise cloud --verbose` prints
    c["domain_voxels"] = st.domainVoxels;
    c["leaves_tested"] = st.leavesTested;
    c["leaves_evaluated"] = st.leavesEvaluated;
    c["voxels_evaluated"] = st.voxelsEvaluated;
    c["undecided_voxels"] = st.undecidedVoxels;
    c["voxel_octaves"] = st.voxelOctaves;
    c["voxel_octaves_saved"] = st.voxelOctavesSaved;
    c["erosion_voxels"] = st.erosionVoxels;
    c["active_leaves"] = st.activeLeaves;
    c["octaves_requested"] = st.octavesRequested;
    c["erosion_octaves"] = st.erosionOctaves;
    c["erosion_octaves_requested"] = st.erosionOctavesRequested;
    c["memory_bytes"] = st.memoryBytes;
    c["noise_cpu_seconds"] = st.noiseCpuSeconds;
    c["velocity_cpu_seconds"] = st.velocityCpuSeconds;
    c["max_value_voxels"] = st.maxValueVoxels;
    c["boundary_voxels"] = st.boundaryVoxels;
    c["outline_cover"] = st.outlineCover;
    d["counters"] = c;
    return d;
}

/// Reports to the Python callback with the GIL held; a raised exception (or a signal) stops the
/// run: no frame after the one in flight is started, and the exception propagates.
class PyListener : public volumes::RunListener {
public:
    explicit PyListener(const py::object& progress) : mProgress(progress) {}
    void started(const volumes::RunPlan& plan) override { mNotStreamed = plan.notStreamed; }
    bool frame(const volumes::FrameReport& r) override
    {
        py::gil_scoped_acquire gil;
        mResults.push_back(toDict(r));
        mResults.back()["streamed"] = mNotStreamed.empty();  // the command line's one line, as data
        mResults.back()["not_streamed"] = mNotStreamed;
        if (mError) return false;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!mProgress.is_none()) mProgress(r.done, r.total, mResults.back());
        } catch (...) {
            mError = std::current_exception();
            return false;
        }
        return true;
    }
    void warning(const std::string& text) override
    {
        py::gil_scoped_acquire gil;
        if (mError) return;
        try {
            py::module_::import("warnings").attr("warn")("voxnoise.cloud: " + text, py::module_::import("builtins").attr("RuntimeWarning"), 2);
        } catch (...) {
            mError = std::current_exception();  // warnings turned into errors (python -W error)
        }
    }
    std::exception_ptr error() const { return mError; }
    py::list results() const
    {
        py::list out;
        for (const py::dict& d : mResults) out.append(d);
        return out;
    }

private:
    py::object mProgress;
    std::string mNotStreamed;  ///< why the run's frames are not streamed to their files, or ""
    std::vector<py::dict> mResults;
    std::exception_ptr mError;
};

py::list cloud(const volumes::Scene& scene, const std::string& outDir, int first, int last, int threads, bool force,
               uint64_t budget, const py::object& progress)
{
    volumes::RunOptions o;
    o.output = outDir;
    o.first = first;
    o.last = last;
    o.threads = threads;
    o.force = force;
    o.maxMemory = budget;
    volumes::RunNames names;
    names.output = "out_dir";
    names.frames = "frames";
    names.threads = "threads";
    names.force = "force=True";
    names.maxMemory = "max_memory";
    PyListener listener(progress);
    try {
        py::gil_scoped_release nogil;
        volumes::runFrames(scene, o, listener, names);
    } catch (...) {
        if (listener.error()) std::rethrow_exception(listener.error());  // the callback's exception first
        throw;
    }
    if (listener.error()) std::rethrow_exception(listener.error());
    return listener.results();
}

std::pair<int, int> parseFrames(const std::string& text)
{
    int a = 0, b = 0;
    volumes::parseFrameRange(text, a, b, "frames");
    return {a, b};
}

/// The grid's entry in the file, refused (ValueError naming read_grid's arguments) when missing.
volumes::GridEntry findGrid(const std::string& path, const std::string& grid)
{
    const volumes::VdbLayout layout = volumes::checkVdbFile(path);
    for (const volumes::GridEntry& g : layout.grids)
        if (g.name == grid) return g;
    throw io::InputError(io::fileMessage(path, "grid '" + grid + "' not found; the file has: " +
                                                   (layout.grids.empty() ? std::string("no grids") : volumes::gridNames(layout)) +
                                                   " (choose one with grid=...)"));
}

py::dict readDense(const std::string& path, const std::string& grid)
{
    volumes::DenseVolume v;
    {
        py::gil_scoped_release nogil;
        const volumes::GridEntry entry = findGrid(path, grid);
        if (entry.type.find("float") == std::string::npos || entry.type.find("Vec3") != std::string::npos)
            throw io::InputError(io::fileMessage(path, "grid '" + grid + "' is a " + entry.type +
                                                           " grid; a dense array holds a float grid: read it with read_grid(path, grid='" +
                                                           grid + "', sparse=True)"));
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

py::dict readSparse(const std::string& path, const std::string& grid)
{
    volumes::SparseGrid g;
    {
        py::gil_scoped_release nogil;
        findGrid(path, grid);
        g = volumes::readSparseGrid(path, grid);
    }
    const py::ssize_t n = py::ssize_t(g.coords.size() / 3);
    py::array_t<int32_t> coords({n, py::ssize_t(3)});
    std::copy(g.coords.begin(), g.coords.end(), coords.mutable_data());
    py::array_t<float> values = g.components == 1 ? py::array_t<float>(n) : py::array_t<float>({n, py::ssize_t(3)});
    std::copy(g.values.begin(), g.values.end(), values.mutable_data());
    py::dict d;
    d["coords"] = coords;
    d["values"] = values;
    d["type"] = g.type;
    d["index_min"] = g.indexMin;
    d["index_max"] = g.indexMax;
    d["voxel_size"] = g.voxelSize;
    d["active_voxels"] = g.activeVoxels;
    return d;
}

py::dict readGrid(const std::string& path, const std::string& grid, bool sparse)
{
    return sparse ? readSparse(path, grid) : readDense(path, grid);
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
    m.def("_parse_frames", &parseFrames, py::arg("text"));
    m.def("read_grid", &readGrid, py::arg("path"), py::arg("grid") = "density", py::arg("sparse") = false,
          "Grid @a grid of a .vdb file as a dict.  Dense (the default, float grids): values (a float32 array over "
          "the active voxels' index box, [i, j, k], 0 where inactive), index_min, index_max, voxel_size, "
          "active_voxels, min, max.  sparse=True (float and Vec3s grids, velocity included): coords (an (N, 3) int32 "
          "array of the active voxels' indices), values ((N,) float32, or (N, 3) for a Vec3s grid), type ('float' "
          "or 'vec3s'), index_min, index_max, voxel_size, active_voxels.  Raises ValueError naming the file for a "
          "missing or damaged file or grid.");
    m.def("_info_json", [](const std::string& path) {
        py::gil_scoped_release nogil;
        return volumes::describeVdbJson(path);
    }, py::arg("path"));
    m.def("info_text", [](const std::string& path) {
        std::ostringstream os;
        {
            py::gil_scoped_release nogil;
            volumes::describeVdb(path, os);
        }
        return os.str();
    }, py::arg("path"), "What `voxnoise info FILE` prints, as a string.");
}

}  // namespace voxnoise::python
