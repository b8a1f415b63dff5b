// The tetrahedralisation stage on a mesh of explicit hexahedra that the
// benchmark makes (a perturbed grid, points numbered at random so every
// diagonal configuration occurs): M tets/s and M cells/s, on one thread
// and on all. Target: at least 20 M tets/s on 2 cores for 5 M hexahedra.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "tetcast/cells.hpp"
#include "tetcast/mesh.hpp"
#include "tetrahedralize/tetrahedralize.hpp"

namespace {

// n x n x n hexahedra (n = 171 gives 5.0 M).
const tetcast::CellMesh& hex_mesh(int n) {
  static tetcast::CellMesh mesh;
  static int made = 0;
  if (made == n) return mesh;
  mesh = tetcast::CellMesh{};
  const int np = n + 1;
  const size_t points = size_t(np) * np * np;
  std::vector<uint32_t> perm(points);
  std::iota(perm.begin(), perm.end(), 0u);
  std::mt19937 rng(1);
  std::shuffle(perm.begin(), perm.end(), rng);
  mesh.x.resize(points);
  mesh.y.resize(points);
  mesh.z.resize(points);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  size_t p = 0;
  for (int k = 0; k < np; ++k)
    for (int j = 0; j < np; ++j)
      for (int i = 0; i < np; ++i, ++p) {
        mesh.x[perm[p]] = i + jitter(rng);
        mesh.y[perm[p]] = j + jitter(rng);
        mesh.z[perm[p]] = k + jitter(rng);
      }
  const size_t cells = size_t(n) * n * n;
  mesh.types.assign(cells, tetcast::kHexahedron);
  mesh.connectivity.resize(8 * cells);
  mesh.offsets.resize(cells + 1);
  auto id = [&](int i, int j, int k) { return perm[size_t(i) + size_t(np) * (size_t(j) + size_t(np) * k)]; };
  size_t c = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i, ++c) {
        const uint32_t h[8] = {id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
                               id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        std::copy_n(h, 8, &mesh.connectivity[8 * c]);
        mesh.offsets[c] = 8 * c;
      }
  mesh.offsets[cells] = 8 * cells;
  mesh.source = "benchmark hexahedra";
  made = n;
  return mesh;
}

void BM_tetrahedralize_hexahedra(benchmark::State& state) {
  const int threads = int(state.range(1));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            threads ? threads : tbb::info::default_concurrency());
  const tetcast::CellMesh& mesh = hex_mesh(int(state.range(0)));
  uint64_t tets = 0;
  for (auto _ : state) {
    tetcast::split::TetSplit s = tetcast::split::tetrahedralize(mesh);
    tets = s.tet_cell.size();
    benchmark::DoNotOptimize(s.tets.data());
  }
  state.counters["cells"] = double(mesh.cell_count());
  state.counters["tets"] = double(tets);
  state.counters["Mtets/s"] = benchmark::Counter(double(tets) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["Mcells/s"] =
      benchmark::Counter(double(mesh.cell_count()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}
// 171^3 = 5.0 M hexahedra, on 1 thread and on all.
BENCHMARK(BM_tetrahedralize_hexahedra)->Args({171, 1})->Args({171, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole from_cells (split, scalar, origin facts) on the same mesh.
void BM_from_cells_hexahedra(benchmark::State& state) {
  tetcast::CellMesh mesh = hex_mesh(int(state.range(0)));
  tetcast::DataArray field{"field", 1, std::vector<double>(mesh.point_count())};
  for (size_t p = 0; p < mesh.point_count(); ++p) field.values[p] = std::sin(mesh.x[p]) + mesh.z[p];
  mesh.point_data.push_back(std::move(field));
  for (auto _ : state) {
    tetcast::TetMesh t = tetcast::TetMesh::from_cells(mesh);
    benchmark::DoNotOptimize(t.tets.data());
  }
  state.counters["Mcells/s"] =
      benchmark::Counter(double(mesh.cell_count()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_from_cells_hexahedra)->Arg(171)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
