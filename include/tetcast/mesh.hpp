#pragma once
// The input of tetcast: points, one scalar per point, and tetrahedra.
// Structure of arrays so later stages stream only what they use.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tetcast/progress.hpp"

namespace tetcast {

struct CellMesh;

// How cell data is rendered: constant within each cell (the exact
// homogeneous emission-absorption integral), or averaged to the points
// first (what ParaView's Cell Data to Point Data does).
enum class CellDataMode { exact, average };

// An array of the file, as `info` reports it.
struct ArraySummary {
  std::string name;
  bool cell = false;   // cell data, else point data
  int components = 1;
  double lo = 0, hi = 0;  // range of the values (of the magnitude for vectors)
};

// Where a TetMesh came from and what the tetrahedralisation did.
struct MeshOrigin {
  std::string format;                                // e.g. "VTK XML UnstructuredGrid"
  std::vector<std::pair<int, uint64_t>> cell_types;  // VTK type -> cells read, ascending
  uint64_t cells = 0;            // cells read, of any dimension
  uint64_t skipped_cells = 0;    // 0D, 1D and 2D cells, not rendered
  uint64_t higher_order_cells = 0;  // rendered by their corner points
  uint64_t added_points = 0;     // interior points the split made (polyhedra)
  uint64_t dropped_tets = 0;     // tets with repeated points (collapsed cells)
  std::vector<ArraySummary> arrays;
  std::vector<double> times;
  int time_step = -1;
  std::string scalar_component;  // "", "magnitude", "x", "y", "z" or a number
  bool cell_scalar = false;      // the scalar is cell data
  CellDataMode cell_data = CellDataMode::exact;
  double mean_cell_size = 0;     // cube root of the mean cell volume (0: prepare() measures it)
  std::vector<std::string> warnings;
};

// Which array of a CellMesh becomes the rendered scalar.
struct ScalarSelection {
  std::string name;  // NAME or NAME:x|y|z|N|magnitude; empty = the default
  CellDataMode cell_data = CellDataMode::exact;
};

struct TetMesh {
  std::vector<double> x, y, z;     // point coordinates
  std::vector<double> scalar;      // one value per point
  std::vector<uint32_t> tets;      // 4 point indices per tetrahedron
  std::string scalar_name = "scalar";
  std::string source = "<memory>"; // file name (or description) for messages
  // Cell data rendered exactly: one value per tet (that of its cell), used
  // in place of the point scalars; empty for point data.
  std::vector<double> cell_scalar;
  // The source cell of every tet (empty for meshes made from arrays).
  std::vector<uint32_t> tet_cell;
  MeshOrigin origin;

  size_t point_count() const { return x.size(); }
  size_t tet_count() const { return tets.size() / 4; }

  // Builds a mesh from interleaved xyz coordinates (3 per point), 4 point
  // indices per tet and one scalar per point; validates it (throws Error).
  static TetMesh from_arrays(std::span<const double> xyz,
                             std::span<const uint32_t> tets,
                             std::span<const double> scalars,
                             std::string source = "<memory>");

  // The tetrahedralisation stage: every 3D cell of `cells` split into tets
  // that conform across shared faces (see src/tetrahedralize/), with the
  // selected array as the scalar. Throws Error for a mesh with no 3D cell,
  // an unknown array (the message lists the arrays there are) and bad cells.
  static TetMesh from_cells(const CellMesh& cells, const ScalarSelection& selection = {});
  // The same, taking the points over instead of copying them.
  static TetMesh from_cells(CellMesh&& cells, const ScalarSelection& selection = {});
  // The same, reporting the split ("split", by cells) to `progress`.
  static TetMesh from_cells(CellMesh&& cells, const ScalarSelection& selection, const Progress& progress);
};

// The values of the array `selection.name` picks in `cells` (as
// from_cells picks it: NAME or NAME:component, default the active scalars,
// else the first point array, else the first cell array): one per point or
// one per cell. Throws Error for an unknown array (listing those there are)
// or component, and for a file with no arrays.
struct SelectedScalar {
  std::vector<double> values;
  bool cell = false;
  std::string name;       // the array's
  std::string component;  // "", "magnitude", "x", ... or a number
};
SelectedScalar select_scalar(const CellMesh& cells, const std::string& selection);

// Checks sizes, finite coordinates and scalars, and index ranges.
// Throws Error naming mesh.source and the first offending item.
void validate_mesh(const TetMesh& mesh);

// Axis-aligned bounds of the points.
struct Bounds {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
};
Bounds mesh_bounds(const TetMesh& mesh);

// The sum of the tets' unsigned volumes (in parallel).
double total_volume(const TetMesh& mesh);

}  // namespace tetcast
