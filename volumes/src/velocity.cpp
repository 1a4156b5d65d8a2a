/// @file velocity.cpp  Curl noise on a leaf's active voxels (velocity.h): three gradient batches, one curl.
#include <voxnoise/volumes/velocity.h>

#include <voxnoise/noise/batch.h>

#include <algorithm>
#include <vector>

namespace voxnoise::volumes {

namespace {

/// The potential's fractal: fBm (signed and smooth; turbulence and ridged have creases where the
/// curl jumps), normalised, so |N| <= 1; with fractal/bandLimit, the band limit at the footprint
/// kVelocityBandFactor * voxelSize * Fv (velocity.h), so that the stored field is resolved by its voxels.
noise::FractalSpec potentialSpec(const Scene& s)
{
    noise::FractalSpec fs;
    fs.kind = noise::FractalKind::Fbm;
    fs.octaves = s.velocityOctaves;
    fs.lacunarity = s.fractal.lacunarity;
    fs.gain = s.fractal.gain;
    fs.normalize = true;
    fs.footprint = s.bandLimit ? kVelocityBandFactor * s.voxelSize * s.velocityFrequency : 0.0;
    return fs;
}

/// v = drift + scale * curl_q N from the spatial partials g[c][a] = dN(q_c) / dq_a (rounded to
/// float, as the batch gives them), formed in double.
inline void curl(const std::array<double, 3>& drift, double scale, const float* gx, const float* gy, const float* gz, float* v)
{
    v[0] = float(drift[0] + scale * (double(gz[1]) - double(gy[2])));  // d psi_z / dy - d psi_y / dz
    v[1] = float(drift[1] + scale * (double(gx[2]) - double(gz[0])));  // d psi_x / dz - d psi_z / dx
    v[2] = float(drift[2] + scale * (double(gy[0]) - double(gx[1])));  // d psi_y / dx - d psi_x / dy
}

}  // namespace

VelocityModel::VelocityModel(const Scene& scene, int frame) : mScene(scene), mTime(frameTime(scene, frame))
{
    mPotential = std::make_unique<noise::Fractal>(scene.noise, potentialSpec(scene), scene.noiseDims());
    if (scene.velocityWind) mDrift = scene.wind;
}

VelocityModel::~VelocityModel() = default;

void VelocityModel::coordinates(int c, const int64_t idx[3], double* q) const
{
    const Scene& s = mScene;
    const double f = s.velocityFrequency;
    const double step = s.voxelSize * f;
    for (int a = 0; a < 3; ++a)
        q[a] = ((s.offset[size_t(a)] + kVelocityOffset[c][a]) - (s.wind[size_t(a)] * mTime) * f) + double(idx[a]) * step;
    if (s.noiseDims() == 4) q[3] = (s.offset[3] + kVelocityOffset[c][3]) + s.evolutionUsed * mTime;
}

void VelocityModel::coordinatesAt(int c, const double p[3], double* q) const
{
    const Scene& s = mScene;
    const double f = s.velocityFrequency;
    for (int a = 0; a < 3; ++a) q[a] = (p[a] - s.wind[size_t(a)] * mTime) * f + (s.offset[size_t(a)] + kVelocityOffset[c][a]);
    if (s.noiseDims() == 4) q[3] = (s.offset[3] + kVelocityOffset[c][3]) + s.evolutionUsed * mTime;
}

double VelocityModel::psi(int c, const double p[3]) const
{
    double q[4];
    coordinatesAt(c, p, q);
    return mScene.velocityScale / mScene.velocityFrequency * mPotential->eval(q);
}

std::array<float, 3> VelocityModel::at(const int64_t idx[3]) const
{
    float g[3][4];
    for (int c = 0; c < 3; ++c) {
        double q[4], grad[4];
        coordinates(c, idx, q);
        mPotential->evalGrad(q, grad);
        for (int a = 0; a < mPotential->dims(); ++a) g[c][a] = float(grad[a]);
    }
    std::array<float, 3> v;
    curl(mDrift, mScene.velocityScale, g[0], g[1], g[2], v.data());
    return v;
}

int VelocityModel::leafVelocity(const int64_t origin[3], const uint64_t* mask, float* out) const
{
    const int dims = mPotential->dims();
    // Per thread, kept from leaf to leaf (no allocation per leaf).
    thread_local std::vector<double> pts(size_t(512) * 4);
    thread_local std::vector<float> value(512), grad(size_t(3) * 512 * 4);
    thread_local std::vector<uint16_t> voxels(512);
    int n = 0;
    for (int v = 0; v < 512; ++v)
        if ((mask[v >> 6] >> (v & 63)) & 1) voxels[size_t(n++)] = uint16_t(v);
    for (int c = 0; c < 3; ++c) {
        for (int i = 0; i < n; ++i) {
            const int v = voxels[size_t(i)];
            const int64_t idx[3] = {origin[0] + (v >> 6), origin[1] + ((v >> 3) & 7), origin[2] + (v & 7)};
            coordinates(c, idx, pts.data() + size_t(i) * size_t(dims));
        }
        noise::evalPointsGrad(*mPotential, pts.data(), size_t(n), value.data(), grad.data() + size_t(c) * 512 * 4);
    }
    std::fill(out, out + 3 * 512, 0.0f);
    const float* g = grad.data();
    for (int i = 0; i < n; ++i) {
        const size_t at = size_t(i) * size_t(dims);
        curl(mDrift, mScene.velocityScale, g + at, g + 512 * 4 + at, g + 2 * 512 * 4 + at, out + 3 * size_t(voxels[size_t(i)]));
    }
    return n;
}

}  // namespace voxnoise::volumes
