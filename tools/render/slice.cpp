/// @file slice.cpp  Slices to EXR (exact values) and PNG (colour map, colour bar, world axes).
#include "slice.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_io.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <vtkColorTransferFunction.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkSmartPointer.h>
#include <vtkTextProperty.h>
#include <vtkTextRenderer.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace voxnoise::render {

namespace {

using SliceData = volumes::GridSlice;

/// The exception text of a library, cut to one printable line.
std::string firstLine(const char* what)
{
    std::string t;
    for (const char* c = what; *c && *c != '\n' && t.size() < 200; ++c) t += (unsigned char)*c >= 0x20 ? *c : '?';
    return t;
}

void writeExr(const SliceData& s, const std::string& path)
{
    Imf::Header header(Imath::Box2i(Imath::V2i(s.originX, s.originY),
                                    Imath::V2i(s.originX + s.width - 1, s.originY + s.height - 1)),
                       Imath::Box2i(Imath::V2i(s.originX, s.originY),
                                    Imath::V2i(s.originX + s.width - 1, s.originY + s.height - 1)));
    header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
    // OpenEXR writes by name: into the AtomicFile's temporary (same extension), then commit().
    io::AtomicFile file(path, /*keepExtension=*/true);
    try {
        Imf::OutputFile out(file.tempPath().c_str(), header);
        Imf::FrameBuffer fb;
        // The frame buffer base is addressed by absolute data-window coordinates.
        const char* base = reinterpret_cast<const char*>(s.values.data()) -
                           (ptrdiff_t(s.originY) * s.width + s.originX) * ptrdiff_t(sizeof(float));
        fb.insert("Y", Imf::Slice(Imf::FLOAT, const_cast<char*>(base), sizeof(float), sizeof(float) * size_t(s.width)));
        out.setFrameBuffer(fb);
        out.writePixels(s.height);
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(path, std::string("cannot write the EXR: ") + firstLine(e.what())));
    }
    file.commit();
}

/// An RGB canvas with text drawn by VTK's FreeType renderer (no GL).
struct Canvas {
    int w, h;
    std::vector<unsigned char> rgb;
    Canvas(int width, int height) : w(width), h(height), rgb(size_t(width) * size_t(height) * 3, 255) {}
    void put(int x, int y, const double* c)
    {
        if (x < 0 || y < 0 || x >= w || y >= h) return;
        unsigned char* p = &rgb[(size_t(y) * size_t(w) + size_t(x)) * 3];
        for (int i = 0; i < 3; ++i) p[i] = (unsigned char)std::lround(std::clamp(c[i], 0.0, 1.0) * 255.0);
    }
    /// Text with its anchor at (x, y) (y down); align 0 left, 1 centre, 2 right.
    void text(const std::string& str, int x, int y, int align, int size = 13)
    {
        vtkTextRenderer* tr = vtkTextRenderer::GetInstance();
        if (!tr) return;
        vtkNew<vtkTextProperty> prop;
        prop->SetFontSize(size);
        prop->SetColor(0.1, 0.1, 0.1);
        prop->SetFontFamilyToArial();
        vtkNew<vtkImageData> img;
        int dims[2] = {0, 0};
        if (!tr->RenderString(prop, str, img, dims, 72)) return;
        int extent[6];
        img->GetExtent(extent);
        const int iw = extent[1] - extent[0] + 1, ih = extent[3] - extent[2] + 1;
        const int tw = dims[0], th = dims[1];
        const int x0 = align == 0 ? x : (align == 1 ? x - tw / 2 : x - tw), y0 = y - th / 2;
        for (int j = 0; j < std::min(ih, th); ++j)
            for (int i = 0; i < std::min(iw, tw); ++i) {
                auto* px = static_cast<unsigned char*>(img->GetScalarPointer(extent[0] + i, extent[2] + j, 0));
                const double a = px[3] / 255.0;
                const int cx = x0 + i, cy = y0 + (th - 1 - j);  // VTK images are bottom-up
                if (a <= 0 || cx < 0 || cy < 0 || cx >= w || cy >= h) continue;
                unsigned char* p = &rgb[(size_t(cy) * size_t(w) + size_t(cx)) * 3];
                for (int c = 0; c < 3; ++c) p[c] = (unsigned char)std::lround(p[c] * (1 - a) + px[c] * a);
            }
    }
};

std::string fmt(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", v);
    return buf;
}

