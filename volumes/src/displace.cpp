/// @file displace.cpp  Vertex displacement, the level-set path for large amplitudes, and EXR displacement maps.
#include <voxnoise/volumes/displace.h>

#include <voxnoise/volumes/fill.h>

#include <voxnoise/noise/batch.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include "vdb_serialize.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/GridOperators.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfOutputFile.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <stdexcept>
#include <unistd.h>
#include <unordered_map>

namespace voxnoise::volumes {

Displacement Displacement::fromScene(const Scene& scene, double amplitude, int frame)
{
    Displacement d;
    d.noise = scene.noise;
    d.fractal = scene.fractal;
    d.fractal.footprint = 0.0;
    d.frequency = scene.frequency;
    d.offset = scene.offset;
    d.amplitude = amplitude;
    d.animated = scene.animated();
    if (d.animated) d.w = scene.evolutionUsed * frameTime(scene, frame);
    if (!d.animated) d.noise.period[3] = 0;
    return d;
}

noise::Fractal Displacement::makeFractal() const { return noise::Fractal(noise, fractal, animated ? 4 : 3); }

double Displacement::at(const std::array<double, 3>& p, const noise::Fractal& f) const
{
    double q[4] = {p[0] * frequency + offset[0], p[1] * frequency + offset[1], p[2] * frequency + offset[2],
                   w + offset[3]};
    return amplitude * f.eval(q);
}

void Displacement::atPoints(const std::array<double, 3>* pts, size_t n, const noise::Fractal& f, double* out) const
{
    // at()'s noise point, for a chunk of points at a time, then one batch call per chunk.
    constexpr size_t kChunk = 1024;
    const size_t dims = animated ? 4 : 3;
    double q[kChunk * 4];
    for (size_t c0 = 0; c0 < n; c0 += kChunk) {
        const size_t m = std::min(kChunk, n - c0);
        for (size_t i = 0; i < m; ++i) {
            const std::array<double, 3>& p = pts[c0 + i];
            for (size_t a = 0; a < 3; ++a) q[i * dims + a] = p[a] * frequency + offset[a];
            if (dims == 4) q[i * 4 + 3] = w + offset[3];
        }
        f.evalPoints(q, m, out + c0);
        for (size_t i = 0; i < m; ++i) out[c0 + i] = amplitude * out[c0 + i];
    }
}

namespace {

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

V3 faceNormal(const TriMesh& m, const TriMesh::Triangle& t)
{
    return cross(sub(m.points[size_t(t[1])], m.points[size_t(t[0])]), sub(m.points[size_t(t[2])], m.points[size_t(t[0])]));
}

/// @a grids as a .vdb (io::File::write's bytes: vdb_serialize.h) written whole or not at all.
void writeGridsAtomically(const std::string& path, const openvdb::GridCPtrVec& grids)
{
    VdbScratch scratch;
    try {
        serializeVdb(scratch, grids, openvdb::MetaMap(), openvdb::io::Archive::DEFAULT_COMPRESSION_FLAGS);
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(path, std::string("cannot serialise the grids: ") + e.what()));
    }
    io::writeFileAtomically(path, scratch.file.data(), scratch.file.size());
}

/// An EXR file in memory: OpenEXR writes (and, in OutputFile's destructor, seeks back to write
/// the line offsets) here, where nothing can fail, and the bytes then go through one checked
/// AtomicFile write.  Writing to a named file instead, a failure inside the destructor is dropped
/// by OpenEXR and leaves a damaged file.
class MemoryOStream : public Imf::OStream {
public:
    explicit MemoryOStream(const std::string& name) : Imf::OStream(name.c_str()) {}
    void write(const char c[], int n) override
    {
        if (mPos + size_t(n) > mBytes.size()) mBytes.resize(mPos + size_t(n));
        std::memcpy(&mBytes[mPos], c, size_t(n));
        mPos += size_t(n);
    }
    uint64_t tellp() override { return mPos; }
    void seekp(uint64_t pos) override { mPos = size_t(pos); }
    const std::string& bytes() const { return mBytes; }

private:
    std::string mBytes;
    size_t mPos = 0;
};

}  // namespace

void computeNormals(TriMesh& mesh)
{
    mesh.normals.assign(mesh.points.size(), V3{0, 0, 0});
    for (const auto& t : mesh.triangles) {
        const V3 n = faceNormal(mesh, t);  // length = 2 x area: area weighting
        for (int c = 0; c < 3; ++c)
            for (int a = 0; a < 3; ++a) mesh.normals[size_t(t[size_t(c)])][size_t(a)] += n[size_t(a)];
    }
    for (auto& n : mesh.normals) {
        const double len = std::sqrt(dot(n, n));
        if (len > 0)
            for (double& x : n) x /= len;
    }
}

