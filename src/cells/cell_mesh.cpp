// CellMesh: building, merging pieces, welding, validation.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <unordered_map>

#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"

namespace tetcast {

namespace {

struct TypeFacts {
  uint8_t type;
  const char* name;
  int8_t dimension;
};

// Names as VTK's vtkCellTypes::GetClassNameFromTypeId spells them, less "vtk".
constexpr TypeFacts kTypes[] = {
    {kEmptyCell, "empty cell", 0},
    {kVertex, "vertex", 0},
    {kPolyVertex, "poly vertex", 0},
    {kLine, "line", 1},
    {kPolyLine, "poly line", 1},
    {kTriangle, "triangle", 2},
    {kTriangleStrip, "triangle strip", 2},
    {kPolygon, "polygon", 2},
    {kPixel, "pixel", 2},
    {kQuad, "quad", 2},
    {kTetra, "tetra", 3},
    {kVoxel, "voxel", 3},
    {kHexahedron, "hexahedron", 3},
    {kWedge, "wedge", 3},
    {kPyramid, "pyramid", 3},
    {kPentagonalPrism, "pentagonal prism", 3},
    {kHexagonalPrism, "hexagonal prism", 3},
    {kQuadraticEdge, "quadratic edge", 1},
    {kQuadraticTriangle, "quadratic triangle", 2},
    {kQuadraticQuad, "quadratic quad", 2},
    {kQuadraticTetra, "quadratic tetra", 3},
    {kQuadraticHexahedron, "quadratic hexahedron", 3},
    {kQuadraticWedge, "quadratic wedge", 3},
    {kQuadraticPyramid, "quadratic pyramid", 3},
    {kBiquadraticQuad, "biquadratic quad", 2},
    {kTriquadraticHexahedron, "triquadratic hexahedron", 3},
    {kQuadraticLinearQuad, "quadratic linear quad", 2},
    {kQuadraticLinearWedge, "quadratic linear wedge", 3},
    {kBiquadraticQuadraticWedge, "biquadratic quadratic wedge", 3},
    {kBiquadraticQuadraticHexahedron, "biquadratic quadratic hexahedron", 3},
    {kBiquadraticTriangle, "biquadratic triangle", 2},
    {kCubicLine, "cubic line", 1},
    {kQuadraticPolygon, "quadratic polygon", 2},
    {kTriquadraticPyramid, "triquadratic pyramid", 3},
    {kConvexPointSet, "convex point set", 3},
    {kPolyhedron, "polyhedron", 3},
    {kLagrangeCurve, "Lagrange curve", 1},
    {kLagrangeTriangle, "Lagrange triangle", 2},
    {kLagrangeQuadrilateral, "Lagrange quadrilateral", 2},
    {kLagrangeTetrahedron, "Lagrange tetrahedron", 3},
    {kLagrangeHexahedron, "Lagrange hexahedron", 3},
    {kLagrangeWedge, "Lagrange wedge", 3},
    {kLagrangePyramid, "Lagrange pyramid", 3},
    {kBezierCurve, "Bezier curve", 1},
    {kBezierTriangle, "Bezier triangle", 2},
    {kBezierQuadrilateral, "Bezier quadrilateral", 2},
    {kBezierTetrahedron, "Bezier tetrahedron", 3},
    {kBezierHexahedron, "Bezier hexahedron", 3},
    {kBezierWedge, "Bezier wedge", 3},
    {kBezierPyramid, "Bezier pyramid", 3},
};

// The entry of every type number (-1: none), so that the per-cell
// look-ups of the split and the validation are one load.
constexpr std::array<int8_t, 256> make_type_index() {
  std::array<int8_t, 256> index{};
  index.fill(-1);
  for (size_t k = 0; k < std::size(kTypes); ++k) index[kTypes[k].type] = int8_t(k);
  return index;
}
constexpr std::array<int8_t, 256> kTypeIndex = make_type_index();

const TypeFacts* find_type(int type) {
  if (type < 0 || type > 255 || kTypeIndex[size_t(type)] < 0) return nullptr;
  return &kTypes[size_t(kTypeIndex[size_t(type)])];
}

[[noreturn]] void fail(const CellMesh& mesh, const std::string& what) {
  throw Error(mesh.source + ": " + what);
}

}  // namespace

const char* cell_type_name(int type) {
  const TypeFacts* t = find_type(type);
  return t ? t->name : nullptr;
}

int cell_dimension(int type) {
  const TypeFacts* t = find_type(type);
  return t ? t->dimension : -1;
}

size_t CellMesh::cell_count() const {
  if (structured()) {
    size_t n = 1;
    for (int d : structured_dims) n *= size_t(std::max(d - 1, 0));
    return n;
  }
  return types.size();
}

void CellMesh::add_point(double px, double py, double pz) {
  x.push_back(px);
  y.push_back(py);
  z.push_back(pz);
}

void CellMesh::add_cell(uint8_t type, std::span<const uint32_t> points) {
  types.push_back(type);
  connectivity.insert(connectivity.end(), points.begin(), points.end());
  offsets.push_back(connectivity.size());
  if (!face_offsets.empty()) face_offsets.push_back(face_stream.size());
}

void CellMesh::add_polyhedron(std::span<const uint32_t> points, std::span<const uint32_t> faces) {
  if (face_offsets.empty()) face_offsets.assign(types.size() + 1, 0);
  types.push_back(kPolyhedron);
  connectivity.insert(connectivity.end(), points.begin(), points.end());
  offsets.push_back(connectivity.size());
  face_stream.insert(face_stream.end(), faces.begin(), faces.end());
  face_offsets.push_back(face_stream.size());
}

void CellMesh::make_explicit() {
  if (!structured()) return;
  // Plain ints, not a structured binding: clang 14 cannot capture those.
  const int ni = structured_dims[0], nj = structured_dims[1], nk = structured_dims[2];
  structured_dims = {0, 0, 0};
  const size_t cells = size_t(ni - 1) * size_t(nj - 1) * size_t(nk - 1);
  types.assign(cells, kHexahedron);
  connectivity.resize(8 * cells);
  offsets.resize(cells + 1);
  size_t c = 0;
  for (int k = 0; k + 1 < nk; ++k)
    for (int j = 0; j + 1 < nj; ++j)
      for (int i = 0; i + 1 < ni; ++i, ++c) {
        auto id = [&](int di, int dj, int dk) {
          return uint32_t(size_t(i + di) + size_t(ni) * (size_t(j + dj) + size_t(nj) * size_t(k + dk)));
        };
        const uint32_t hex[8] = {id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0),
                                 id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)};
        std::copy_n(hex, 8, &connectivity[8 * c]);
        offsets[c] = 8 * c;
      }
  offsets[cells] = 8 * cells;
}

