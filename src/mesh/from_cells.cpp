// TetMesh::from_cells: the rendered scalar chosen from the file's arrays,
// and the tetrahedralisation stage applied.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"
#include "tetcast/mesh.hpp"
#include "progress/meter.hpp"
#include "tetrahedralize/tetrahedralize.hpp"

namespace tetcast {
namespace {

// -1 = magnitude, else the component.
struct ArrayPick {
  const DataArray* array = nullptr;
  bool cell = false;
  int component = -1;
  std::string component_name;  // as given: "", "magnitude", "x", ... or a number
};

double tuple_value(const DataArray& a, size_t i, int component) {
  if (a.components == 1) return a.values[i];
  if (component >= 0) return a.values[i * size_t(a.components) + size_t(component)];
  double s = 0;
  for (int c = 0; c < a.components; ++c) {
    const double v = a.values[i * size_t(a.components) + size_t(c)];
    s += v * v;
  }
  return std::sqrt(s);
}

std::string list_arrays(const CellMesh& m) {
  std::string s;
  auto add = [&](const std::vector<DataArray>& arrays, const char* kind) {
    for (const DataArray& a : arrays) {
      s += (s.empty() ? "" : ", ") + a.name + " (" + kind;
      if (a.components > 1) s += ", " + std::to_string(a.components) + " components";
      s += ")";
    }
  };
  add(m.point_data, "point");
  add(m.cell_data, "cell");
  return s.empty() ? "the file has no arrays" : "the arrays are: " + s;
}

const DataArray* find_array(const std::vector<DataArray>& arrays, const std::string& name) {
  for (const DataArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

int parse_component(const CellMesh& m, const DataArray& a, const std::string& spec) {
  if (spec.empty() || spec == "magnitude") return -1;
  int c = -1;
  if (spec == "x" || spec == "X") c = 0;
  else if (spec == "y" || spec == "Y") c = 1;
  else if (spec == "z" || spec == "Z") c = 2;
  else {
    auto [p, ec] = std::from_chars(spec.data(), spec.data() + spec.size(), c);
    if (ec != std::errc() || p != spec.data() + spec.size()) c = -2;
  }
  if (c < 0 || c >= a.components)
    throw Error(m.source + ": array \"" + a.name + "\" has " + std::to_string(a.components) +
                " component" + (a.components == 1 ? "" : "s") + "; \"" + spec +
                "\" is not one of them (use x, y, z, a number from 0, or magnitude)");
  return c;
}

ArrayPick pick_array(const CellMesh& m, const std::string& spec) {
  ArrayPick pick;
  std::string name = spec, component;
  auto find = [&](const std::string& n) {
    if (const DataArray* a = find_array(m.point_data, n)) return std::pair{a, false};
    if (const DataArray* a = find_array(m.cell_data, n)) return std::pair{a, true};
    return std::pair<const DataArray*, bool>{nullptr, false};
  };
  if (name.empty()) {
    if (!m.active_scalars.empty()) std::tie(pick.array, pick.cell) = find(m.active_scalars);
    if (!pick.array && !m.point_data.empty()) pick.array = &m.point_data.front();
    if (!pick.array && !m.cell_data.empty()) {
      pick.array = &m.cell_data.front();
      pick.cell = true;
    }
    if (pick.array && pick.array->components > 1) pick.component_name = "magnitude";
    return pick;
  }
  std::tie(pick.array, pick.cell) = find(name);
  const size_t colon = name.rfind(':');
  if (!pick.array && colon != std::string::npos) {
    component = name.substr(colon + 1);
    name.resize(colon);
    std::tie(pick.array, pick.cell) = find(name);
  }
  if (!pick.array) throw Error(m.source + ": no array named \"" + name + "\"; " + list_arrays(m));
  pick.component = parse_component(m, *pick.array, component);
  pick.component_name = pick.array->components > 1 && component.empty() ? "magnitude" : component;
  return pick;
}

std::vector<ArraySummary> summarise(const CellMesh& m) {
  std::vector<ArraySummary> out;
  auto add = [&](const std::vector<DataArray>& arrays, bool cell) {
    for (const DataArray& a : arrays) {
      ArraySummary s{a.name, cell, a.components, 0, 0};
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (size_t i = 0; i < a.tuples(); ++i) {
        const double v = tuple_value(a, i, -1);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      if (a.tuples()) s.lo = lo, s.hi = hi;
      out.push_back(s);
    }
  };
  add(m.point_data, false);
  add(m.cell_data, true);
  return out;
}

// Mean of the cell values over the 3D cells around each point.
// `points` counts the split's added points too; they follow the file's.
// `tets`: the split's, which are the cells' connectivity where the split
// took it (split::take_tets).
std::vector<double> cells_to_points(const CellMesh& m, const split::TetSplit& s, const std::vector<uint32_t>& tets,
                                    const DataArray& a, int component, size_t points) {
  const size_t file_points = points - s.added_cell.size();
  std::vector<double> sum;
  std::vector<uint32_t> n;
  memory::assign_huge(sum, points, 0.0);
  memory::assign_huge(n, points, 0u);
  auto add = [&](uint32_t p, double v) {
    sum[p] += v;
    ++n[p];
  };
  if (m.structured()) {
    const auto [ni, nj, nk] = m.structured_dims;
    size_t c = 0;
    for (int k = 0; k + 1 < nk; ++k)
      for (int j = 0; j + 1 < nj; ++j)
        for (int i = 0; i + 1 < ni; ++i, ++c) {
          const double v = tuple_value(a, c, component);
          for (int corner = 0; corner < 8; ++corner)
            add(uint32_t((i + (corner & 1)) + size_t(ni) * ((j + (corner >> 1 & 1)) + size_t(nj) * (k + (corner >> 2)))), v);
        }
  } else {
    const std::vector<uint32_t>& connectivity = m.connectivity.empty() ? tets : m.connectivity;
    for (size_t c = 0; c < m.types.size(); ++c) {
      if (cell_dimension(m.types[c]) < 3) continue;
      const double v = tuple_value(a, c, component);
      for (uint64_t k = m.offsets[c]; k < m.offsets[c + 1]; ++k) add(connectivity[k], v);
    }
    for (size_t q = 0; q < s.added_cell.size(); ++q) add(uint32_t(file_points + q), tuple_value(a, s.added_cell[q], component));
  }
  for (size_t p = 0; p < points; ++p) sum[p] = n[p] ? sum[p] / n[p] : 0;
  return sum;
}

double mean_cell_size(const TetMesh& mesh, size_t cells3d) {
  return cells3d ? std::cbrt(total_volume(mesh) / double(cells3d)) : 0;
}

}  // namespace

namespace {

TetMesh split_cells(const CellMesh& cells, const ScalarSelection& selection, CellMesh* points_donor,
                    progress::Meter* meter) {
  validate_cells(cells);
  const ArrayPick pick = pick_array(cells, selection.name);
  split::TetSplit s = points_donor && split::tets_as_they_are(cells) ? split::take_tets(*points_donor)
                                                                     : split::tetrahedralize(cells, meter);

  TetMesh mesh;
  mesh.source = cells.source;
  const size_t n = cells.point_count(), added = s.added_x.size();
  if (points_donor) {
    mesh.x = std::move(points_donor->x);
    mesh.y = std::move(points_donor->y);
    mesh.z = std::move(points_donor->z);
  } else {
    mesh.x = memory::copy_huge<double>(cells.x.begin(), cells.x.end());
    mesh.y = memory::copy_huge<double>(cells.y.begin(), cells.y.end());
    mesh.z = memory::copy_huge<double>(cells.z.begin(), cells.z.end());
  }
  mesh.x.insert(mesh.x.end(), s.added_x.begin(), s.added_x.end());
  mesh.y.insert(mesh.y.end(), s.added_y.begin(), s.added_y.end());
  mesh.z.insert(mesh.z.end(), s.added_z.begin(), s.added_z.end());
  mesh.tets = std::move(s.tets);
  mesh.tet_cell = std::move(s.tet_cell);

  MeshOrigin& o = mesh.origin;
  o.format = cells.format;
  o.cell_types = s.cell_types;
  o.cells = cells.cell_count();
  o.skipped_cells = s.skipped_cells;
  o.higher_order_cells = s.higher_order_cells;
  o.added_points = added;
  o.dropped_tets = s.dropped_tets;
  o.arrays = summarise(cells);
  o.times = cells.times;
  o.time_step = cells.time_step;
  o.cell_data = selection.cell_data;
  o.warnings = cells.warnings;
  if (s.skipped_cells)
    o.warnings.push_back(cells.source + ": skipped " + std::to_string(s.skipped_cells) +
                         " cells of fewer than 3 dimensions (points, lines, surfaces)");
  if (s.dropped_tets)
    o.warnings.push_back(cells.source + ": " + std::to_string(s.dropped_tets) +
                         " tets of collapsed cells (repeated points) were left out");
  const size_t total = n + added;
  if (!pick.array) {
    memory::assign_huge(mesh.scalar, total, 0.0);
    mesh.scalar_name = "";
    o.warnings.push_back(cells.source + ": the file has no point or cell arrays; the scalar is 0 everywhere");
  } else {
    const DataArray& a = *pick.array;
    mesh.scalar_name = a.name;
    o.scalar_component = pick.component_name;
    o.cell_scalar = pick.cell;
    if (!pick.cell) {
      memory::resize_huge(mesh.scalar, total);
      for (size_t p = 0; p < n; ++p) mesh.scalar[p] = tuple_value(a, p, pick.component);
      // A polyhedron's centre takes the mean of its points' values.
      for (size_t q = 0; q < added; ++q) {
        const uint32_t c = s.added_cell[q];
        double sum = 0;
        for (uint64_t k = cells.offsets[c]; k < cells.offsets[c + 1]; ++k) sum += mesh.scalar[cells.connectivity[k]];
        mesh.scalar[n + q] = sum / double(cells.offsets[c + 1] - cells.offsets[c]);
      }
    } else {
      mesh.scalar = cells_to_points(cells, s, mesh.tets, a, pick.component, total);
      if (selection.cell_data == CellDataMode::exact) {
        memory::resize_huge(mesh.cell_scalar, mesh.tet_count());
        for (size_t t = 0; t < mesh.tet_count(); ++t) mesh.cell_scalar[t] = tuple_value(a, mesh.tet_cell[t], pick.component);
      }
    }
    // NaN is no value (Prep.I leaves its tets out), not part of the range.
    const std::vector<double>& used = mesh.cell_scalar.empty() ? mesh.scalar : mesh.cell_scalar;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double v : used)
      if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    if (lo == hi)
      o.warnings.push_back(cells.source + ": array \"" + a.name + "\" is constant (" + std::to_string(lo) +
                           ") on the rendered cells: the image will be one colour; " + list_arrays(cells));
  }
  o.mean_cell_size = mean_cell_size(mesh, o.cells - s.skipped_cells);
  validate_mesh(mesh);
  if (meter) meter->finish();
  return mesh;
}

}  // namespace

SelectedScalar select_scalar(const CellMesh& cells, const std::string& selection) {
  const ArrayPick pick = pick_array(cells, selection);
  if (!pick.array) throw Error(cells.source + ": the file has no point or cell arrays");
  SelectedScalar out;
  out.cell = pick.cell;
  out.name = pick.array->name;
  out.component = pick.component_name;
  memory::resize_huge(out.values, pick.array->tuples());
  for (size_t i = 0; i < out.values.size(); ++i) out.values[i] = tuple_value(*pick.array, i, pick.component);
  return out;
}

TetMesh TetMesh::from_cells(const CellMesh& cells, const ScalarSelection& selection) {
  return split_cells(cells, selection, nullptr, nullptr);
}

TetMesh TetMesh::from_cells(CellMesh&& cells, const ScalarSelection& selection) {
  return split_cells(cells, selection, &cells, nullptr);
}

TetMesh TetMesh::from_cells(CellMesh&& cells, const ScalarSelection& selection, const Progress& progress) {
  progress::Meter meter(&progress, "split");
  return split_cells(cells, selection, &cells, &meter);
}

}  // namespace tetcast
