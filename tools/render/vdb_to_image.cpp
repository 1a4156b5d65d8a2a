/// @file vdb_to_image.cpp  A float grid, read through volumes/grid_io.h, into a (possibly downsampled) vtkImageData.
#include "vdb_to_image.h"

#include <voxnoise/volumes/grid_io.h>

#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>

namespace voxnoise::render {

LoadedGrid loadGrid(const std::string& path, const std::string& gridName, uint64_t maxVoxels, const LightRequest* light)
{
    volumes::DenseVolume v = volumes::readDenseVolume(path, gridName, maxVoxels);
    LoadedGrid out;
    out.indexMin = v.indexMin;
    out.indexMax = v.indexMax;
    out.voxelSize = v.voxelSize;
    out.stride = v.stride;
    out.minValue = v.minValue;
    out.maxValue = v.maxValue;
    out.activeVoxels = v.activeVoxels;
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(v.dims[0], v.dims[1], v.dims[2]);
    image->SetOrigin(v.origin[0], v.origin[1], v.origin[2]);
    image->SetSpacing(v.spacing, v.spacing, v.spacing);
    auto values = vtkSmartPointer<vtkFloatArray>::New();
    values->SetName("values");
    if (light) {
        const std::vector<float> t = volumes::bakeTransmittance(v, light->sun, &out.bake);
        if (!light->lightGridPath.empty()) volumes::writeLightGrid(light->lightGridPath, v, t);
        values->SetNumberOfComponents(2);
        values->SetNumberOfTuples(vtkIdType(v.values.size()));
        for (size_t i = 0; i < v.values.size(); ++i) {
            values->SetTypedComponent(vtkIdType(i), 0, t[i]);
            values->SetTypedComponent(vtkIdType(i), 1, v.values[i]);
        }
        out.lit = true;
    } else {
        values->SetNumberOfTuples(vtkIdType(v.values.size()));
        for (size_t i = 0; i < v.values.size(); ++i) values->SetValue(vtkIdType(i), v.values[i]);
    }
    image->GetPointData()->SetScalars(values);
    out.image = image;
    return out;
}

}  // namespace voxnoise::render
