#pragma once
// Two readers by name, straight to tets (what the tests and the demo use;
// embedders call load_mesh, which chooses the reader by content).
#include <string>

#include "tetcast/mesh.hpp"

namespace tetcast {

// A legacy VTK file (UNSTRUCTURED_GRID of any cells, STRUCTURED_GRID,
// RECTILINEAR_GRID, STRUCTURED_POINTS; ASCII or BINARY, versions 2.0 to
// 5.1) read and split into tets: the legacy reader's CellMesh through
// TetMesh::from_cells. `scalar` picks an array as LoadOptions::scalar does.
TetMesh read_vtk(const std::string& path, const std::string& scalar = "");

// PLOT3D whole-grid files (xyz and optional q), either byte order, with or
// without Fortran record markers. `quantity` is one of density, pressure,
// energy, velocity-magnitude, momentum-x, momentum-y, momentum-z (empty =
// density; without a q file the scalar is 0). Each hex becomes 5 tets.
TetMesh read_plot3d(const std::string& xyz_path, const std::string& q_path,
                    const std::string& quantity = "");

}  // namespace tetcast