namespace {

// Keeps the arrays of `into` that `piece` has too (same name and
// components), appending the piece's values; warns about the others.
void append_arrays(std::vector<DataArray>& into, std::vector<DataArray>&& from, bool first,
                   const char* kind, CellMesh& mesh) {
  if (first) {
    into = std::move(from);
    return;
  }
  std::vector<DataArray> kept;
  for (DataArray& a : into) {
    auto match = std::find_if(from.begin(), from.end(), [&](const DataArray& b) {
      return b.name == a.name && b.components == a.components;
    });
    if (match == from.end()) {
      mesh.warnings.push_back(mesh.source + ": " + kind + " array \"" + a.name +
                              "\" is missing from some pieces and was dropped");
      continue;
    }
    a.values.insert(a.values.end(), match->values.begin(), match->values.end());
    kept.push_back(std::move(a));
  }
  into = std::move(kept);
}

}  // namespace

void append_piece(CellMesh& mesh, CellMesh&& piece) {
  piece.make_explicit();
  mesh.make_explicit();
  const bool first = mesh.x.empty() && mesh.types.empty();
  const uint64_t base = mesh.x.size();
  if (base + piece.x.size() > std::numeric_limits<uint32_t>::max())
    fail(mesh, "the pieces together have more than 2^32-1 points");
  mesh.x.insert(mesh.x.end(), piece.x.begin(), piece.x.end());
  mesh.y.insert(mesh.y.end(), piece.y.begin(), piece.y.end());
  mesh.z.insert(mesh.z.end(), piece.z.begin(), piece.z.end());
  const bool polyhedra = !mesh.face_offsets.empty() || !piece.face_offsets.empty();
  if (polyhedra && mesh.face_offsets.empty()) mesh.face_offsets.assign(mesh.types.size() + 1, 0);
  for (size_t c = 0; c < piece.types.size(); ++c) {
    mesh.types.push_back(piece.types[c]);
    for (uint64_t k = piece.offsets[c]; k < piece.offsets[c + 1]; ++k)
      mesh.connectivity.push_back(uint32_t(piece.connectivity[k] + base));
    mesh.offsets.push_back(mesh.connectivity.size());
    if (!polyhedra) continue;
    if (!piece.face_offsets.empty()) {
      // The face stream: counts stay, point ids move by the base.
      const uint64_t b = piece.face_offsets[c], e = piece.face_offsets[c + 1];
      for (uint64_t k = b; k < e;) {
        const uint32_t n = piece.face_stream[k++];
        mesh.face_stream.push_back(n);
        for (uint32_t i = 0; i < n && k < e; ++i) mesh.face_stream.push_back(uint32_t(piece.face_stream[k++] + base));
      }
    }
    mesh.face_offsets.push_back(mesh.face_stream.size());
  }
  append_arrays(mesh.point_data, std::move(piece.point_data), first, "point", mesh);
  append_arrays(mesh.cell_data, std::move(piece.cell_data), first, "cell", mesh);
  if (mesh.active_scalars.empty()) mesh.active_scalars = piece.active_scalars;
  if (mesh.times.empty()) {
    mesh.times = piece.times;
    mesh.time_step = piece.time_step;
  }
  for (std::string& w : piece.warnings) mesh.warnings.push_back(std::move(w));
}