void subdivide(TriMesh& mesh, int levels)
{
    const bool normals = !mesh.normals.empty() && mesh.normals.size() == mesh.points.size();
    const bool uvs = !mesh.uvs.empty() && mesh.uvs.size() == mesh.points.size();
    const bool colors = !mesh.colors.empty() && mesh.colors.size() == mesh.points.size();
    if (!normals) mesh.normals.clear();
    if (!uvs) mesh.uvs.clear();
    if (!colors) mesh.colors.clear();
    if (levels > 0) {
        // The subdivided surface is triangles: the file's quads are no faces of it any more.
        mesh.faceSizes.clear();
        mesh.faceCorners.clear();
    }
    for (int l = 0; l < levels; ++l) {
        // Each triangle adds at most three midpoints.
        if (uint64_t(mesh.points.size()) + 3 * uint64_t(mesh.triangles.size()) > uint64_t(UINT32_MAX))
            throw std::invalid_argument("subdividing " + std::to_string(mesh.triangles.size()) +
                                        " triangles again would pass 2^32 - 1 vertices; subdivide fewer levels");
        // Keyed by vertex index, not position: the two sides of a UV seam get midpoints of their own.
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            const V3 pa = mesh.points[a], pb = mesh.points[b];
            mesh.points.push_back({0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])});
            if (normals) {
                const V3 na = mesh.normals[a], nb = mesh.normals[b];
                V3 n{na[0] + nb[0], na[1] + nb[1], na[2] + nb[2]};
                const double len = std::sqrt(dot(n, n));
                if (len > 0)
                    for (double& x : n) x /= len;
                mesh.normals.push_back(n);
            }
            if (uvs) {
                const auto ua = mesh.uvs[a], ub = mesh.uvs[b];
                mesh.uvs.push_back({0.5 * (ua[0] + ub[0]), 0.5 * (ua[1] + ub[1])});
            }
            if (colors) {
                const auto ca = mesh.colors[a], cb = mesh.colors[b];
                mesh.colors.push_back({0.5f * (ca[0] + cb[0]), 0.5f * (ca[1] + cb[1]), 0.5f * (ca[2] + cb[2]), 0.5f * (ca[3] + cb[3])});
            }
            const uint32_t id = uint32_t(mesh.points.size() - 1);
            mid.emplace(key, id);
            return id;
        };
        std::vector<TriMesh::Triangle> tris;
        tris.reserve(mesh.triangles.size() * 4);
        for (const auto& t : mesh.triangles) {
            const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
            tris.push_back({t[0], ab, ca});
            tris.push_back({ab, t[1], bc});
            tris.push_back({ca, bc, t[2]});
            tris.push_back({ab, bc, ca});
        }
        mesh.triangles.swap(tris);
    }
    if (!normals) computeNormals(mesh);
}

PositionGroups groupByPosition(const TriMesh& mesh)
{
    // Keyed by the bits of the three coordinates: "one position" means exactly one, as the test of
    // the displacement asks for (gap 0).  A file writes a shared vertex once (OBJ v, PLY vertex), so its
    // copies at seams are bit-identical after reading.
    struct Key {
        uint64_t b[3];
        bool operator==(const Key& o) const { return b[0] == o.b[0] && b[1] == o.b[1] && b[2] == o.b[2]; }
    };
    struct Hash {
        size_t operator()(const Key& k) const
        {
            uint64_t h = 0x9e3779b97f4a7c15ull;
            for (uint64_t w : k.b) {
                h = (h ^ w) * 0xff51afd7ed558ccdull;
                h ^= h >> 32;
            }
            return size_t(h);
        }
    };
    PositionGroups g;
    g.groupOf.resize(mesh.points.size());
    std::unordered_map<Key, uint32_t, Hash> index;
    index.reserve(mesh.points.size());
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        Key k{};
        for (int a = 0; a < 3; ++a) {
            const double x = mesh.points[i][size_t(a)] == 0 ? 0.0 : mesh.points[i][size_t(a)];  // -0 is +0
            std::memcpy(&k.b[a], &x, 8);
        }
        auto [it, fresh] = index.emplace(k, uint32_t(g.positions.size()));
        if (fresh) g.positions.push_back(mesh.points[i]);
        g.groupOf[i] = it->second;
    }
    return g;
}