void writePng(const SliceData& s, const SliceRequest& req)
{
    // A perceptually ordered map (dark blue -> teal -> yellow -> white), like viridis with a white top.
    vtkNew<vtkColorTransferFunction> ctf;
    const double lo = s.minValue, hi = s.maxValue > s.minValue ? s.maxValue : s.minValue + 1;
    const double stops[][4] = {{0, 0.07, 0.04, 0.25}, {0.3, 0.13, 0.37, 0.56}, {0.6, 0.2, 0.72, 0.47},
                               {0.85, 0.99, 0.9, 0.15}, {1.0, 1, 1, 1}};
    for (const auto& st : stops) ctf->AddRGBPoint(lo + st[0] * (hi - lo), st[1], st[2], st[3]);
    const int scale = std::max(1, 640 / std::max(s.width, s.height));
    const int pw = s.width * scale, ph = s.height * scale;
    const int left = 70, right = 110, top = 34, bottom = 50;
    Canvas cv(left + pw + right, top + ph + bottom);
    for (int y = 0; y < ph; ++y)
        for (int x = 0; x < pw; ++x) {
            const float v = s.values[size_t(s.height - 1 - y / scale) * size_t(s.width) + size_t(x / scale)];
            double c[3];
            ctf->GetColor(v, c);
            cv.put(left + x, top + y, c);
        }
    // Colour bar.
    const int bx = left + pw + 20, bw = 18;
    for (int y = 0; y < ph; ++y) {
        double c[3];
        ctf->GetColor(hi - (hi - lo) * y / std::max(1, ph - 1), c);
        for (int x = 0; x < bw; ++x) cv.put(bx + x, top + y, c);
    }
    const double black[3] = {0.1, 0.1, 0.1};
    for (int t = 0; t <= 4; ++t) {
        const int y = top + (ph - 1) * t / 4;
        for (int x = 0; x < 5; ++x) cv.put(bx + bw + x, y, black);
        cv.text(fmt(hi - (hi - lo) * t / 4), bx + bw + 8, y, 0);
    }
    // World coordinates of voxel centres along the two in-plane axes.
    const char names[3] = {'x', 'y', 'z'};
    for (int t = 0; t <= 4; ++t) {
        const int px = (pw - 1) * t / 4, py = (ph - 1) * t / 4;
        const double wu = s.worldOf00[s.axisU] + s.voxelSize * (double(px) / scale);
        const double wv = s.worldOf00[s.axisV] + s.voxelSize * (double(ph - 1 - py) / scale);
        for (int d = 0; d < 5; ++d) {
            cv.put(left + px, top + ph + d, black);
            cv.put(left - 1 - d, top + py, black);
        }
        cv.text(fmt(wu), left + px, top + ph + 14, 1);
        cv.text(fmt(wv), left - 8, top + py, 2);
    }
    cv.text(std::string(1, names[s.axisU]) + " (world)", left + pw / 2, top + ph + 36, 1);
    cv.text(std::string(1, names[s.axisV]), 14, top + ph / 2, 0);
    const int axis = req.axis - 'x';
    cv.text(req.grid + ", " + std::string(1, req.axis) + " = " + fmt(s.worldOf00[axis]) + " (index " + std::to_string(s.k) +
                ")",
            left + pw / 2, 16, 1, 15);

    vtkNew<vtkImageData> img;
    img->SetDimensions(cv.w, cv.h, 1);
    img->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
    for (int y = 0; y < cv.h; ++y)
        std::memcpy(img->GetScalarPointer(0, cv.h - 1 - y, 0), &cv.rgb[size_t(y) * size_t(cv.w) * 3], size_t(cv.w) * 3);
    // VTK encodes into memory; the bytes go out through an AtomicFile (every write checked).
    vtkNew<vtkPNGWriter> writer;
    writer->WriteToMemoryOn();
    writer->SetInputData(img);
    writer->Write();
    vtkUnsignedCharArray* png = writer->GetResult();
    if (writer->GetErrorCode() != 0 || !png || png->GetNumberOfValues() == 0)
        throw io::IoError(io::fileMessage(req.output, "VTK could not encode the PNG"));
    io::AtomicFile file(req.output);
    file.write(png->GetPointer(0), size_t(png->GetNumberOfValues()));
    file.commit();
}

bool endsWith(const std::string& s, const std::string& suffix)
{
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

int writeSlice(const SliceRequest& req)
{
    if (!endsWith(req.output, ".png") && !endsWith(req.output, ".exr"))
        throw io::InputError("output '" + req.output + "' must end in .png or .exr");
    volumes::SlicePosition at;
    if (req.byIndex) {
        at.kind = volumes::SlicePosition::Kind::Index;
        at.index = req.index;
    } else if (!std::isnan(req.world)) {
        at.kind = volumes::SlicePosition::Kind::World;
        at.world = req.world;
    }
    const SliceData s = volumes::readSlice(req.input, req.grid, req.axis - 'x', at);
    if (endsWith(req.output, ".exr")) writeExr(s, req.output);
    else writePng(s, req);
    return s.k;
}

}  // namespace voxnoise::render
