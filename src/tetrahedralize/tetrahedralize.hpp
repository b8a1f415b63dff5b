#pragma once
// The tetrahedralisation stage: every 3D cell of a CellMesh becomes tets.
//
// The split is conforming: two cells that share a quadrilateral or polygon
// split it the same way, whatever their types, because a face's split
// depends only on the global ids of its points (a fan from its smallest
// id, the rule of Dompierre et al. 1999). A cell with a table in
// cell_shapes.hpp is then the cone from its smallest-id corner over the
// triangles of the faces that do not contain that corner; the faces that
// do contain it are fanned from it too, so no interior point is ever
// needed for a convex cell. A polyhedron is the cone from an added point
// at the mean of its points over all its fanned faces. One implicit
// structured block uses the checkerboard five-tet split of every hex
// (the paper's Table 1 counts).
#include <cstdint>
#include <utility>
#include <vector>

#include "tetcast/cells.hpp"

namespace tetcast::progress {
class Meter;
}

namespace tetcast::split {

struct TetSplit {
  std::vector<uint32_t> tets;      // 4 point ids per tet
  std::vector<uint32_t> tet_cell;  // the source cell of every tet
  // Points the split added (one per polyhedron, its centre): ids from
  // the mesh's point count on, and the cell each one centres.
  std::vector<double> added_x, added_y, added_z;
  std::vector<uint32_t> added_cell;
  std::vector<std::pair<int, uint64_t>> cell_types;  // type -> cells, ascending
  uint64_t skipped_cells = 0;       // 0D-2D cells
  uint64_t higher_order_cells = 0;  // split by their corners
  uint64_t dropped_tets = 0;        // with repeated points (collapsed cells)
};

// Throws Error naming cells.source for a mesh without 3D cells, an
// unsupported 3D type, a cell with too few points, or a polyhedron whose
// faces do not close.
// `meter` (may be null) is counted by cells, from 0 to 0.9 of its stage.
TetSplit tetrahedralize(const CellMesh& cells, progress::Meter* meter = nullptr);

// True when every cell is a tetrahedron of 4 distinct points, listed one
// after the other (offsets 0, 4, 8, ...): the split then has nothing to do
// but take the connectivity as the tets.
bool tets_as_they_are(const CellMesh& cells);
// The split of such a mesh (tets_as_they_are), its connectivity moved
// into the tets, not copied (a 100 M-tet file's 1.6 GB of fresh memory
// saved, which on a large mesh costs more than the split's work); each
// tet's cell is itself.
TetSplit take_tets(CellMesh& cells);

}  // namespace tetcast::split
