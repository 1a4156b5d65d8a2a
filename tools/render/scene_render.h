/// @file scene_render.h  Offscreen VTK pictures: volume renders of fog grids and shaded meshes.
#pragma once

#include <voxnoise/io/mesh.h>
#include <voxnoise/volumes/light.h>

#include <cstdint>
#include <string>

class vtkRenderWindow;

namespace voxnoise::render {

/// The window's pixels (rendered already) as a PNG at @a pngPath, through io::writePng: VTK never
/// writes the file, so a failure is an io::IoError naming it and its cause, and nothing partial
/// is left.
void writeWindowPng(vtkRenderWindow* win, const std::string& pngPath);

struct View {
    int width = 960, height = 720;
    double azimuth = 35, elevation = 20;  ///< degrees; Z is up
    double distance = 0;                  ///< world units from the centre; 0 = 3.4 x the bounding radius
};

struct VolumeRenderStats {
    int stride = 1;
    uint64_t activeVoxels = 0;
    float maxValue = 0;
    volumes::LightBakeStats bake;  ///< a lit render's bake
};

/// A lit render: the sun's transmittance baked through the cloud (volumes/light.h), each sample
/// coloured sky ambient + sun colour x transmittance; optionally the baked grid written as `light`.
struct Lighting {
    volumes::SunLight sun;
    std::string lightGridPath;  ///< "" = not written
};

/// Volume-render grid @a grid of @a vdbPath into @a pngPath (written atomically) with a cloud
/// transfer function (white, opacity rising with density), shading and a sky background.  Grids
/// with more than @a maxVoxels voxels in their active box are box-filtered down first.
/// With @a lighting, the cloud is lit (Lighting) instead of the flat white-to-grey of density.
VolumeRenderStats renderVolume(const std::string& vdbPath, const std::string& grid, const std::string& pngPath,
                               const View& view, uint64_t maxVoxels, const Lighting* lighting = nullptr);

/// Render a shaded mesh (as io::readMesh read it: .obj, .ply, .stl, ...) into @a pngPath; with its
/// own normals when it has them, else with normals made by VTK (hard edges above 50 degrees).
void renderMesh(const io::Mesh& mesh, const std::string& pngPath, const View& view);

}  // namespace voxnoise::render
