/// @file grid_io.h  Reading .vdb files: the one place of the project that opens a grid file for reading.
///
/// Every reader of the project (`voxnoise info`, `merge`, `render`, `slice`, the rerun check of
/// `cloud`) goes through these functions.  None of them lets OpenVDB crash the program, print to
/// the terminal or throw its own exception types: a missing, unreadable, truncated or damaged file,
/// a grid that is not there and a request outside the grid are one io::InputError (exit 2) whose
/// one-line message names the file and says what is wrong, e.g.
///   'out/x.vdb': damaged or truncated .vdb file (grid 'density': Expected to decompress ...); regenerate it
///
/// How (measured on a corpus of truncated, bit-flipped and overwritten cloud frames, see
/// grid_io.cpp): a structural check of the file written here (header, metadata, grid descriptors,
/// every stream position inside the file, the grids' metadata and transforms) refuses what OpenVDB
/// 10 would read with garbage lengths (hangs of minutes, gigabytes of allocation, gigabytes of error
/// text); what OpenVDB then reads runs in a forked child process with its output muted and its
/// memory and time bounded, because damaged leaf data still makes OpenVDB 10 segfault or abort on
/// an assertion.  VOXNOISE_DEBUG=read-in-process reads in this process instead (for fuzzing
/// OpenVDB itself and for measuring what the child protects against).  Public types hold no
/// OpenVDB type.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace voxnoise::volumes {

struct Scene;

/// One grid as the file's grid descriptors list it (no grid data read).
struct GridEntry {
    std::string name;  ///< the grid's name ("density")
    std::string type;  ///< OpenVDB's tree type name ("Tree_float_5_4_3")
    bool half = false; ///< stored as 16-bit floats
};

/// The file's structure, from the structural check alone (no grid data is decompressed).
struct VdbLayout {
    uint32_t fileVersion = 0;
    uint64_t fileBytes = 0;
    std::vector<GridEntry> grids;
    std::map<std::string, std::string> metadata;      ///< file metadata: name -> raw value bytes
    std::map<std::string, std::string> metadataTypes; ///< file metadata: name -> type name ("string", "int32")
};

/// The structural check: throws io::InputError naming @a path when it is missing, not a file,
/// unreadable, not a .vdb file, truncated or damaged in any length or position OpenVDB would trust.
VdbLayout checkVdbFile(const std::string& path);

/// "density, temperature": the names of the grids, for messages.
std::string gridNames(const VdbLayout& layout);

/// A float grid resampled to a dense array of at most maxVoxels samples, box-filtered by an integer
/// stride: what a volume renderer needs.
struct DenseVolume {
    std::array<int, 3> dims{};                  ///< samples along x, y, z
    std::vector<float> values;                  ///< sample (i, j, k) at (k * dims[1] + j) * dims[0] + i
    std::array<double, 3> origin{};             ///< world position of sample (0, 0, 0)
    double spacing = 1.0;                       ///< world distance between samples (voxelSize * stride)
    std::array<int, 3> indexMin{}, indexMax{};  ///< active index bounding box (inclusive) of the full grid
    double voxelSize = 1.0;                     ///< world size of one full-resolution voxel
    int stride = 1;                             ///< the box filter's width in voxels
    float minValue = 0, maxValue = 0;           ///< over the active voxels
    uint64_t activeVoxels = 0;
};

/// Reads float grid @a grid of @a path; of a Vec3s grid (velocity) "NAME" reads its length and
/// "NAME.x", "NAME.y", "NAME.z" one component.  InputError when the file is bad, the grid missing
/// (the message lists the grids the file has), neither float nor Vec3s, or without active voxels.
DenseVolume readDenseVolume(const std::string& path, const std::string& grid, uint64_t maxVoxels);

/// Where an axis-aligned slice is cut.
struct SlicePosition {
    enum class Kind { Middle, Index, World };
    Kind kind = Kind::Middle;  ///< Middle: the middle of the active voxels along the axis
    int index = 0;             ///< Kind::Index: index coordinate K
    double world = 0;          ///< Kind::World: world coordinate, rounded to the nearest voxel centre
};

/// An axis-aligned slice of a float grid over the grid's active bounding box.
struct GridSlice {
    int axis = 2;                    ///< 0 x, 1 y, 2 z: the axis the slice is normal to
    int axisU = 0, axisV = 1;        ///< the grid axes along pixel x and pixel y
    int k = 0;                       ///< the index coordinate of the slice along @a axis
    int width = 0, height = 0;       ///< pixels
    int originX = 0, originY = 0;    ///< index of pixel (0, 0) on axisU and axisV
    double voxelSize = 1;
    std::array<double, 3> worldOf00{};  ///< world position of pixel (0, 0)'s voxel centre
    std::vector<float> values;       ///< row-major, pixel (x, y) at y * width + x
    float minValue = 0, maxValue = 0;
};

/// Cuts grid @a grid of @a path (as readDenseVolume reads it) normal to @a axis (0, 1, 2).  InputError as readDenseVolume,
/// and when the position lies outside the active voxels (the message states the valid range).
GridSlice readSlice(const std::string& path, const std::string& grid, int axis, const SlicePosition& at);

/// `voxnoise info`: grids, class, bounding boxes, voxel size, active voxels, memory, value
/// range and metadata of a .vdb file.  InputError when it cannot be read.
void describeVdb(const std::string& file, std::ostream& out);

/// The scene JSON stored in a voxnoise .vdb file ("" when it has none).  InputError as above.
std::string sceneOfVdb(const std::string& file);

/// True when @a file is a readable .vdb written by voxnoise for this scene (same full scene
/// JSON) and this frame: a rerun skips it.  A missing or damaged file is false (redo it).
bool frameComplete(const std::string& file, const Scene& scene, int frame);

/// Why writing @a file for @a scene would destroy another scene's output: "" where @a file is
/// absent, cut short in its header (a damaged frame: redone) or holds a frame of this very scene;
/// else a message that names the file, the first scene key that differs (or that voxnoise did not
/// write the file) and --force.
std::string otherSceneInFile(const std::string& file, const Scene& scene);

}  // namespace voxnoise::volumes