size_t weld_points(CellMesh& mesh) {
  mesh.make_explicit();
  const size_t n = mesh.x.size();
  struct Key {
    double x, y, z;
    bool operator==(const Key& o) const {
      return std::memcmp(this, &o, sizeof(Key)) == 0;
    }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      uint64_t b[3];
      std::memcpy(b, &k, sizeof b);
      return size_t((b[0] * 0x9E3779B97F4A7C15ull) ^ (b[1] * 0xC2B2AE3D27D4EB4Full) ^ (b[2] * 0x165667B19E3779F9ull));
    }
  };
  std::unordered_map<Key, uint32_t, Hash> first;
  first.reserve(n);
  std::vector<uint32_t> new_id(n);
  std::vector<uint32_t> kept;  // old index of each new point
  for (size_t i = 0; i < n; ++i) {
    // -0.0 and 0.0 are the same place.
    const Key k{mesh.x[i] + 0.0, mesh.y[i] + 0.0, mesh.z[i] + 0.0};
    auto [it, inserted] = first.try_emplace(k, uint32_t(kept.size()));
    if (inserted) kept.push_back(uint32_t(i));
    new_id[i] = it->second;
  }
  const size_t removed = n - kept.size();
  if (removed == 0) return 0;
  for (uint32_t& p : mesh.connectivity) p = new_id[p];
  if (!mesh.face_offsets.empty()) {
    for (size_t c = 0; c < mesh.types.size(); ++c)
      for (uint64_t k = mesh.face_offsets[c]; k < mesh.face_offsets[c + 1];) {
        const uint32_t count = mesh.face_stream[k++];
        for (uint32_t i = 0; i < count && k < mesh.face_offsets[c + 1]; ++i, ++k)
          mesh.face_stream[k] = new_id[mesh.face_stream[k]];
      }
  }
  auto gather = [&](std::vector<double>& v, int components) {
    std::vector<double> out(kept.size() * size_t(components));
    for (size_t i = 0; i < kept.size(); ++i)
      for (int c = 0; c < components; ++c) out[i * components + c] = v[size_t(kept[i]) * components + c];
    v.swap(out);
  };
  gather(mesh.x, 1);
  gather(mesh.y, 1);
  gather(mesh.z, 1);
  for (DataArray& a : mesh.point_data) gather(a.values, a.components);
  return removed;
}

