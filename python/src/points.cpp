/// @file points.cpp  `voxnoise.sample` and `voxnoise.grid`: noise at NumPy points and on regular grids.
///
/// sample() does what `voxnoise sample` does (tools/cli/cmd_sample.cpp): the same option checks
/// (noise/options.h) in the same order, the options named as Python's keywords, q = p * frequency, and the values of Fractal::eval, bit for
/// bit.  Where those values are floats (precision float, no fractal: a float noise widened to
/// double) it takes the library's batch point path, noise::evalPoints, the one the SIMD kernels
/// serve; a fractal sums its octaves in double, which only the point evaluator gives.
#include "bindings.h"

#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>
#include <voxnoise/noise/options.h>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

namespace voxnoise::python {

noise::NoiseSetup parseNoiseArgs(const py::dict& kw)
{
    noise::NoiseArgs a;
    auto text = [&kw](const char* key, std::optional<std::string>& to) {
        if (kw.contains(key)) to = kw[key].cast<std::string>();
    };
    auto number = [&kw](const char* key, std::optional<double>& to) {
        if (kw.contains(key)) to = kw[key].cast<double>();
    };
    text("noise", a.noise);
    text("hash", a.hash);
    text("mode", a.mode);
    text("precision", a.precision);
    text("fractal", a.fractal);
    if (kw.contains("table_res")) a.tableRes = kw["table_res"].cast<int>();
    if (kw.contains("period")) a.period = kw["period"].cast<std::vector<double>>();
    number("frequency", a.frequency);
    number("octaves", a.octaves);
    number("lacunarity", a.lacunarity);
    number("gain", a.gain);
    number("footprint", a.footprint);
    return noise::resolveNoiseArgs(a, pythonName);
}

std::string pythonName(const std::string& option)
{
    std::string name = option;
    for (char& c : name)
        if (c == '-') c = '_';
    return name;
}

namespace {

std::string shapeText(const py::array& a)
{
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

/// `voxnoise sample` refuses, before reading any point, a combination no dimension can run.
void checkSomeDimension(const noise::NoiseSetup& setup)
{
    for (int d = 1; d <= 4; ++d) {
        try {
            noise::validate(setup.noise, d);
            return;
        } catch (const std::invalid_argument&) {
        }
    }
    noise::validate(setup.noise, noise::variantInfo(setup.noise.variant).maxDims);  // throws its message
}

/// With @a gradient, returns (values, gradients): gradients[i, a] = d values[i] / d points[i, a]
/// from noise::evalPointsGrad (the values are the same bits as without), times --frequency
/// (values are the noise at p * frequency).
py::object sample(const py::array& points, const py::dict& args, bool float32, bool gradient)
{
    const noise::NoiseSetup setup = parseNoiseArgs(args);
    checkSomeDimension(setup);
    if (points.ndim() != 2)
        throw std::invalid_argument("points: expected an (N, d) array of N points with d = 1 to 4 coordinates, got shape " +
                                    shapeText(points));
    const py::dtype dt = points.dtype();
    if (dt.kind() != 'f' || (dt.itemsize() != 4 && dt.itemsize() != 8))
        throw py::type_error("points: expected float32 or float64 coordinates, got " + std::string(py::str(dt.attr("name"))) +
                             "; convert with points.astype(numpy.float64)");
    const size_t n = size_t(points.shape(0));
    const py::ssize_t d = points.shape(1);
    if (d < 1 || d > 4)
        throw std::invalid_argument("points: " + std::to_string(d) + " coordinates per point (shape " + shapeText(points) +
                                    "); a point has 1 to 4 coordinates");
    const int dims = int(d);
    std::unique_ptr<noise::Fractal> fractal;
    try {
        fractal = std::make_unique<noise::Fractal>(setup.noise, setup.fractal, dims);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("points: " + std::to_string(dims) + " coordinates per point, a " + std::to_string(dims) +
                                    "D point, but " + e.what());
    }
    if (gradient && !noise::hasGradient(setup.noise, dims)) {
        const double zero[4] = {0, 0, 0, 0};
        double g[4];
        fractal->evalGrad(zero, g);  // throws the library's message: which noises have a gradient
    }
    py::array out = float32 ? py::array(py::array_t<float>(py::ssize_t(n))) : py::array(py::array_t<double>(py::ssize_t(n)));
    const std::vector<py::ssize_t> gshape = {py::ssize_t(n), py::ssize_t(dims)};
    py::array gout;
    if (gradient) gout = float32 ? py::array(py::array_t<float>(gshape)) : py::array(py::array_t<double>(gshape));
    if (n == 0) return gradient ? py::object(py::make_tuple(out, gout)) : py::object(out);

    const auto* base = static_cast<const char*>(points.data());
    const py::ssize_t s0 = points.strides(0), s1 = points.strides(1);
    const bool isDouble = dt.itemsize() == 8;
    const bool aligned = reinterpret_cast<uintptr_t>(base) % alignof(double) == 0;
    const bool direct = isDouble && aligned && s1 == 8 && s0 == 8 * d && setup.frequency == 1.0;  // p * 1 == p
    // The float values of the batch path are the command line's values where those are floats.
    const bool batch = float32 || (setup.noise.precision == noise::Precision::Float &&
                                   setup.fractal.kind == noise::FractalKind::None);
    void* outData = out.mutable_data();
    {
        py::gil_scoped_release nogil;
        std::vector<double> copy;
        const double* pts = reinterpret_cast<const double*>(base);
        if (!direct) {
            copy.resize(n * size_t(dims));
            for (size_t i = 0; i < n; ++i)
                for (int a = 0; a < dims; ++a) {
                    const char* c = base + py::ssize_t(i) * s0 + py::ssize_t(a) * s1;
                    double v;
                    if (isDouble) std::memcpy(&v, c, 8);
                    else {
                        float f;
                        std::memcpy(&f, c, 4);
                        v = f;
                    }
                    copy[i * size_t(dims) + size_t(a)] = v * setup.frequency;  // as cmd_sample.cpp
                }
            pts = copy.data();
        }
        if (gradient) {
            const size_t ng = n * size_t(dims);
            const double f = setup.frequency;
            if (float32) {
                auto* g = static_cast<float*>(gout.mutable_data());
                noise::evalPointsGrad(*fractal, pts, n, static_cast<float*>(outData), g);
                if (f != 1.0)
                    for (size_t i = 0; i < ng; ++i) g[i] = float(double(g[i]) * f);
            } else {
                auto* g = static_cast<double*>(gout.mutable_data());
                // The batch case's values are the noise's floats widened, as below (-0 stays -0).
                if (batch) noise::evalPointsGrad(fractal->noise(), pts, n, static_cast<double*>(outData), g);
                else noise::evalPointsGrad(*fractal, pts, n, static_cast<double*>(outData), g);
                if (f != 1.0)
                    for (size_t i = 0; i < ng; ++i) g[i] *= f;
            }
        } else if (float32) {
            noise::evalPoints(*fractal, pts, n, static_cast<float*>(outData));
        } else if (batch) {
            std::vector<float> values(n);
            noise::evalPoints(*fractal, pts, n, values.data());
            auto* o = static_cast<double*>(outData);
            for (size_t i = 0; i < n; ++i) o[i] = values[i];
        } else {
            fractal->evalPoints(pts, n, static_cast<double*>(outData));
        }
    }
    return gradient ? py::object(py::make_tuple(out, gout)) : py::object(out);
}

/// The C++ batch path alone (noise::evalPoints into floats, C-contiguous float64 points, no
/// checks beyond the shape): the yardstick of tests/python/bench_sample.py.
py::array_t<float> evalPointsRaw(const py::array_t<double, py::array::c_style>& points, const py::dict& args)
{
    const noise::NoiseSetup setup = parseNoiseArgs(args);
    if (points.ndim() != 2) throw std::invalid_argument("points: expected (N, d)");
    const noise::Fractal fractal(setup.noise, setup.fractal, int(points.shape(1)));
    py::array_t<float> out(points.shape(0));
    const double* p = points.data();
    float* o = out.mutable_data();
    const size_t n = size_t(points.shape(0));
    py::gil_scoped_release nogil;
    noise::evalPoints(fractal, p, n, o);
    return out;
}

py::array_t<float> grid(const std::vector<double>& origin, const std::vector<double>& step, const std::vector<int64_t>& shape,
                        const std::vector<int64_t>& first, const py::dict& args)
{
    const noise::NoiseSetup setup = parseNoiseArgs(args);
    checkSomeDimension(setup);
    if (origin.size() != 3 && origin.size() != 4)
        throw std::invalid_argument("grid: origin has " + std::to_string(origin.size()) +
                                    " coordinates; give 3 (x, y, z) or 4 (x, y, z and a fixed w)");
    if (step.size() != 3) throw std::invalid_argument("grid: step must be one number or 3 (x, y, z)");
    if (shape.size() != 3) throw std::invalid_argument("grid: shape must be 3 counts (nx, ny, nz)");
    if (first.size() != 3) throw std::invalid_argument("grid: first must be 3 indices");
    for (size_t a = 0; a < origin.size(); ++a)
        if (!std::isfinite(origin[a])) throw std::invalid_argument("grid: origin[" + std::to_string(a) + "] is not finite");
    for (size_t a = 0; a < 3; ++a) {
        if (!std::isfinite(step[a])) throw std::invalid_argument("grid: step[" + std::to_string(a) + "] is not finite");
        if (shape[a] < 0 || shape[a] > std::numeric_limits<int>::max())
            throw std::invalid_argument("grid: shape[" + std::to_string(a) + "] = " + std::to_string(shape[a]) +
                                        "; a count is 0 to 2147483647");
        if (first[a] < -(int64_t(1) << 52) || first[a] > (int64_t(1) << 52))
            throw std::invalid_argument("grid: first[" + std::to_string(a) + "] is beyond +-2^52");
    }
    const int dims = int(origin.size());
    std::unique_ptr<noise::Fractal> fractal;
    try {
        fractal = std::make_unique<noise::Fractal>(setup.noise, setup.fractal, dims);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("grid: a " + std::to_string(dims) + "D grid, but " + e.what());
    }
    py::array_t<float> out({py::ssize_t(shape[0]), py::ssize_t(shape[1]), py::ssize_t(shape[2])});
    noise::GridSpec g;
    for (int a = 0; a < dims; ++a) g.origin[a] = origin[size_t(a)];
    for (int a = 0; a < 3; ++a) {
        g.step[a] = step[size_t(a)];
        g.count[a] = int(shape[size_t(a)]);
        g.first[a] = first[size_t(a)];
    }
    g.dims = dims;
    if (g.size() == 0) return out;
    float* o = out.mutable_data();
    py::gil_scoped_release nogil;
    noise::evalGrid(*fractal, g, o);
    return out;
}

}  // namespace

void bindPoints(py::module_& m)
{
    m.def("_sample", &sample, py::arg("points"), py::arg("args"), py::arg("float32"), py::arg("gradient") = false);
    m.def("_eval_points_raw", &evalPointsRaw, py::arg("points"), py::arg("args"));
    m.def("_grid", &grid, py::arg("origin"), py::arg("step"), py::arg("shape"), py::arg("first"), py::arg("args"));
    m.def("batch_target", [] { return std::string(noise::batchTarget()); },
          "The instruction set of the batch kernels on this CPU (AVX-512-VBMI, AVX-512, AVX2, SSE2 or scalar)");
    m.def("noise_names", [] {
        std::vector<std::string> names;
        for (const noise::VariantInfo& v : noise::variantRegistry()) names.emplace_back(v.name);
        return names;
    }, "The noise variants, as --noise names them");
}

}  // namespace voxnoise::python
