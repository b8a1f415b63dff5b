#pragma once
// A vtkDataSet as tetcast's CellMesh: VTK's cell type numbers are
// tetcast's, so cells are copied as they are (polyhedra with their face
// streams); structured blocks (image data, rectilinear and unblanked
// structured grids) become one implicit structured block, which the split
// turns into five tets per hexahedron.
#include "tetcast/cells.hpp"

class vtkDataArray;
class vtkDataSet;

namespace tetcast_vtk {

// The points and cells of `data` with one array: component `component` of
// `scalars` (-1: its magnitude; a point array of `data`, or a cell array
// when `cell`), named `name`. Throws tetcast::Error for meshes beyond 32-bit point ids.
tetcast::CellMesh to_cell_mesh(vtkDataSet* data, vtkDataArray* scalars, bool cell, int component,
                               const std::string& name);

}  // namespace tetcast_vtk