void validate_cells(const CellMesh& mesh) {
  const size_t n = mesh.x.size();
  if (mesh.y.size() != n || mesh.z.size() != n) fail(mesh, "coordinate arrays differ in length");
  if (n > std::numeric_limits<uint32_t>::max()) fail(mesh, "more than 2^32-1 points");
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(mesh.x[i]) || !std::isfinite(mesh.y[i]) || !std::isfinite(mesh.z[i]))
      fail(mesh, "point " + std::to_string(i) + " has a coordinate that is not finite");
  const size_t cells = mesh.cell_count();
  if (mesh.structured()) {
    if (!mesh.types.empty()) fail(mesh, "a structured block cannot also have explicit cells");
    const auto [ni, nj, nk] = mesh.structured_dims;
    if (ni < 1 || nj < 1 || nk < 1 || uint64_t(ni) * uint64_t(nj) * uint64_t(nk) != n)
      fail(mesh, "structured dimensions " + std::to_string(ni) + " x " + std::to_string(nj) + " x " +
                     std::to_string(nk) + " do not match the " + std::to_string(n) + " points");
  } else {
    if (mesh.offsets.size() != cells + 1 || mesh.offsets[0] != 0 ||
        mesh.offsets.back() != mesh.connectivity.size())
      fail(mesh, "cell offsets do not match the connectivity");
    for (size_t c = 0; c < cells; ++c) {
      if (mesh.offsets[c + 1] < mesh.offsets[c]) fail(mesh, "cell " + std::to_string(c) + ": offsets decrease");
      if (cell_dimension(mesh.types[c]) < 0)
        fail(mesh, "cell " + std::to_string(c) + " has unknown cell type " + std::to_string(mesh.types[c]));
    }
    for (size_t k = 0; k < mesh.connectivity.size(); ++k)
      if (mesh.connectivity[k] >= n) {
        const size_t c = size_t(std::upper_bound(mesh.offsets.begin(), mesh.offsets.end(), k) - mesh.offsets.begin()) - 1;
        fail(mesh, "cell " + std::to_string(c) + " has point id " + std::to_string(mesh.connectivity[k]) +
                       " but there are " + std::to_string(n) + " points (out of range)");
      }
    if (!mesh.face_offsets.empty()) {
      // The faces' point ids are checked by the split (counts and ids interleave).
      if (mesh.face_offsets.size() != cells + 1 || mesh.face_offsets.back() != mesh.face_stream.size())
        fail(mesh, "polyhedron face offsets do not match the face stream");
    }
  }
  auto check_arrays = [&](const std::vector<DataArray>& arrays, size_t tuples, const char* kind) {
    for (const DataArray& a : arrays) {
      if (a.components < 1) fail(mesh, std::string(kind) + " array \"" + a.name + "\" has no components");
      if (a.values.size() != tuples * size_t(a.components))
        fail(mesh, std::string(kind) + " array \"" + a.name + "\" has " + std::to_string(a.values.size()) +
                       " values; " + std::to_string(tuples) + " " + kind + "s of " +
                       std::to_string(a.components) + " components need " +
                       std::to_string(tuples * size_t(a.components)));
    }
  };
  check_arrays(mesh.point_data, n, "point");
  check_arrays(mesh.cell_data, cells, "cell");
}

}  // namespace tetcast
