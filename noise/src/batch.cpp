/// @file batch.cpp  Batch evaluation (reference loops; the vectorised kernels must match them bit for bit).
#include <voxnoise/noise/batch.h>

#include <vector>

namespace voxnoise::noise {

namespace {
template <class EvalT>
void gridLoop(const EvalT& ev, const GridSpec& g, float* out)
{
    double p[4] = {0, 0, 0, g.origin[3]};
    size_t o = 0;
    for (int i = 0; i < g.count[0]; ++i) {
        p[0] = g.origin[0] + double(i) * g.step[0];
        for (int j = 0; j < g.count[1]; ++j) {
            p[1] = g.origin[1] + double(j) * g.step[1];
            for (int k = 0; k < g.count[2]; ++k) {
                p[2] = g.origin[2] + double(k) * g.step[2];
                out[o++] = float(ev.eval(p));
            }
        }
    }
}
}  // namespace

void evalGrid(const Fractal& fractal, const GridSpec& grid, float* out) { gridLoop(fractal, grid, out); }
void evalGrid(const Noise& noise, const GridSpec& grid, float* out) { gridLoop(noise, grid, out); }

void evalPoints(const Noise& noise, const double* pts, size_t n, float* out)
{
    for (size_t i = 0; i < n; ++i) out[i] = float(noise.eval(pts + i * size_t(noise.dims())));
}
void evalPoints(const Fractal& fractal, const double* pts, size_t n, float* out)
{
    for (size_t i = 0; i < n; ++i) out[i] = float(fractal.eval(pts + i * size_t(fractal.dims())));
}

const char* batchTarget() { return "scalar"; }

}  // namespace voxnoise::noise
