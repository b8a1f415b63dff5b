#pragma once
// Meshes as files hold them: points, cells of any type, and data arrays.
// Every reader produces a CellMesh; the tetrahedralisation stage
// (TetMesh::from_cells) turns it into the tets the renderer walks.
//
// Cell types are VTK's numbers, the numbering most files use or map to.
// Cells are stored as counts + prefix sums (offsets) into one flat
// connectivity array; polyhedra (VTK 42) also carry their faces in a flat
// face stream.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tetcast {

// VTK cell type numbers (vtkCellType.h).
enum CellType : uint8_t {
  kEmptyCell = 0,
  kVertex = 1,
  kPolyVertex = 2,
  kLine = 3,
  kPolyLine = 4,
  kTriangle = 5,
  kTriangleStrip = 6,
  kPolygon = 7,
  kPixel = 8,
  kQuad = 9,
  kTetra = 10,
  kVoxel = 11,
  kHexahedron = 12,
  kWedge = 13,
  kPyramid = 14,
  kPentagonalPrism = 15,
  kHexagonalPrism = 16,
  kQuadraticEdge = 21,
  kQuadraticTriangle = 22,
  kQuadraticQuad = 23,
  kQuadraticTetra = 24,
  kQuadraticHexahedron = 25,
  kQuadraticWedge = 26,
  kQuadraticPyramid = 27,
  kBiquadraticQuad = 28,
  kTriquadraticHexahedron = 29,
  kQuadraticLinearQuad = 30,
  kQuadraticLinearWedge = 31,
  kBiquadraticQuadraticWedge = 32,
  kBiquadraticQuadraticHexahedron = 33,
  kBiquadraticTriangle = 34,
  kCubicLine = 35,
  kQuadraticPolygon = 36,
  kTriquadraticPyramid = 37,
  kConvexPointSet = 41,
  kPolyhedron = 42,
  kLagrangeCurve = 68,
  kLagrangeTriangle = 69,
  kLagrangeQuadrilateral = 70,
  kLagrangeTetrahedron = 71,
  kLagrangeHexahedron = 72,
  kLagrangeWedge = 73,
  kLagrangePyramid = 74,
  kBezierCurve = 75,
  kBezierTriangle = 76,
  kBezierQuadrilateral = 77,
  kBezierTetrahedron = 78,
  kBezierHexahedron = 79,
  kBezierWedge = 80,
  kBezierPyramid = 81,
};

// The cell's name as VTK spells it ("hexahedron", "quadratic tetra"), or
// null for a number VTK does not define.
const char* cell_type_name(int type);
// 0, 1, 2 or 3 for a known type, -1 for an unknown number.
int cell_dimension(int type);

// A named array of tuples, stored tuple-major: values[components * i + c].
struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
  size_t tuples() const { return components > 0 ? values.size() / size_t(components) : 0; }
};

struct CellMesh {
  std::vector<double> x, y, z;  // point coordinates

  // Explicit cells. Cell c has type types[c] and points
  // connectivity[offsets[c] .. offsets[c + 1]). offsets has cell_count()+1
  // entries (a single 0 when there are no cells).
  std::vector<uint8_t> types;
  std::vector<uint64_t> offsets{0};
  std::vector<uint32_t> connectivity;

  // Polyhedra only: cell c's faces are the stream
  // face_stream[face_offsets[c] .. face_offsets[c + 1]) as VTK writes it
  // (per face: its point count, then its point ids). Empty when no cell is
  // a polyhedron; otherwise cell_count()+1 entries.
  std::vector<uint64_t> face_offsets;
  std::vector<uint32_t> face_stream;

  // Or one implicit structured block of dims[0] x dims[1] x dims[2]
  // points (i fastest) whose cells are its hexahedra, numbered i fastest;
  // set only when there are no explicit cells. The split uses the
  // checkerboard five-tet rule for it (the paper's Table 1 counts).
  std::array<int, 3> structured_dims{0, 0, 0};

  std::vector<DataArray> point_data, cell_data;
  std::string active_scalars;  // the file's active scalars, when it names them

  std::vector<double> times;   // the time values the file has (may be empty)
  int time_step = -1;          // the index into times that was read, or -1

  std::string source = "<memory>";  // the file, for messages
  std::string format;               // e.g. "VTK XML UnstructuredGrid (.vtu)"
  std::vector<std::string> warnings;

  size_t point_count() const { return x.size(); }
  bool structured() const { return structured_dims[0] > 0; }
  size_t cell_count() const;
  void add_point(double px, double py, double pz);
  void add_cell(uint8_t type, std::span<const uint32_t> points);
  // A polyhedron: its point ids and its face stream (count, ids, count, ...).
  void add_polyhedron(std::span<const uint32_t> points, std::span<const uint32_t> faces);
  // Turns an implicit structured block into explicit hexahedra.
  void make_explicit();
};

// Appends `piece` to `mesh`: points, cells (renumbered), and the arrays
// both have with the same name and component count (others are dropped
// with a warning). Structured pieces become explicit hexahedra.
void append_piece(CellMesh& mesh, CellMesh&& piece);

// Merges points with bit-identical coordinates (pieces of a parallel or
// multiblock file share their interface points by coordinate only), so
// the pieces become one mesh without a seam. Point data of a merged point
// is that of its first copy. Returns the number of points removed.
size_t weld_points(CellMesh& mesh);

// Checks a CellMesh for what every reader must get right: sizes, finite
// coordinates, offsets, point ids in range, known cell types, array
// lengths. Throws Error naming mesh.source and the first problem.
void validate_cells(const CellMesh& mesh);

}  // namespace tetcast
