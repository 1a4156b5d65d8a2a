/// @file module.cpp  The `voxnoise._voxnoise` extension: exception translation and the parts' bindings.
///
/// The library's errors become the Python exceptions a caller expects, with the command line's
/// message unchanged: bad input (io::InputError, std::invalid_argument) is ValueError, a failure while working (io::IoError) is OSError, a scene
/// error is voxnoise.SceneError (a ValueError with .path and .line).  Nothing reaches Python as a crash.
#include "bindings.h"

#include <voxnoise/io/error.h>
#include <voxnoise/version.h>
#ifdef VOXNOISE_HAVE_VOLUMES
#include <voxnoise/volumes/scene.h>
#endif

#include <new>

PYBIND11_MODULE(_voxnoise, m)
{
    namespace py = pybind11;
    using namespace voxnoise;
    m.doc() = "VoxNoise: the library's noise, grids and cloud scenes (see the voxnoise package)";
    m.attr("__version__") = VOXNOISE_VERSION_STRING;
#ifdef VOXNOISE_HAVE_VOLUMES
    static py::exception<volumes::SceneError> sceneError(m, "SceneError", PyExc_ValueError);
#endif
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
#ifdef VOXNOISE_HAVE_VOLUMES
        } catch (const volumes::SceneError& e) {
            py::object exc = py::reinterpret_borrow<py::object>(sceneError)(e.what());
            exc.attr("path") = e.path;
            exc.attr("line") = e.line;
            PyErr_SetObject(sceneError.ptr(), exc.ptr());
#endif
        } catch (const io::IoError& e) {
            PyErr_SetString(PyExc_OSError, e.what());
        } catch (const std::bad_alloc&) {
            PyErr_SetString(PyExc_MemoryError, "out of memory; try a smaller job (fewer points, a smaller grid, a larger voxel size)");
        }
    });
    python::bindPoints(m);
#ifdef VOXNOISE_HAVE_VOLUMES
    python::bindClouds(m);
    m.attr("HAVE_VOLUMES") = true;
#else
    m.attr("HAVE_VOLUMES") = false;
#endif
}