std::vector<V3> positionNormals(const TriMesh& mesh, const PositionGroups& groups, const std::vector<V3>* positions)
{
    const std::vector<V3>& pos = positions ? *positions : groups.positions;
    std::vector<V3> n(pos.size(), V3{0, 0, 0});
    // Serial, in triangle order: the sums (so the normals) are the same for any thread count.
    for (const auto& t : mesh.triangles) {
        const uint32_t g[3] = {groups.groupOf[t[0]], groups.groupOf[t[1]], groups.groupOf[t[2]]};
        const V3 p[3] = {pos[g[0]], pos[g[1]], pos[g[2]]};
        V3 fn = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        const double len = std::sqrt(dot(fn, fn));
        if (!(len > 0) || !std::isfinite(len)) continue;  // degenerate: no direction to give
        for (double& x : fn) x /= len;
        for (int c = 0; c < 3; ++c) {
            const V3 a = sub(p[(c + 1) % 3], p[c]), b = sub(p[(c + 2) % 3], p[c]);
            const V3 axb = cross(a, b);
            // atan2 of |a x b| and a.b: accurate for angles near 0 and pi, where acos is not.
            const double angle = std::atan2(std::sqrt(dot(axb, axb)), dot(a, b));
            for (int k = 0; k < 3; ++k) n[g[c]][size_t(k)] += angle * fn[size_t(k)];
        }
    }
    for (auto& v : n) {
        const double len = std::sqrt(dot(v, v));
        if (len > 0 && std::isfinite(len))
            for (double& x : v) x /= len;
        else
            v = {0, 0, 0};
    }
    return n;
}

void displacementAt(const Displacement& disp, const noise::Fractal& fractal, const double* xyz, size_t count, double* out)
{
    // Fixed chunks: each point's value is independent of the others, the chunk only sets the work
    // per task.  atPoints gives at()'s values (the fractal's double sum) through the batch path.
    static_assert(sizeof(std::array<double, 3>) == 3 * sizeof(double), "xyz is read as packed points");
    constexpr size_t kChunk = 4096;
    const size_t chunks = (count + kChunk - 1) / kChunk;
    const auto* points = reinterpret_cast<const std::array<double, 3>*>(xyz);
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
        const size_t i0 = c * kChunk, n = std::min(kChunk, count - i0);
        disp.atPoints(points + i0, n, fractal, out + i0);
    });
}

std::vector<double> displaceVertices(TriMesh& mesh, const Displacement& disp, VertexDisplaceStats* stats, bool keepHardEdges)
{
    const PositionGroups groups = groupByPosition(mesh);
    const std::vector<V3> normals = positionNormals(mesh, groups);
    const noise::Fractal f = disp.makeFractal();
    std::vector<double> d(groups.size());
    const auto t0 = std::chrono::steady_clock::now();
    displacementAt(disp, f, groups.positions.empty() ? nullptr : groups.positions[0].data(), groups.size(), d.data());
    const auto t1 = std::chrono::steady_clock::now();
    std::vector<V3> moved = groups.positions;
    for (size_t g = 0; g < moved.size(); ++g)
        for (int a = 0; a < 3; ++a) moved[g][size_t(a)] += d[g] * normals[g][size_t(a)];
    // Hard positions: the input's vertices there have normals that differ (compared before the
    // input's normals are replaced below).
    std::vector<char> hard;
    if (keepHardEdges && mesh.normals.size() == mesh.points.size()) {
        hard.assign(groups.size(), 0);
        std::vector<uint32_t> first(groups.size(), UINT32_MAX);
        for (size_t i = 0; i < mesh.points.size(); ++i) {
            uint32_t& f0 = first[groups.groupOf[i]];
            if (f0 == UINT32_MAX) f0 = uint32_t(i);
            else if (mesh.normals[i] != mesh.normals[f0]) hard[groups.groupOf[i]] = 1;
        }
    }
    // Smooth normals of the moved surface, one per position, given to every vertex there.
    const std::vector<V3> after = positionNormals(mesh, groups, &moved);
    std::vector<V3> own;  // at hard positions: over the triangles of each vertex alone
    if (std::find(hard.begin(), hard.end(), 1) != hard.end()) {
        PositionGroups byVertex;  // every vertex its own group
        byVertex.groupOf.resize(mesh.points.size());
        byVertex.positions.resize(mesh.points.size());
        for (size_t i = 0; i < mesh.points.size(); ++i) {
            byVertex.groupOf[i] = uint32_t(i);
            byVertex.positions[i] = moved[groups.groupOf[i]];
        }
        own = positionNormals(mesh, byVertex);
    }
    mesh.normals.resize(mesh.points.size());
    std::vector<double> perVertex(mesh.points.size());
    for (size_t i = 0; i < mesh.points.size(); ++i) {
        const uint32_t g = groups.groupOf[i];
        mesh.points[i] = moved[g];
        mesh.normals[i] = !own.empty() && hard[g] && own[i] != V3{0, 0, 0} ? own[i] : after[g];
        perVertex[i] = d[g];
    }
    if (stats) {
        stats->positions = groups.size();
        stats->dMin = d.empty() ? 0 : *std::min_element(d.begin(), d.end());
        stats->dMax = d.empty() ? 0 : *std::max_element(d.begin(), d.end());
        stats->noiseSeconds = std::chrono::duration<double>(t1 - t0).count();
    }
    return perVertex;
}

