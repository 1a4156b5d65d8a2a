/// @file mesh_io.cpp  VTK mesh readers and writers to and from volumes::TriMesh.
#include "mesh_io.h"

#include <voxnoise/volumes/fill.h>

#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkOBJWriter.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkCleanPolyData.h>

#include <cstdio>
#include <stdexcept>
#include <unistd.h>

namespace voxnoise::render {

namespace {
std::string lowerExt(const std::string& path)
{
    const size_t dot = path.rfind('.');
    if (dot == std::string::npos) return "";
    std::string e = path.substr(dot);
    for (auto& c : e) c = char(std::tolower(c));
    return e;
}
}  // namespace

bool isMeshPath(const std::string& path)
{
    const std::string e = lowerExt(path);
    return e == ".obj" || e == ".ply" || e == ".stl";
}

volumes::TriMesh readMesh(const std::string& path)
{
    if (FILE* f = std::fopen(path.c_str(), "rb")) std::fclose(f);
    else throw std::runtime_error("cannot read mesh '" + path + "'");
    const std::string e = lowerExt(path);
    vtkSmartPointer<vtkPolyData> poly;
    if (e == ".obj") {
        vtkNew<vtkOBJReader> r;
        r->SetFileName(path.c_str());
        r->Update();
        poly = r->GetOutput();
    } else if (e == ".ply") {
        vtkNew<vtkPLYReader> r;
        r->SetFileName(path.c_str());
        r->Update();
        poly = r->GetOutput();
    } else if (e == ".stl") {
        vtkNew<vtkSTLReader> r;
        r->SetFileName(path.c_str());
        r->Update();
        poly = r->GetOutput();
    } else {
        throw std::invalid_argument("mesh '" + path + "' must end in .obj, .ply or .stl");
    }
    // STL repeats every point per facet: merge them so that displacement keeps the mesh closed.
    // OBJ and PLY keep their points in file order (vtkCleanPolyData would renumber them).
    vtkNew<vtkCleanPolyData> clean;
    vtkNew<vtkTriangleFilter> tri;
    if (e == ".stl") {
        clean->SetInputData(poly);
        clean->PointMergingOn();
        tri->SetInputConnection(clean->GetOutputPort());
    } else {
        tri->SetInputData(poly);
    }
    tri->PassLinesOff();
    tri->PassVertsOff();
    tri->Update();
    vtkPolyData* t = tri->GetOutput();
    if (t->GetNumberOfPolys() == 0) throw std::runtime_error("mesh '" + path + "' has no faces");
    volumes::TriMesh m;
    m.points.resize(size_t(t->GetNumberOfPoints()));
    for (vtkIdType i = 0; i < t->GetNumberOfPoints(); ++i) {
        double p[3];
        t->GetPoint(i, p);
        m.points[size_t(i)] = {p[0], p[1], p[2]};
    }
    vtkCellArray* polys = t->GetPolys();
    polys->InitTraversal();
    vtkNew<vtkIdList> ids;
    while (polys->GetNextCell(ids))
        if (ids->GetNumberOfIds() == 3) m.triangles.push_back({ids->GetId(0), ids->GetId(1), ids->GetId(2)});
    volumes::computeNormals(m);
    return m;
}

void writeMesh(const volumes::TriMesh& mesh, const std::string& path)
{
    vtkNew<vtkPoints> pts;
    pts->SetDataTypeToDouble();
    for (const auto& p : mesh.points) pts->InsertNextPoint(p[0], p[1], p[2]);
    vtkNew<vtkCellArray> cells;
    for (const auto& t : mesh.triangles) {
        const vtkIdType ids[3] = {t[0], t[1], t[2]};
        cells->InsertNextCell(3, ids);
    }
    vtkNew<vtkPolyData> poly;
    poly->SetPoints(pts);
    poly->SetPolys(cells);
    // The writers pick nothing from the name, but keep the extension for anyone looking at the folder.
    const std::string tmp = volumes::temporaryPath(path) + lowerExt(path);
    const std::string e = lowerExt(path);
    int ok = 0;
    if (e == ".obj") {
        vtkNew<vtkOBJWriter> w;
        w->SetFileName(tmp.c_str());
        w->SetInputData(poly);
        ok = w->Write();
    } else if (e == ".ply") {
        vtkNew<vtkPLYWriter> w;
        w->SetFileName(tmp.c_str());
        w->SetInputData(poly);
        w->SetFileTypeToBinary();
        ok = w->Write();
    } else if (e == ".stl") {
        vtkNew<vtkSTLWriter> w;
        w->SetFileName(tmp.c_str());
        w->SetInputData(poly);
        w->SetFileTypeToBinary();
        ok = w->Write();
    } else {
        throw std::invalid_argument("output mesh '" + path + "' must end in .obj, .ply or .stl");
    }
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write mesh '" + path + "'");
    }
}

}  // namespace voxnoise::render
