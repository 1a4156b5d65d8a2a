/// @file displace.h  Displacement by fractal noise: mesh vertices along normals, through a level set
/// for large amplitudes, and tileable float displacement maps.
///
/// The displacement at a world point p is  d(p) = amplitude * fractal(q),  with noise coordinates
///     q = p * frequency + offset            (3D), and
///     q_w = evolution * time + offset_w     (4D, when animated),
/// the mapping of the cloud scenes (scene.h), so that a displaced mesh, a displacement VDB and a
/// cloud of the same scene see the same noise.
#pragma once

#include <voxnoise/io/mesh.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/volumes/scene.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::volumes {

/// The project's one triangle mesh (io/mesh.h: io::readMesh and io::writeMesh read and write it).
using TriMesh = io::Mesh;

/// The noise a displacement samples.
struct Displacement {
    noise::NoiseSpec noise;
    noise::FractalSpec fractal;
    double frequency = 1.0;
    std::array<double, 4> offset{};
    double amplitude = 0.1;  ///< world units
    bool animated = false;   ///< 4D noise with w = evolution * time
    double w = 0.0;          ///< the fourth coordinate when animated (before offset_w)

    /// From a scene's noise, fractal, frequency and seed offset; @a frame selects the time when the
    /// scene is animated.  The band limit is off (vertices are no regular grid).
    static Displacement fromScene(const Scene& scene, double amplitude, int frame);

    /// d(p) in world units.
    double at(const std::array<double, 3>& p, const noise::Fractal& fractal) const;
    /// at() of the n points @a p into out[i], through the batch point path (the same values).
    void atPoints(const std::array<double, 3>* p, size_t n, const noise::Fractal& fractal, double* out) const;
    /// The evaluator for at(); build once, share across threads (it is read-only).
    noise::Fractal makeFractal() const;
};

/// Area-weighted vertex normals (unit; zero for isolated points).
void computeNormals(TriMesh& mesh);

/// Split every triangle into four (midpoint subdivision), @a levels times.  UVs and the file's
/// normals are interpolated (so a seam stays a seam); without normals they are computed.
/// Throws std::invalid_argument when the result would pass 2^32 - 1 vertices.
void subdivide(TriMesh& mesh, int levels);

/// Vertices grouped by position: vertices whose coordinates are bit-identical (-0 = +0) are one
/// point, whatever their UVs or normals (io::readMesh keeps a UV seam or a hard edge as two
/// vertices at one position).  Groups are numbered in the order of their first vertex.
struct PositionGroups {
    std::vector<uint32_t> groupOf;             ///< group of each vertex
    std::vector<std::array<double, 3>> positions;  ///< the position of each group
    size_t size() const { return positions.size(); }
};
PositionGroups groupByPosition(const TriMesh& mesh);

/// Unit normal of each position group: the mean of the normals of all triangles around the
/// position, weighted by the triangle's angle at that corner (Thuermer and Wuethrich, "Computing
/// vertex normals from polygonal facets", JGT 1998; Blender's default, its manual on the Weighted
/// Normal modifier: "Corner Angle ... the method Blender uses by default").  Unlike an area
/// weighting it does not change when a face is split into more triangles.  Zero for a position
/// that no non-degenerate triangle uses.  @a positions replaces groups.positions when given.
std::vector<std::array<double, 3>> positionNormals(const TriMesh& mesh, const PositionGroups& groups,
                                                   const std::vector<std::array<double, 3>>* positions = nullptr);

/// What displaceVertices did.
struct VertexDisplaceStats {
    uint64_t positions = 0;        ///< distinct positions moved (each once)
    double dMin = 0, dMax = 0;     ///< range of d over the positions, world units
    double noiseSeconds = 0;       ///< wall time of the noise evaluation alone
};

/// d(p) at @a count points (x, y, z interleaved) into @a out, through the batch point path
/// (Displacement::atPoints, in parallel chunks of fixed size, so any thread count gives the same
/// bits): out[i] = at(p_i), bit for bit.
void displacementAt(const Displacement& disp, const noise::Fractal& fractal, const double* xyz, size_t count,
                    double* out);

