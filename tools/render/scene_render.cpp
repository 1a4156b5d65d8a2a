/// @file scene_render.cpp  Volume and mesh renders through VTK's OpenGL2 back-end, offscreen.
#include "scene_render.h"

#include "vdb_to_image.h"

#include <voxnoise/io/error.h>
#include <voxnoise/io/image.h>
#include <voxnoise/io/mesh.h>

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkLight.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartVolumeMapper.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace voxnoise::render {

void writeWindowPng(vtkRenderWindow* win, const std::string& pngPath)
{
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(win);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkImageData* image = grab->GetOutput();
    int dims[3] = {0, 0, 0};
    image->GetDimensions(dims);
    auto* scalars = vtkUnsignedCharArray::SafeDownCast(image->GetPointData()->GetScalars());
    if (!scalars || dims[0] < 1 || dims[1] < 1 || scalars->GetNumberOfComponents() < 3 ||
        scalars->GetNumberOfTuples() != vtkIdType(dims[0]) * dims[1])
        throw io::IoError(io::fileMessage(pngPath, "VTK returned no RGB pixels for the window (an OpenGL failure)"));
    const int comps = scalars->GetNumberOfComponents();
    const unsigned char* src = scalars->GetPointer(0);
    io::Image img;
    img.width = dims[0];
    img.height = dims[1];
    img.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
    for (int y = 0; y < img.height; ++y) {  // VTK's rows run bottom to top, PNG's top to bottom
        const unsigned char* row = src + size_t(img.height - 1 - y) * size_t(img.width) * size_t(comps);
        uint8_t* dst = img.rgba.data() + size_t(y) * size_t(img.width) * 4;
        for (int x = 0; x < img.width; ++x) {
            dst[4 * x + 0] = row[comps * x + 0];
            dst[4 * x + 1] = row[comps * x + 1];
            dst[4 * x + 2] = row[comps * x + 2];
            dst[4 * x + 3] = 255;
        }
    }
    io::writePng(pngPath, img);
}

namespace {

// The lit preview's colours (linear RGB as VTK blends them): a blue-grey sky light that reaches
// every sample, and a warm sun scaled by the transmittance; a sample in full sun is white.
constexpr double kSkyAmbient[3] = {0.30, 0.35, 0.45};
constexpr double kSunColour[3] = {0.72, 0.67, 0.57};

/// The sunlight a sample receives for the single-scattering transmittance T = exp(-tau): the
/// multiple-scattering approximation of Wrenninge, Kulla and Lundqvist ("Oz: the great and
/// volumetric", SIGGRAPH 2013 talk; Wrenninge, "Production Volume Rendering" course 2017):
/// sum over octaves i of a^i exp(-b^i tau) with a = b = 1/2, three octaves, normalised to 1 at
/// T = 1.  Light scattered more than once reaches deeper than Beer-Lambert alone, so the sunny side
/// stays bright a little way in and the shadow side is lit a little.
double sunlight(double t)
{
    return (t + 0.5 * std::sqrt(t) + 0.25 * std::sqrt(std::sqrt(t))) / 1.75;
}

void placeCamera(vtkRenderer* ren, const double* bounds, const View& view)
{
    const double c[3] = {(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2};
    const double r = 0.5 * std::sqrt(std::pow(bounds[1] - bounds[0], 2) + std::pow(bounds[3] - bounds[2], 2) +
                                     std::pow(bounds[5] - bounds[4], 2));
    const double d = view.distance > 0 ? view.distance : 3.4 * std::max(r, 1e-9);  // r / sin(15 deg): the bounding sphere fills the 30-degree view
    const double az = view.azimuth * M_PI / 180, el = view.elevation * M_PI / 180;
    vtkCamera* cam = ren->GetActiveCamera();
    cam->SetFocalPoint(c);
    // Z-up world (Blender's convention): azimuth around z from -y, elevation above the xy plane.
    cam->SetPosition(c[0] + d * std::cos(el) * std::sin(az), c[1] - d * std::cos(el) * std::cos(az),
                     c[2] + d * std::sin(el));
    cam->SetViewUp(0, 0, 1);
    cam->SetViewAngle(30);
    ren->ResetCameraClippingRange();
}

void writeWindow(vtkRenderWindow* win, const std::string& pngPath)
{
    win->Render();
    writeWindowPng(win, pngPath);
}

vtkNew<vtkRenderWindow> makeWindow(vtkRenderer* ren, const View& view)
{
    vtkNew<vtkRenderWindow> win;
    win->SetOffScreenRendering(1);
    win->SetSize(view.width, view.height);
    win->AddRenderer(ren);
    // A sky gradient behind the cloud.
    ren->GradientBackgroundOn();
    ren->SetBackground(0.36, 0.55, 0.82);
    ren->SetBackground2(0.78, 0.87, 0.97);
    return win;
}

}  // namespace

VolumeRenderStats renderVolume(const std::string& vdbPath, const std::string& grid, const std::string& pngPath,
                               const View& view, uint64_t maxVoxels, const Lighting* lighting)
{
    LightRequest request;
    if (lighting) request = LightRequest{lighting->sun, lighting->lightGridPath};
    const LoadedGrid g = loadGrid(vdbPath, grid, maxVoxels, lighting ? &request : nullptr);
    vtkNew<vtkSmartVolumeMapper> mapper;
    mapper->SetInputData(g.image);
    mapper->SetBlendModeToComposite();
    const double hi = g.maxValue > 0 ? g.maxValue : 1.0;
    vtkNew<vtkPiecewiseFunction> opacity;
    opacity->AddPoint(0.0, 0.0);
    opacity->AddPoint(0.02 * hi, 0.0);
    opacity->AddPoint(hi, 0.6);
    vtkNew<vtkColorTransferFunction> color;
    vtkNew<vtkVolumeProperty> prop;
    if (g.lit) {
        // Component 0 (transmittance T) through the colour function, component 1 (density)
        // through the opacity function: colour = sky ambient + sun colour x T, linear in T.
        prop->IndependentComponentsOff();
        for (int i = 0; i <= 32; ++i) {
            const double t = i / 32.0, sl = sunlight(t);
            color->AddRGBPoint(t, std::min(1.0, kSkyAmbient[0] + kSunColour[0] * sl), std::min(1.0, kSkyAmbient[1] + kSunColour[1] * sl),
                               std::min(1.0, kSkyAmbient[2] + kSunColour[2] * sl));
        }
    } else {
        color->AddRGBPoint(0.0, 0.80, 0.84, 0.90);
        color->AddRGBPoint(hi, 1.0, 1.0, 1.0);
    }
    prop->SetScalarOpacity(opacity);
    prop->SetColor(color);
    prop->SetInterpolationTypeToLinear();
    prop->ShadeOff();  // measured: gradient shading on llvmpipe turned the cloud grey-black; emission-absorption reads as cloud
    prop->SetAmbient(0.65);
    prop->SetDiffuse(0.55);
    prop->SetSpecular(0.05);
    // Opacity per voxel of the full-resolution grid, so a downsampled render looks the same.
    prop->SetScalarOpacityUnitDistance(g.voxelSize * 4);
    vtkNew<vtkVolume> volume;
    volume->SetMapper(mapper);
    volume->SetProperty(prop);
    vtkNew<vtkRenderer> ren;
    ren->AddVolume(volume);
    auto win = makeWindow(ren, view);
    placeCamera(ren, volume->GetBounds(), view);
    // A sun above and to the side of the camera (VTK's default headlight flattens the shading).
    vtkNew<vtkLight> sun;
    sun->SetLightTypeToSceneLight();
    double fp[3], pos[3];
    ren->GetActiveCamera()->GetFocalPoint(fp);
    ren->GetActiveCamera()->GetPosition(pos);
    sun->SetFocalPoint(fp);
    sun->SetPosition(pos[0] + (pos[1] - fp[1]), pos[1] - (pos[0] - fp[0]), pos[2] + 2 * std::fabs(pos[2] - fp[2]) + 1);
    sun->SetIntensity(1.0);
    ren->AddLight(sun);
    writeWindow(win, pngPath);
    return {g.stride, g.activeVoxels, g.maxValue, g.bake};
}

void renderMesh(const io::Mesh& mesh, const std::string& pngPath, const View& view)
{
    vtkNew<vtkPoints> points;
    points->SetDataTypeToDouble();
    points->SetNumberOfPoints(vtkIdType(mesh.points.size()));
    for (size_t i = 0; i < mesh.points.size(); ++i) points->SetPoint(vtkIdType(i), mesh.points[i].data());
    vtkNew<vtkCellArray> cells;
    cells->AllocateExact(vtkIdType(mesh.triangles.size()), vtkIdType(3 * mesh.triangles.size()));
    for (const auto& t : mesh.triangles) {
        const vtkIdType ids[3] = {vtkIdType(t[0]), vtkIdType(t[1]), vtkIdType(t[2])};
        cells->InsertNextCell(3, ids);
    }
    vtkNew<vtkPolyData> poly;
    poly->SetPoints(points);
    poly->SetPolys(cells);
    // The file's normals give its smooth shading (and its hard edges, where it splits vertices);
    // without them (or with a zero one), vtkPolyDataNormals makes them.
    bool useFileNormals = !mesh.normals.empty();
    if (useFileNormals) {
        vtkNew<vtkDoubleArray> n;
        n->SetNumberOfComponents(3);
        n->SetNumberOfTuples(vtkIdType(mesh.normals.size()));
        for (size_t i = 0; i < mesh.normals.size() && useFileNormals; ++i) {
            const auto& v = mesh.normals[i];
            const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            useFileNormals = len > 0 && std::isfinite(len);
            const double u[3] = {v[0] / len, v[1] / len, v[2] / len};
            n->SetTuple(vtkIdType(i), u);
        }
        if (useFileNormals) poly->GetPointData()->SetNormals(n);
    }
    vtkNew<vtkPolyDataNormals> normals;
    normals->SetInputData(poly);
    normals->SetFeatureAngle(50);  // keep hard edges of faceted meshes, smooth the rest
    vtkNew<vtkPolyDataMapper> mapper;
    if (useFileNormals) mapper->SetInputData(poly);
    else mapper->SetInputConnection(normals->GetOutputPort());
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(0.85, 0.78, 0.68);
    actor->GetProperty()->SetSpecular(0.2);
    vtkNew<vtkRenderer> ren;
    ren->AddActor(actor);
    auto win = makeWindow(ren, view);
    placeCamera(ren, actor->GetBounds(), view);
    writeWindow(win, pngPath);
}

}  // namespace voxnoise::render
