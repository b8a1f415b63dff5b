// TetMesh construction and validation.
#include "tetcast/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "tetcast/error.hpp"

namespace tetcast {

namespace {

// "FILE: ", or nothing for a mesh made in memory (whose source is no file).
std::string prefix(const TetMesh& mesh) {
  return mesh.source.empty() || mesh.source == "<memory>" ? "" : mesh.source + ": ";
}

[[noreturn]] void fail(const TetMesh& mesh, const std::string& what) {
  throw Error(prefix(mesh) + what);
}

void check_sizes(const TetMesh& mesh) {
  const size_t n = mesh.x.size();
  if (mesh.y.size() != n || mesh.z.size() != n)
    fail(mesh, "coordinate arrays differ in length (x " + std::to_string(n) + ", y " +
                   std::to_string(mesh.y.size()) + ", z " + std::to_string(mesh.z.size()) + ")");
  if (mesh.scalar.size() != n)
    fail(mesh, "there are " + std::to_string(n) + " points but " +
                   std::to_string(mesh.scalar.size()) + " scalar values");
  if (mesh.tets.size() % 4 != 0)
    fail(mesh, "the tet index array has " + std::to_string(mesh.tets.size()) +
                   " entries, not a multiple of 4");
  if (!mesh.cell_scalar.empty() && mesh.cell_scalar.size() != mesh.tet_count())
    fail(mesh, "there are " + std::to_string(mesh.tet_count()) + " tets but " +
                   std::to_string(mesh.cell_scalar.size()) + " cell scalar values");
  if (!mesh.tet_cell.empty() && mesh.tet_cell.size() != mesh.tet_count())
    fail(mesh, "there are " + std::to_string(mesh.tet_count()) + " tets but " +
                   std::to_string(mesh.tet_cell.size()) + " source cells");
  // Point indices are uint32, so the last one must be representable.
  if (n > std::numeric_limits<uint32_t>::max())
    fail(mesh, "too many points (" + std::to_string(n) + "), the limit is 2^32-1");
}

const char* non_finite_name(double v) { return std::isnan(v) ? "NaN" : "Inf"; }

void check_finite(const TetMesh& mesh) {
  static constexpr const char* axis[3] = {"x", "y", "z"};
  const std::vector<double>* coords[3] = {&mesh.x, &mesh.y, &mesh.z};
  for (size_t i = 0; i < mesh.x.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const double v = (*coords[a])[i];
      if (!std::isfinite(v))
        fail(mesh, "point " + std::to_string(i) + ": coordinate " + axis[a] + " is " + non_finite_name(v));
    }
    // NaN is no value: Prep.I leaves out the tets it touches (transparent).
    // An infinite value has no place on a colour map.
    if (std::isinf(mesh.scalar[i]))
      fail(mesh, "point " + std::to_string(i) + ": the scalar \"" + mesh.scalar_name + "\" is infinite");
  }
  for (size_t t = 0; t < mesh.cell_scalar.size(); ++t)
    if (std::isinf(mesh.cell_scalar[t]))
      fail(mesh, "cell " + std::to_string(mesh.tet_cell.empty() ? t : mesh.tet_cell[t]) + ": the scalar \"" +
                     mesh.scalar_name + "\" is infinite");
}

void check_indices(const TetMesh& mesh) {
  const size_t n = mesh.x.size();
  for (size_t t = 0; t < mesh.tet_count(); ++t)
    for (int c = 0; c < 4; ++c) {
      const uint32_t p = mesh.tets[4 * t + c];
      if (p >= n)
        fail(mesh, "tet " + std::to_string(t) + " has point index " + std::to_string(p) +
                       " but there are " + std::to_string(n) + " points (out of range)");
    }
}

}  // namespace

TetMesh TetMesh::from_arrays(std::span<const double> xyz, std::span<const uint32_t> tets,
                             std::span<const double> scalars, std::string source) {
  TetMesh mesh;
  mesh.source = std::move(source);
  if (xyz.size() % 3 != 0)
    fail(mesh, "the coordinate array has " + std::to_string(xyz.size()) +
                   " entries, not a multiple of 3");
  const size_t n = xyz.size() / 3;
  mesh.x.resize(n);
  mesh.y.resize(n);
  mesh.z.resize(n);
  for (size_t i = 0; i < n; ++i) {
    mesh.x[i] = xyz[3 * i];
    mesh.y[i] = xyz[3 * i + 1];
    mesh.z[i] = xyz[3 * i + 2];
  }
  mesh.scalar.assign(scalars.begin(), scalars.end());
  mesh.tets.assign(tets.begin(), tets.end());
  validate_mesh(mesh);
  return mesh;
}

void validate_mesh(const TetMesh& mesh) {
  check_sizes(mesh);
  check_finite(mesh);
  check_indices(mesh);
}

double total_volume(const TetMesh& mesh) {
  auto volume_of = [&](size_t t) {
    const uint32_t* v = &mesh.tets[4 * t];
    double e[3][3];
    for (int r = 0; r < 3; ++r) {
      e[r][0] = mesh.x[v[r + 1]] - mesh.x[v[0]];
      e[r][1] = mesh.y[v[r + 1]] - mesh.y[v[0]];
      e[r][2] = mesh.z[v[r + 1]] - mesh.z[v[0]];
    }
    return std::abs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                    e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                    e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) / 6;
  };
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, mesh.tet_count(), 1 << 14), 0.0,
      [&](const tbb::blocked_range<size_t>& r, double sum) {
        for (size_t t = r.begin(); t != r.end(); ++t) sum += volume_of(t);
        return sum;
      },
      std::plus<double>());
}

Bounds mesh_bounds(const TetMesh& mesh) {
  Bounds b;
  if (mesh.x.empty()) return b;
  const std::vector<double>* coords[3] = {&mesh.x, &mesh.y, &mesh.z};
  for (int a = 0; a < 3; ++a) {
    const auto [lo, hi] = std::minmax_element(coords[a]->begin(), coords[a]->end());
    b.lo[a] = *lo;
    b.hi[a] = *hi;
  }
  return b;
}

}  // namespace tetcast