/// Move every position along its normal by d(p) at its original position.  Vertices that share a
/// position (groupByPosition) get one displacement along one normal (positionNormals), so no UV
/// seam or hard edge opens.  The file's normals are not used for the direction (they differ
/// across a hard edge); afterwards every vertex gets the angle-weighted normal of its position on
/// the moved surface (smooth shading; a hard edge of the input is smoothed).  With
/// @a keepHardEdges, a position where the input's vertices had different normals (a hard edge, a
/// flat-shaded face) gives each of its vertices the corner-angle mean over the triangles that use
/// that vertex only, so the edge stays hard (the smoothing groups are the file's).  UVs, faces and
/// the vertex count stay.  Returns the displacements (world units), one per vertex, in vertex order.
std::vector<double> displaceVertices(TriMesh& mesh, const Displacement& disp, VertexDisplaceStats* stats = nullptr,
                                     bool keepHardEdges = false);

/// Which axis of a mesh file points up.  The scenes, the noise and `render` are Z-up; a Y-up file
/// point (x, y, z) is the scene point (x, -z, y): the inverse of Blender's OBJ export (forward -Z,
/// up Y), which writes a Blender point (x, y, z) as (x, z, -y).
enum class UpAxis { Y, Z };
/// The convention of the format: Y for .obj (Blender's OBJ exporter default, as most tools'),
/// .gltf and .glb (the glTF specification) and .fbx; Z for .ply, .stl (Blender's PLY and STL
/// exporters default to up Z) and anything else.
UpAxis conventionalUpAxis(const std::string& path);
/// Points and normals from the file's frame into the scene's Z-up frame, and back.  Exact (axis
/// swaps and sign changes only): fromSceneFrame(toSceneFrame(m)) gives m's bits.
void toSceneFrame(TriMesh& mesh, UpAxis up);
void fromSceneFrame(TriMesh& mesh, UpAxis up);

/// Triangles whose normal points against its normal before displacement (dot < 0): fold-overs.
uint64_t countFoldOvers(const TriMesh& before, const TriMesh& after);

/// Edges used by other than exactly two triangles (0 for a closed, manifold mesh).
uint64_t countNonManifoldEdges(const TriMesh& mesh);

/// The volume path for large amplitudes: mesh -> signed distance (meshToLevelSet), minus d(p) at
/// every voxel, rebuilt into a true distance field (levelSetRebuild), -> mesh (volumeToMesh).
struct VolumeDisplaceResult {
    TriMesh mesh;                         ///< triangulated iso-surface
    double gradMinBefore = 0, gradMaxBefore = 0;  ///< |grad phi| over the inner band, before the rebuild
    double gradMinAfter = 0, gradMaxAfter = 0;    ///< and after it (a distance field has 1)
    uint64_t activeVoxels = 0;
    int halfWidth = 0;                    ///< narrow band half width used, in voxels
};
/// @param voxelSize  world size of a voxel of the level set
/// @param vdbOut     if not empty, the rebuilt level set (grid "surface") and a fog volume ("density",
///                   1 inside, ramped over one voxel) are written there, atomically
VolumeDisplaceResult displaceThroughVolume(const TriMesh& mesh, const Displacement& disp, double voxelSize,
                                           const std::string& vdbOut);

/// A displacement grid: d(p) stored at the voxel centres of a box (every voxel active), sampled
/// trilinearly (openvdb::tools::BoxSampler) -- what a renderer reading the VDB would see.
class DisplacementVolume {
public:
    /// Fills the voxels whose centres lie in [lo - voxel, hi + voxel] (so the box's points have all
    /// eight neighbours), in parallel, with the values of Displacement::at.
    DisplacementVolume(const Displacement& disp, const std::array<double, 3>& lo, const std::array<double, 3>& hi,
                       double voxelSize);
    double sample(const std::array<double, 3>& p) const;
    /// The same at @a count points (x, y, z interleaved), in parallel, into @a out.
    void sample(const double* xyz, size_t count, double* out) const;
    double voxelSize() const;
    uint64_t voxels() const;
    /// Write as grid "displacement" (fog class, world transform = voxel size), atomically.
    void write(const std::string& path) const;

private:
    struct Impl;
    std::shared_ptr<Impl> mImpl;
};

/// A 32-bit float EXR displacement map (channel "Y", value d in world units) over the planar domain
/// [0, extent]^2 of the xy plane at z = 0, @a width x @a height pixels, pixel (i, j) at its centre.
/// With @a tileable, the noise is periodic with @a extent * frequency lattice units on x and y, which
/// must then be a whole number (throws std::invalid_argument otherwise): the map tiles seamlessly.
void writeDisplacementMap(const Displacement& disp, double extent, int width, int height, bool tileable,
                          const std::string& exrPath);

}  // namespace voxnoise::volumes
