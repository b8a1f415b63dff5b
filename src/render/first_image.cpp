// The defaults of a first image that depend on the mesh (render.hpp).
#include <algorithm>
#include <cmath>

#include "scene/prepared_mesh.hpp"
#include "tetcast/render.hpp"

namespace tetcast {
namespace {

// The 3D cells read (the tets for a mesh made from arrays).
uint64_t volume_cells(const PreparedMesh& pm) {
  const MeshOrigin& o = pm.mesh.origin;
  if (o.cells > o.skipped_cells) return o.cells - o.skipped_cells;
  return pm.mesh.tet_count();
}

}  // namespace

double mesh_unit_distance(const PreparedMesh& pm) { return default_unit_distance(pm.bounds, volume_cells(pm)); }

TransferFunction mesh_transfer_function(const PreparedMesh& pm, const ColorMap& colors,
                                        std::optional<std::pair<double, double>> range) {
  const double lo = range ? range->first : pm.scalar_min, hi = range ? range->second : pm.scalar_max;
  const std::vector<double>& values = pm.cell_scalars().empty() ? pm.point_scalars() : pm.cell_scalars();
  // A typical ray crosses about half the diagonal: that many unit distances.
  const double path_units = 0.5 * std::cbrt(double(std::max<uint64_t>(volume_cells(pm), 1)));
  return auto_transfer_function(values, lo, hi, colors, path_units);
}

}  // namespace tetcast
