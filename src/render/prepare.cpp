// Prep.I: a mesh checked, oriented and linked once for every frame
// (src/connectivity), and the facts about it that info reports.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numeric>

#include <tbb/info.h>

#include "progress/meter.hpp"
#include "render/execution.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/render.hpp"
#include "tetcast/error.hpp"

namespace tetcast {

tbb::task_arena& make_arena(int threads) {
  if (threads < 0) throw Error("thread count must be 0 (all cores) or positive");
  const int concurrency = threads == 0 ? tbb::info::default_concurrency() : threads;
  thread_local std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::unique_ptr<tbb::task_arena>& arena = arenas[concurrency];
  if (!arena) arena = std::make_unique<tbb::task_arena>(concurrency);
  return *arena;
}

std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, int threads) {
  return prepare(std::move(mesh), PrepareOptions{threads, {}});
}

std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, const PrepareOptions& options) {
  const int threads = options.threads;
  progress::Meter meter(&options.progress, "prepare");
  auto t0 = Clock::now();
  validate_mesh(mesh);
  auto pm = std::make_shared<PreparedMesh>();
  pm->bounds = mesh_bounds(mesh);
  // Cell data rendered exactly spans the range of its cells' values.
  const std::vector<double>& scalar = mesh.cell_scalar.empty() ? mesh.scalar : mesh.cell_scalar;
  // NaN (no value: those tets are not rendered) is left out.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : scalar)
    if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (lo <= hi) {
    pm->scalar_min = lo;
    pm->scalar_max = hi;
  }
  pm->mesh = std::move(mesh);
  // Each kept tet's source cell (or input tet) maps the cell values that
  // with_scalars() may be given later onto the tets Prep.I keeps and
  // renumbers (4 bytes a tet, counted in MeshInfo::memory_bytes).
  if (pm->mesh.tet_cell.empty()) {
    memory::resize_huge(pm->mesh.tet_cell, pm->mesh.tet_count());
    std::iota(pm->mesh.tet_cell.begin(), pm->mesh.tet_cell.end(), uint32_t(0));
  }
  make_arena(threads).execute([&] {
    const bool reorder = pm->mesh.tet_count() >= kCurveOrderTets;
    pm->connectivity = build_connectivity(pm->mesh, &meter, reorder ? 0.85 : 1.0,
                                          reorder ? LinkCompletion::later : LinkCompletion::now);
    if (reorder) {
      meter.phase(0.85, 1, 1);
      order_along_curve(pm->mesh, pm->connectivity, &pm->point_source);
    }
  });
  // Tets given as they are (no cells to split) leave the mean cell size to
  // Prep.I, whose orientation pass has every tet's volume anyway.
  MeshOrigin& origin = pm->mesh.origin;
  if (origin.mean_cell_size == 0 && origin.cells > origin.skipped_cells)
    origin.mean_cell_size = std::cbrt(pm->connectivity.input_volume / double(origin.cells - origin.skipped_cells));
  pm->prep1_seconds = seconds_since(t0);
  meter.finish();
  return pm;
}

double prepare_seconds(const PreparedMesh& pm) { return pm.prep1_seconds; }

MeshInfo mesh_info(const PreparedMesh& pm) {
  const Connectivity& c = pm.connectivity;
  MeshInfo info;
  info.points = pm.mesh.point_count();
  info.tets = c.input_tets;
  info.triangles = c.triangles;
  info.boundary_triangles = c.input_boundary;
  info.render_tets = pm.mesh.tet_count();
  info.render_boundary_triangles = c.boundary_faces.size();
  info.components = c.components;
  info.dropped_degenerate = c.dropped_degenerate;
  info.dropped_no_value = c.dropped_no_value;
  info.folded_faces = c.folded_faces;
  info.reoriented = c.reoriented;
  info.bounds = pm.bounds;
  info.scalar_min = pm.scalar_min;
  info.scalar_max = pm.scalar_max;
  info.memory_bytes = vector_bytes(pm.mesh.x) + vector_bytes(pm.mesh.y) + vector_bytes(pm.mesh.z) +
                      vector_bytes(pm.mesh.scalar) + vector_bytes(pm.mesh.tets) +
                      vector_bytes(pm.mesh.cell_scalar) + vector_bytes(pm.mesh.tet_cell) +
                      vector_bytes(pm.point_source) +
                      vector_bytes(c.links) + vector_bytes(c.boundary_faces) +
                      vector_bytes(c.boundary_points);
  if (const PreparedMesh::Scalars* s = pm.replaced_scalars())
    info.memory_bytes += vector_bytes(s->scalar) + vector_bytes(s->cell_scalar);
  info.warnings = c.warnings;
  return info;
}

}  // namespace tetcast