UpAxis conventionalUpAxis(const std::string& path)
{
    const size_t dot = path.rfind('.'), slash = path.rfind('/');
    std::string e = dot == std::string::npos || (slash != std::string::npos && dot < slash) ? "" : path.substr(dot);
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e == ".obj" || e == ".gltf" || e == ".glb" || e == ".fbx" ? UpAxis::Y : UpAxis::Z;
}

void toSceneFrame(TriMesh& mesh, UpAxis up)
{
    if (up == UpAxis::Z) return;
    // File (x, y, z), y up, -z forward  ->  scene (x, -z, y).
    auto f = [](V3& v) { v = {v[0], -v[2], v[1]}; };
    for (auto& p : mesh.points) f(p);
    for (auto& n : mesh.normals) f(n);
}

void fromSceneFrame(TriMesh& mesh, UpAxis up)
{
    if (up == UpAxis::Z) return;
    auto f = [](V3& v) { v = {v[0], v[2], -v[1]}; };
    for (auto& p : mesh.points) f(p);
    for (auto& n : mesh.normals) f(n);
}

uint64_t countFoldOvers(const TriMesh& before, const TriMesh& after)
{
    if (before.triangles.size() != after.triangles.size())
        throw std::invalid_argument("countFoldOvers: the meshes have different triangles");
    uint64_t flips = 0;
    for (size_t i = 0; i < before.triangles.size(); ++i)
        if (dot(faceNormal(before, before.triangles[i]), faceNormal(after, after.triangles[i])) < 0) ++flips;
    return flips;
}

uint64_t countNonManifoldEdges(const TriMesh& mesh)
{
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (const auto& t : mesh.triangles)
        for (int c = 0; c < 3; ++c) ++uses[std::minmax(t[size_t(c)], t[size_t((c + 1) % 3)])];
    uint64_t bad = 0;
    for (const auto& [edge, n] : uses) bad += n != 2;
    return bad;
}

namespace {

void gradientRange(const openvdb::FloatGrid& grid, double band, double& lo, double& hi)
{
    auto grad = openvdb::tools::gradient(grid);
    auto acc = grad->getConstAccessor();
    lo = std::numeric_limits<double>::max();
    hi = 0;
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (std::fabs(*it) > band) continue;
        const double g = acc.getValue(it.getCoord()).length();
        lo = std::min(lo, g);
        hi = std::max(hi, g);
    }
    if (hi == 0) lo = 0;
}

}  // namespace

