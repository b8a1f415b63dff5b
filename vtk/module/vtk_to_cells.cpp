#include "vtk_to_cells.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <vtkCellArray.h>
#include <vtkCellTypes.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkRectilinearGrid.h>
#include <vtkStructuredGrid.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>

#include "tetcast/error.hpp"

namespace tetcast_vtk {
namespace {

using tetcast::CellMesh;

void copy_points(vtkDataSet* data, CellMesh& mesh) {
  const vtkIdType n = data->GetNumberOfPoints();
  mesh.x.resize(size_t(n));
  mesh.y.resize(size_t(n));
  mesh.z.resize(size_t(n));
  vtkPointSet* point_set = vtkPointSet::SafeDownCast(data);
  vtkDataArray* coords = point_set && point_set->GetPoints() ? point_set->GetPoints()->GetData() : nullptr;
  double p[3];
  for (vtkIdType i = 0; i < n; ++i) {
    if (coords)
      coords->GetTuple(i, p);
    else
      data->GetPoint(i, p);  // image data, rectilinear grids: computed points
    mesh.x[size_t(i)] = p[0];
    mesh.y[size_t(i)] = p[1];
    mesh.z[size_t(i)] = p[2];
  }
}

// The block's point dimensions when `data` is a structured block whose
// every cell is a visible hexahedron, else {0, 0, 0}.
std::array<int, 3> structured_dims(vtkDataSet* data) {
  int dims[3] = {0, 0, 0};
  if (auto* image = vtkImageData::SafeDownCast(data))
    image->GetDimensions(dims);
  else if (auto* rect = vtkRectilinearGrid::SafeDownCast(data))
    rect->GetDimensions(dims);
  else if (auto* grid = vtkStructuredGrid::SafeDownCast(data); grid && !grid->HasAnyBlankCells())
    grid->GetDimensions(dims);
  if (data->HasAnyGhostCells() || dims[0] < 2 || dims[1] < 2 || dims[2] < 2) return {0, 0, 0};
  return {dims[0], dims[1], dims[2]};
}

std::vector<uint32_t> as_ids(const vtkIdType* ids, vtkIdType n) {
  return std::vector<uint32_t>(ids, ids + n);
}

void copy_unstructured_cells(vtkUnstructuredGrid* grid, CellMesh& mesh) {
  const vtkIdType cells = grid->GetNumberOfCells();
  vtkNew<vtkIdList> points, faces;
  mesh.types.reserve(size_t(cells));
  mesh.offsets.reserve(size_t(cells) + 1);
  for (vtkIdType c = 0; c < cells; ++c) {
    const int type = grid->GetCellType(c);
    grid->GetCellPoints(c, points);
    const auto ids = as_ids(points->GetPointer(0), points->GetNumberOfIds());
    if (type == VTK_POLYHEDRON) {
      // VTK's stream starts with the face count; tetcast's is the faces only.
      grid->GetFaceStream(c, faces);
      const vtkIdType n = faces->GetNumberOfIds();
      const auto stream = n > 0 ? as_ids(faces->GetPointer(1), n - 1) : std::vector<uint32_t>{};
      mesh.add_polyhedron(ids, stream);
    } else {
      mesh.add_cell(uint8_t(type), ids);
    }
  }
}

void copy_generic_cells(vtkDataSet* data, CellMesh& mesh) {
  const vtkIdType cells = data->GetNumberOfCells();
  vtkNew<vtkIdList> points;
  for (vtkIdType c = 0; c < cells; ++c) {
    const int type = data->GetCellType(c);
    data->GetCellPoints(c, points);
    if (type == VTK_POLYHEDRON)
      throw tetcast::Error(std::string(data->GetClassName()) + ": cell " + std::to_string(c) +
                           " is a polyhedron outside a vtkUnstructuredGrid (no face stream)");
    mesh.add_cell(uint8_t(type), as_ids(points->GetPointer(0), points->GetNumberOfIds()));
  }
}

}  // namespace

tetcast::CellMesh to_cell_mesh(vtkDataSet* data, vtkDataArray* scalars, bool cell, int component,
                               const std::string& name) {
  CellMesh mesh;
  mesh.source = data->GetClassName();
  mesh.format = data->GetClassName();
  if (data->GetNumberOfPoints() > vtkIdType(std::numeric_limits<uint32_t>::max()))
    throw tetcast::Error(mesh.source + ": more points than 32-bit ids can number");
  copy_points(data, mesh);
  mesh.structured_dims = structured_dims(data);
  if (!mesh.structured()) {
    if (auto* grid = vtkUnstructuredGrid::SafeDownCast(data))
      copy_unstructured_cells(grid, mesh);
    else
      copy_generic_cells(data, mesh);
  }

  tetcast::DataArray array;
  array.name = name;
  const vtkIdType tuples = scalars->GetNumberOfTuples();
  const int components = scalars->GetNumberOfComponents();
  array.values.resize(size_t(tuples));
  if (component < 0) {  // the magnitude, as vtkDataArray::GetRange(range, -1) has it
    for (vtkIdType t = 0; t < tuples; ++t) {
      double sum = 0;
      for (int c = 0; c < components; ++c) {
        const double v = scalars->GetComponent(t, c);
        sum += v * v;
      }
      array.values[size_t(t)] = std::sqrt(sum);
    }
  } else {
    if (component >= components) component = 0;
    for (vtkIdType t = 0; t < tuples; ++t) array.values[size_t(t)] = scalars->GetComponent(t, component);
  }
  (cell ? mesh.cell_data : mesh.point_data).push_back(std::move(array));
  mesh.active_scalars = name;
  return mesh;
}

}  // namespace tetcast_vtk
