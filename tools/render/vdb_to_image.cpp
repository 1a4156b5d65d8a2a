/// @file vdb_to_image.cpp  Reading a VDB float grid into a (possibly downsampled) vtkImageData.
#include "vdb_to_image.h"

#include <openvdb/openvdb.h>

#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>

#include <cmath>
#include <stdexcept>

namespace voxnoise::render {

LoadedGrid loadGrid(const std::string& path, const std::string& gridName, uint64_t maxVoxels)
{
    openvdb::initialize();
    openvdb::io::File file(path);
    try {
        file.open();
    } catch (const std::exception& e) {
        throw std::runtime_error("cannot read '" + path + "': " + e.what());
    }
    openvdb::GridBase::Ptr base;
    std::string names;
    for (auto it = file.beginName(); it != file.endName(); ++it) names += (names.empty() ? "" : ", ") + it.gridName();
    if (!file.hasGrid(gridName)) {
        file.close();
        throw std::runtime_error("'" + path + "' has no grid named '" + gridName + "' (it has: " + names +
                                 "); choose one with --grid");
    }
    base = file.readGrid(gridName);
    file.close();
    auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!grid) throw std::runtime_error("grid '" + gridName + "' of '" + path + "' is not a float grid");

    LoadedGrid out;
    out.voxelSize = grid->voxelSize()[0];
    const openvdb::CoordBBox bbox = grid->evalActiveVoxelBoundingBox();
    out.activeVoxels = grid->activeVoxelCount();
    if (bbox.empty()) throw std::runtime_error("grid '" + gridName + "' of '" + path + "' has no active voxels");
    for (int a = 0; a < 3; ++a) {
        out.indexMin[size_t(a)] = bbox.min()[a];
        out.indexMax[size_t(a)] = bbox.max()[a];
    }
    const openvdb::Coord dim = bbox.dim();
    const double total = double(dim.x()) * dim.y() * dim.z();
    out.stride = std::max(1, int(std::ceil(std::cbrt(total / double(std::max<uint64_t>(maxVoxels, 1))))));
    const int s = out.stride;
    const int nx = (dim.x() + s - 1) / s, ny = (dim.y() + s - 1) / s, nz = (dim.z() + s - 1) / s;

    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(nx, ny, nz);
    const openvdb::Vec3d origin = grid->indexToWorld(bbox.min().asVec3d() + openvdb::Vec3d(0.5 * (s - 1)));
    image->SetOrigin(origin.x(), origin.y(), origin.z());
    image->SetSpacing(out.voxelSize * s, out.voxelSize * s, out.voxelSize * s);
    auto values = vtkSmartPointer<vtkFloatArray>::New();
    values->SetName("values");
    values->SetNumberOfTuples(vtkIdType(nx) * ny * nz);
    auto acc = grid->getConstAccessor();
    float vmin = std::numeric_limits<float>::max(), vmax = -vmin;
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        vmin = std::min(vmin, *it);
        vmax = std::max(vmax, *it);
    }
    out.minValue = vmin;
    out.maxValue = vmax;
    const float inv = 1.0f / float(s * s * s);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                float sum = 0;
                for (int dk = 0; dk < s; ++dk)
                    for (int dj = 0; dj < s; ++dj)
                        for (int di = 0; di < s; ++di)
                            sum += acc.getValue(bbox.min() + openvdb::Coord(i * s + di, j * s + dj, k * s + dk));
                values->SetValue((vtkIdType(k) * ny + j) * nx + i, sum * inv);
            }
    image->GetPointData()->SetScalars(values);
    out.image = image;
    return out;
}

}  // namespace voxnoise::render