VolumeDisplaceResult displaceThroughVolume(const TriMesh& mesh, const Displacement& disp, double voxelSize,
                                           const std::string& vdbOut)
{
    if (!(voxelSize > 0) || !std::isfinite(voxelSize)) throw std::invalid_argument("voxel size must be finite and > 0");
    openvdb::initialize();
    VolumeDisplaceResult r;
    // The band must hold the moved surface: |d| <= amplitude (normalised fBm), plus 3 voxels.
    r.halfWidth = int(std::ceil(std::fabs(disp.amplitude) / voxelSize)) + 3;
    if (r.halfWidth > 96)
        throw std::invalid_argument("amplitude " + std::to_string(disp.amplitude) + " is " + std::to_string(r.halfWidth - 3) +
                                    " voxels of size " + std::to_string(voxelSize) +
                                    "; use a voxel size of at least amplitude / 90 for the volume path");
    auto xform = openvdb::math::Transform::createLinearTransform(voxelSize);
    std::vector<openvdb::Vec3s> pts;
    std::vector<openvdb::Vec3I> tris;
    pts.reserve(mesh.points.size());
    for (const auto& p : mesh.points) pts.emplace_back(float(p[0]), float(p[1]), float(p[2]));
    for (const auto& t : mesh.triangles) tris.emplace_back(openvdb::Index32(t[0]), openvdb::Index32(t[1]), openvdb::Index32(t[2]));
    auto grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, pts, tris, float(r.halfWidth));
    // phi'(x) = phi(x) - d(x): outward normals, so a positive d pushes the surface out.
    const noise::Fractal f = disp.makeFractal();
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        // One batch call per leaf (at()'s values, exactly).
        std::array<double, 3> xyz[openvdb::FloatTree::LeafNodeType::SIZE];
        double d[openvdb::FloatTree::LeafNodeType::SIZE];
        size_t n = 0;
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Vec3d w = grid->indexToWorld(it.getCoord());
            xyz[n++] = {w.x(), w.y(), w.z()};
        }
        disp.atPoints(xyz, n, f, d);
        n = 0;
        for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(float(*it - d[n++]));
    });
    const double inner = (r.halfWidth - 2) * voxelSize;
    gradientRange(*grid, inner, r.gradMinBefore, r.gradMaxBefore);
    auto rebuilt = openvdb::tools::levelSetRebuild(*grid, 0.0f, 3.0f);
    rebuilt->setName("surface");
    rebuilt->setGridClass(openvdb::GRID_LEVEL_SET);
    gradientRange(*rebuilt, 1.0 * voxelSize, r.gradMinAfter, r.gradMaxAfter);
    r.activeVoxels = rebuilt->activeVoxelCount();

    std::vector<openvdb::Vec3s> outPts;
    std::vector<openvdb::Vec3I> outTris;
    std::vector<openvdb::Vec4I> outQuads;
    openvdb::tools::volumeToMesh(*rebuilt, outPts, outTris, outQuads, 0.0);
    for (const auto& p : outPts) r.mesh.points.push_back({p.x(), p.y(), p.z()});
    // volumeToMesh winds faces for a level set's outward normal when read as (0, 2, 1)... keep
    // the orientation consistent with the input by checking the signed volume afterwards.
    for (const auto& t : outTris) r.mesh.triangles.push_back({t[0], t[1], t[2]});
    for (const auto& q : outQuads) {
        r.mesh.triangles.push_back({q[0], q[1], q[2]});
        r.mesh.triangles.push_back({q[0], q[2], q[3]});
    }
    double signedVolume = 0;
    for (const auto& t : r.mesh.triangles)
        signedVolume += dot(r.mesh.points[size_t(t[0])], cross(r.mesh.points[size_t(t[1])], r.mesh.points[size_t(t[2])]));
    if (signedVolume < 0)
        for (auto& t : r.mesh.triangles) std::swap(t[1], t[2]);
    computeNormals(r.mesh);

    if (!vdbOut.empty()) {
        auto fog = rebuilt->deepCopy();
        openvdb::tools::sdfToFogVolume(*fog);
        fog->setName("density");
        writeGridsAtomically(vdbOut, {rebuilt, fog});
    }
    return r;
}

struct DisplacementVolume::Impl {
    openvdb::FloatGrid::Ptr grid;
};

DisplacementVolume::DisplacementVolume(const Displacement& disp, const std::array<double, 3>& lo,
                                       const std::array<double, 3>& hi, double voxelSize)
    : mImpl(std::make_shared<Impl>())
{
    if (!(voxelSize > 0) || !std::isfinite(voxelSize)) throw std::invalid_argument("voxel size must be finite and > 0");
    openvdb::initialize();
    int64_t i0[3], i1[3];
    for (int a = 0; a < 3; ++a) {
        i0[a] = int64_t(std::floor(lo[size_t(a)] / voxelSize)) - 1;
        i1[a] = int64_t(std::ceil(hi[size_t(a)] / voxelSize)) + 1;
    }
    const double count = double(i1[0] - i0[0] + 1) * double(i1[1] - i0[1] + 1) * double(i1[2] - i0[2] + 1);
    if (count > 2e8) throw std::invalid_argument("displacement grid of " + std::to_string(count) + " voxels is too large; use a larger voxel");
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("displacement");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxelSize));
    const noise::Fractal f = disp.makeFractal();
    // One slab of x per task, each with its own tree; merged in x order (disjoint leaves).
    const int64_t nx = i1[0] - i0[0] + 1;
    std::vector<openvdb::FloatTree::Ptr> slabs(static_cast<size_t>(nx));
    tbb::parallel_for(int64_t(0), nx, [&](int64_t s) {
        auto tree = std::make_shared<openvdb::FloatTree>(0.0f);
        openvdb::tree::ValueAccessor<openvdb::FloatTree> acc(*tree);
        const int64_t x = i0[0] + s;
        // One batch call per row of z (at()'s values, exactly).
        const size_t nz = size_t(i1[2] - i0[2] + 1);
        std::vector<std::array<double, 3>> xyz(nz);
        std::vector<double> d(nz);
        for (int64_t y = i0[1]; y <= i1[1]; ++y) {
            for (size_t k = 0; k < nz; ++k)
                xyz[k] = {double(x) * voxelSize, double(y) * voxelSize, double(i0[2] + int64_t(k)) * voxelSize};
            disp.atPoints(xyz.data(), nz, f, d.data());
            for (size_t k = 0; k < nz; ++k)
                acc.setValueOn(openvdb::Coord(int(x), int(y), int(i0[2] + int64_t(k))), float(d[k]));
        }
        slabs[size_t(s)] = tree;
    });
    for (auto& t : slabs) grid->tree().merge(*t, openvdb::MERGE_ACTIVE_STATES);
    mImpl->grid = grid;
}

