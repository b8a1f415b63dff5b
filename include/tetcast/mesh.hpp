#pragma once
// The input of tetcast: points, one scalar per point, and tetrahedra.
// Structure of arrays so later stages stream only what they use.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tetcast {

struct TetMesh {
  std::vector<double> x, y, z;     // point coordinates
  std::vector<double> scalar;      // one value per point
  std::vector<uint32_t> tets;      // 4 point indices per tetrahedron
  std::string scalar_name = "scalar";
  std::string source = "<memory>"; // file name (or description) for messages

  size_t point_count() const { return x.size(); }
  size_t tet_count() const { return tets.size() / 4; }

  // Builds a mesh from interleaved xyz coordinates (3 per point), 4 point
  // indices per tet and one scalar per point; validates it (throws Error).
  static TetMesh from_arrays(std::span<const double> xyz,
                             std::span<const uint32_t> tets,
                             std::span<const double> scalars,
                             std::string source = "<memory>");
};

// Checks sizes, finite coordinates and scalars, and index ranges.
// Throws Error naming mesh.source and the first offending item.
void validate_mesh(const TetMesh& mesh);

// Axis-aligned bounds of the points.
struct Bounds {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
};
Bounds mesh_bounds(const TetMesh& mesh);

}  // namespace tetcast
