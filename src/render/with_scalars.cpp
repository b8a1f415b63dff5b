// Scalars replaced on a prepared mesh: the values mapped through what
// Prep.I did to the points (the curve order's renumbering) and to the tets
// (dropped, reoriented, renumbered: each kept tet's source cell).
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "scene/prepared_mesh.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/render.hpp"

namespace tetcast {
namespace {

// Cells the values of cell data are numbered by: the file's, or the tets
// given to prepare() for a mesh made from arrays.
uint64_t source_cells(const PreparedMesh& pm) {
  return pm.mesh.origin.cells ? pm.mesh.origin.cells : pm.connectivity.input_tets;
}

void check_finite(const PreparedMesh& pm, std::span<const double> values, const char* kind) {
  const auto bad = std::find_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); });
  if (bad != values.end())
    throw Error(pm.mesh.source + ": " + kind + " value " + std::to_string(bad - values.begin()) +
                " is not finite (" + std::to_string(*bad) + ")");
}

template <class F>
void parallel(size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](auto r) {
    for (size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

}  // namespace

std::shared_ptr<const PreparedMesh> with_scalars(const std::shared_ptr<const PreparedMesh>& mesh,
                                                 std::span<const double> values, ScalarAssociation association,
                                                 std::string name) {
  if (!mesh) throw Error("with_scalars: no mesh");
  const PreparedMesh& pm = *mesh;
  auto s = std::make_shared<PreparedMesh::Scalars>();
  s->name = name.empty() ? scalar_name(pm) : std::move(name);
  const size_t points = pm.mesh.point_count();
  if (association == ScalarAssociation::point) {
    if (values.size() != points)
      throw Error(pm.mesh.source + ": " + std::to_string(values.size()) + " point values for a mesh of " +
                  std::to_string(points) + " points");
    check_finite(pm, values, "point");
    memory::resize_huge(s->scalar, points);
    const std::vector<uint32_t>& from = pm.point_source;
    if (from.empty()) std::copy(values.begin(), values.end(), s->scalar.begin());
    else parallel(points, [&](size_t p) { s->scalar[p] = values[from[p]]; });
  } else {
    const uint64_t cells = source_cells(pm);
    if (values.size() != cells)
      throw Error(pm.mesh.source + ": " + std::to_string(values.size()) + " cell values for a mesh of " +
                  std::to_string(cells) + " cells");
    check_finite(pm, values, "cell");
    const std::vector<uint32_t>& cell = pm.mesh.tet_cell;
    memory::resize_huge(s->cell_scalar, pm.mesh.tet_count());
    parallel(s->cell_scalar.size(), [&](size_t t) { s->cell_scalar[t] = values[cell[t]]; });
    // The kernels read cell data from the tets alone; the point values
    // only fill the projected points' slot.
    memory::assign_huge(s->scalar, points, 0.0);
  }
  const std::vector<double>& used = s->cell_scalar.empty() ? s->scalar : s->cell_scalar;
  auto out = std::make_shared<PreparedMesh>(pm, std::move(s));
  if (!used.empty()) {
    const auto [lo, hi] = std::minmax_element(used.begin(), used.end());
    out->scalar_min = *lo;
    out->scalar_max = *hi;
  } else {
    out->scalar_min = out->scalar_max = 0;
  }
  return out;
}

std::string scalars_need_prepare(const PreparedMesh& pm, const CellMesh& arrays, const ScalarSelection& selection) {
  const MeshOrigin& o = pm.mesh.origin;
  if (o.added_points)
    return "its split added " + std::to_string(o.added_points) + " points (polyhedra), whose values need the cells";
  // A step read whole: its points must be the prepared ones (a moving
  // mesh's are not), its cells as many.
  if (arrays.point_count() > 0) {
    const size_t n = arrays.point_count();
    if (n + o.added_points != pm.mesh.point_count())
      return "the step has " + std::to_string(n) + " points, the prepared mesh " +
             std::to_string(pm.mesh.point_count() - o.added_points) + " (the geometry changed)";
    if (arrays.cell_count() != source_cells(pm))
      return "the step has " + std::to_string(arrays.cell_count()) + " cells, the prepared mesh " +
             std::to_string(source_cells(pm)) + " (the geometry changed)";
    // In parallel; the first moved point in the prepared order is named.
    const std::vector<uint32_t>& from = pm.point_source;
    const size_t none = pm.mesh.point_count();
    const size_t moved = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, none, size_t(1) << 14), none,
        [&](const tbb::blocked_range<size_t>& r, size_t first) {
          for (size_t p = r.begin(); p != r.end() && p < first; ++p) {
            const size_t q = from.empty() ? p : from[p];
            if (q < n && (arrays.x[q] != pm.mesh.x[p] || arrays.y[q] != pm.mesh.y[p] || arrays.z[q] != pm.mesh.z[p]))
              return p;
          }
          return first;
        },
        [](size_t a, size_t b) { return std::min(a, b); });
    if (moved != none)
      return "point " + std::to_string(from.empty() ? moved : from[moved]) + " moved (a moving mesh)";
  }
  const std::vector<DataArray>* all[2] = {&arrays.point_data, &arrays.cell_data};
  for (int k = 0; k < 2; ++k)
    for (const DataArray& a : *all[k])
      if (a.tuples() != (k ? source_cells(pm) : pm.mesh.point_count()))
        return std::string(k ? "cell" : "point") + " array \"" + a.name + "\" has " + std::to_string(a.tuples()) +
               " values for " + std::to_string(k ? source_cells(pm) : pm.mesh.point_count()) +
               (k ? " cells" : " points") + " (the geometry changed)";
  if (selection.cell_data == CellDataMode::average) {
    const SelectedScalar pick = select_scalar(arrays, selection.name);
    if (pick.cell) return "cell data averaged to the points needs the cells";
  }
  return {};
}

std::shared_ptr<const PreparedMesh> with_scalars(const std::shared_ptr<const PreparedMesh>& mesh,
                                                 const CellMesh& arrays, const ScalarSelection& selection) {
  if (!mesh) throw Error("with_scalars: no mesh");
  const std::string why = scalars_need_prepare(*mesh, arrays, selection);
  if (!why.empty()) throw Error(arrays.source + ": the step's values cannot replace the prepared mesh's: " + why);
  SelectedScalar pick = select_scalar(arrays, selection.name);
  return with_scalars(mesh, pick.values, pick.cell ? ScalarAssociation::cell : ScalarAssociation::point, pick.name);
}

const std::string& scalar_name(const PreparedMesh& pm) { return pm.scalar_name(); }
const TetMesh& prepared_tets(const PreparedMesh& pm) { return pm.mesh; }
const std::vector<double>& prepared_point_scalars(const PreparedMesh& pm) { return pm.point_scalars(); }
const std::vector<double>& prepared_cell_scalars(const PreparedMesh& pm) { return pm.cell_scalars(); }
bool share_geometry(const PreparedMesh& a, const PreparedMesh& b) { return a.shares_geometry(b); }

}  // namespace tetcast