double DisplacementVolume::sample(const std::array<double, 3>& p) const
{
    double out;
    sample(p.data(), 1, &out);
    return out;
}

void DisplacementVolume::sample(const double* xyz, size_t count, double* out) const
{
    // One sampler per chunk of points: its value accessor caches the path to the last leaf, which
    // neighbouring points (a mesh's vertex order) mostly share.
    using Sampler = openvdb::tools::GridSampler<openvdb::tree::ValueAccessor<const openvdb::FloatTree>, openvdb::tools::BoxSampler>;
    const openvdb::FloatGrid& grid = *mImpl->grid;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 1024), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(grid.tree());
        const Sampler sampler(acc, grid.transform());
        for (size_t i = r.begin(); i != r.end(); ++i)
            out[i] = sampler.wsSample(openvdb::Vec3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]));
    });
}

double DisplacementVolume::voxelSize() const { return mImpl->grid->voxelSize()[0]; }
uint64_t DisplacementVolume::voxels() const { return mImpl->grid->activeVoxelCount(); }

void DisplacementVolume::write(const std::string& path) const
{
    writeGridsAtomically(path, {mImpl->grid});
}

void writeDisplacementMap(const Displacement& dispIn, double extent, int width, int height, bool tileable,
                          const std::string& exrPath)
{
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        throw std::invalid_argument("map size must be 1 to 16384 pixels per side");
    if (!(extent > 0) || !std::isfinite(extent)) throw std::invalid_argument("map extent must be finite and > 0");
    Displacement disp = dispIn;
    if (tileable) {
        const double k = extent * disp.frequency;
        if (k != std::floor(k) || k < 1)
            throw std::invalid_argument("a tileable map needs extent x frequency to be a whole number of lattice units, got " +
                                        std::to_string(k) + "; change the extent or the frequency");
        const noise::VariantInfo& info = noise::variantInfo(disp.noise.variant);
        if (!info.periodic)
            throw std::invalid_argument(std::string("noise '") + info.name +
                                        "' takes no period; a tileable map needs modified or value-* noise");
        disp.noise.period[0] = disp.noise.period[1] = uint64_t(k);
        // The offset must not break the period: a shift of a periodic function keeps its period.
    }
    const noise::Fractal f = disp.makeFractal();
    std::vector<float> px(size_t(width) * size_t(height));
    tbb::parallel_for(0, height, [&](int j) {
        for (int i = 0; i < width; ++i) {
            const V3 p = {(i + 0.5) * extent / width, (height - 1 - j + 0.5) * extent / height, 0.0};
            px[size_t(j) * size_t(width) + size_t(i)] = float(disp.at(p, f));
        }
    });
    Imf::Header header(width, height);
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    MemoryOStream stream(exrPath);
    try {
        Imf::OutputFile out(stream, header);
        Imf::FrameBuffer fb;
        fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data()), sizeof(float), sizeof(float) * size_t(width)));
        out.setFrameBuffer(fb);
        out.writePixels(height);
    } catch (const std::exception& e) {  // Iex::BaseExc is a std::exception
        throw io::IoError(io::fileMessage(exrPath, std::string("cannot encode the EXR map: ") + e.what()));
    }
    io::writeFileAtomically(exrPath, stream.bytes());
}

}  // namespace voxnoise::volumes
