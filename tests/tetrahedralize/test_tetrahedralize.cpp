// The tetrahedralisation stage: conformity of the split for every cell type
// and every diagonal configuration, volumes, cell data, and images of
// hexahedral and mixed meshes against the brute-force reference.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "reference/brute_force.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "tetrahedralize/cell_shapes.hpp"

namespace tetcast {
namespace {

// The faces of a cell as point-id lists (independent of the split's tables
// for the types tested here, written out from VTK's documented orders).
std::vector<std::vector<uint32_t>> cell_faces(const CellMesh& m, size_t c) {
  const uint32_t* p = &m.connectivity[m.offsets[c]];
  auto faces = [&](std::initializer_list<std::initializer_list<int>> list) {
    std::vector<std::vector<uint32_t>> out;
    for (auto f : list) {
      std::vector<uint32_t> face;
      for (int k : f) face.push_back(p[k]);
      out.push_back(face);
    }
    return out;
  };
  switch (m.types[c]) {
    case kTetra: return faces({{0, 1, 2}, {0, 1, 3}, {1, 2, 3}, {0, 2, 3}});
    case kHexahedron:
      return faces({{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}});
    case kVoxel:
      return faces({{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {1, 3, 7, 5}, {3, 2, 6, 7}, {2, 0, 4, 6}});
    case kWedge: return faces({{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}});
    case kPyramid: return faces({{0, 1, 2, 3}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}});
    case kPentagonalPrism:
      return faces({{0, 1, 2, 3, 4}, {5, 6, 7, 8, 9}, {0, 1, 6, 5}, {1, 2, 7, 6}, {2, 3, 8, 7}, {3, 4, 9, 8}, {4, 0, 5, 9}});
    case kHexagonalPrism:
      return faces({{0, 1, 2, 3, 4, 5}, {6, 7, 8, 9, 10, 11}, {0, 1, 7, 6}, {1, 2, 8, 7}, {2, 3, 9, 8},
                    {3, 4, 10, 9}, {4, 5, 11, 10}, {5, 0, 6, 11}});
    case kPolyhedron: {
      std::vector<std::vector<uint32_t>> out;
      for (uint64_t k = m.face_offsets[c]; k < m.face_offsets[c + 1];) {
        const uint32_t n = m.face_stream[k++];
        out.emplace_back(m.face_stream.begin() + long(k), m.face_stream.begin() + long(k + n));
        k += n;
      }
      return out;
    }
    default: ADD_FAILURE() << "no face list for type " << int(m.types[c]); return {};
  }
}

// Boundary triangles a conforming split must have: every boundary polygon
// of n points gives n - 2 triangles.
uint64_t expected_boundary_triangles(const CellMesh& m) {
  std::map<std::vector<uint32_t>, int> uses;
  std::map<std::vector<uint32_t>, size_t> size;
  for (size_t c = 0; c < m.cell_count(); ++c)
    for (std::vector<uint32_t> f : cell_faces(m, c)) {
      const size_t n = f.size();
      std::sort(f.begin(), f.end());
      ++uses[f];
      size[f] = n;
    }
  uint64_t b = 0;
  for (const auto& [f, n] : uses) {
    EXPECT_LE(n, 2) << "the test mesh itself is non-manifold";
    if (n == 1) b += size[f] - 2;
  }
  return b;
}

double tet_volume(const TetMesh& m, size_t t) {
  const uint32_t* v = &m.tets[4 * t];
  double e[3][3];
  for (int r = 0; r < 3; ++r) {
    e[r][0] = m.x[v[r + 1]] - m.x[v[0]];
    e[r][1] = m.y[v[r + 1]] - m.y[v[0]];
    e[r][2] = m.z[v[r + 1]] - m.z[v[0]];
  }
  return (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
          e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) / 6;
}

double summed_tet_volume(const TetMesh& m) {
  double v = 0;
  for (size_t t = 0; t < m.tet_count(); ++t) v += std::abs(tet_volume(m, t));
  return v;
}

// Renumbers the points at random (so every diagonal configuration occurs).
void shuffle_points(CellMesh& m, std::mt19937& rng) {
  std::vector<uint32_t> perm(m.point_count());
  std::iota(perm.begin(), perm.end(), 0u);
  std::shuffle(perm.begin(), perm.end(), rng);
  CellMesh out = m;
  for (size_t p = 0; p < perm.size(); ++p) {
    out.x[perm[p]] = m.x[p];
    out.y[perm[p]] = m.y[p];
    out.z[perm[p]] = m.z[p];
    for (size_t a = 0; a < m.point_data.size(); ++a) {
      const int nc = m.point_data[a].components;
      for (int c = 0; c < nc; ++c) out.point_data[a].values[perm[p] * nc + c] = m.point_data[a].values[p * nc + c];
    }
  }
  for (uint32_t& p : out.connectivity) p = perm[p];
  if (!out.face_offsets.empty())
    for (size_t c = 0; c < out.types.size(); ++c)
      for (uint64_t k = out.face_offsets[c]; k < out.face_offsets[c + 1];) {
        const uint32_t n = out.face_stream[k++];
        for (uint32_t i = 0; i < n; ++i, ++k) out.face_stream[k] = perm[out.face_stream[k]];
      }
  m = std::move(out);
}

double smooth(double x, double y, double z) { return std::sin(1.3 * x + 0.2) + std::cos(1.9 * y - 0.4 * z) + 0.3 * x * z; }

void add_point_field(CellMesh& m) {
  DataArray a{"field", 1, {}};
  for (size_t p = 0; p < m.point_count(); ++p) a.values.push_back(smooth(m.x[p], m.y[p], m.z[p]));
  m.point_data.push_back(std::move(a));
}

// A grid of n^3 unit cells in [0, n]^3; `cell(i, j, k, corner ids)` adds
// cell(s) for each grid cell (corners in VTK hexahedron order).
template <class AddCell>
CellMesh grid_cells(int n, AddCell&& cell, const std::string& name) {
  CellMesh m;
  m.source = name;
  auto id = [&](int i, int j, int k) { return uint32_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.add_point(i, j, k);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const uint32_t h[8] = {id(i, j, k),         id(i + 1, j, k),         id(i + 1, j + 1, k),
                               id(i, j + 1, k),     id(i, j, k + 1),         id(i + 1, j, k + 1),
                               id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        cell(m, i, j, k, h);
      }
  return m;
}

void add_hex(CellMesh& m, const uint32_t* h) { m.add_cell(kHexahedron, std::span<const uint32_t>(h, 8)); }

// The same grid cell as other types: two wedges, a voxel, a polyhedron.
void add_two_wedges(CellMesh& m, const uint32_t* h) {
  const uint32_t a[6] = {h[0], h[1], h[2], h[4], h[5], h[6]}, b[6] = {h[0], h[2], h[3], h[4], h[6], h[7]};
  m.add_cell(kWedge, a);
  m.add_cell(kWedge, b);
}
void add_voxel(CellMesh& m, const uint32_t* h) {
  const uint32_t v[8] = {h[0], h[1], h[3], h[2], h[4], h[5], h[7], h[6]};
  m.add_cell(kVoxel, v);
}
void add_hex_polyhedron(CellMesh& m, const uint32_t* h) {
  const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  std::vector<uint32_t> stream;
  for (const auto& f : faces) {
    stream.push_back(4);
    for (int k : f) stream.push_back(h[k]);
  }
  m.add_polyhedron(std::span<const uint32_t>(h, 8), stream);
}

CellMesh mixed_grid(int n, bool pyramids = true) {
  CellMesh m = grid_cells(
      n,
      // By columns, so that the wedges' triangles stack on triangles.
      [](CellMesh& mesh, int i, int j, int, const uint32_t* h) {
        switch ((i + 2 * j) % 4) {
          case 0: add_hex(mesh, h); break;
          case 1: add_two_wedges(mesh, h); break;
          case 2: add_voxel(mesh, h); break;
          default: add_hex_polyhedron(mesh, h); break;
        }
      },
      "mixed grid");
  // Pyramids on the top faces: their bases are quads shared with the cells below.
  const size_t cells = pyramids ? m.cell_count() : 0;
  for (size_t c = 0; c < cells; ++c) {
    const uint32_t* p = &m.connectivity[m.offsets[c]];
    if (m.types[c] != kHexahedron || m.z[p[4]] != n) continue;
    m.add_point(0.25 * (m.x[p[4]] + m.x[p[5]] + m.x[p[6]] + m.x[p[7]]),
                0.25 * (m.y[p[4]] + m.y[p[5]] + m.y[p[6]] + m.y[p[7]]), n + 0.5);
    const uint32_t pyr[5] = {p[4], p[5], p[6], p[7], uint32_t(m.point_count() - 1)};
    m.add_cell(kPyramid, pyr);
  }
  add_point_field(m);
  return m;
}

struct SplitFacts {
  uint64_t boundary = 0, tets = 0;
  double volume = 0;
};

SplitFacts split_and_prepare(const CellMesh& m) {
  TetMesh t = TetMesh::from_cells(m);
  SplitFacts f;
  f.volume = summed_tet_volume(t);
  auto pm = prepare(std::move(t));
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.dropped_degenerate, 0u) << m.source;
  EXPECT_EQ(info.folded_faces, 0u) << m.source;
  f.boundary = info.render_boundary_triangles;
  f.tets = info.render_tets;
  return f;
}

TEST(Tetrahedralize, HexGridConformsForAnyNumbering) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    CellMesh m = grid_cells(3, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex(mesh, h); }, "hex grid");
    shuffle_points(m, rng);
    const SplitFacts f = split_and_prepare(m);
    EXPECT_EQ(f.boundary, expected_boundary_triangles(m)) << "trial " << trial;
    EXPECT_EQ(f.boundary, 6u * 9u * 2u);  // 54 boundary quads
    EXPECT_EQ(f.tets, 27u * 6u);          // the cone from the smallest corner: 6 per hex
    EXPECT_NEAR(f.volume, 27.0, 1e-9);
  }
}

TEST(Tetrahedralize, EachCellTypeConformsForAnyNumbering) {
  using Add = void (*)(CellMesh&, const uint32_t*);
  const std::pair<const char*, Add> kinds[] = {{"wedges", &add_two_wedges}, {"voxels", &add_voxel},
                                               {"polyhedra", &add_hex_polyhedron}};
  std::mt19937 rng(13);
  for (const auto& kind : kinds)
    for (int trial = 0; trial < 20; ++trial) {
      // Not a structured binding: lambdas cannot capture one before clang 16.
      const char* name = kind.first;
      const Add add = kind.second;
      CellMesh m = grid_cells(3, [add](CellMesh& mesh, int, int, int, const uint32_t* h) { add(mesh, h); }, name);
      shuffle_points(m, rng);
      const SplitFacts f = split_and_prepare(m);
      EXPECT_EQ(f.boundary, expected_boundary_triangles(m)) << name << " trial " << trial;
      EXPECT_NEAR(f.volume, 27.0, 1e-9) << name;
    }
}

TEST(Tetrahedralize, MixedCellTypesConformForAnyNumbering) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    CellMesh m = mixed_grid(3, trial % 2);
    shuffle_points(m, rng);
    const SplitFacts f = split_and_prepare(m);
    EXPECT_EQ(f.boundary, expected_boundary_triangles(m)) << "trial " << trial;
    const double pyramids = double(std::count(m.types.begin(), m.types.end(), uint8_t(kPyramid)));
    EXPECT_NEAR(f.volume, 27.0 + pyramids * 0.5 / 3, 1e-9);
  }
}

// Two prisms stacked on a pentagon (or hexagon) and a hexahedron beside
// one of them: the polygon is fanned the same way from both sides.
void check_prisms(int sides, uint8_t type) {
  std::mt19937 rng(3 + sides);
  for (int trial = 0; trial < 60; ++trial) {
    CellMesh m;
    m.source = "prisms";
    for (int layer = 0; layer < 3; ++layer)
      for (int k = 0; k < sides; ++k) {
        const double a = 2 * M_PI * k / sides;
        m.add_point(std::cos(a), std::sin(a), layer);
      }
    for (int layer = 0; layer < 2; ++layer) {
      std::vector<uint32_t> p;
      for (int k = 0; k < 2 * sides; ++k) p.push_back(uint32_t(sides * layer + k));
      m.add_cell(type, p);
    }
    // A hexahedron on the outer quad 0-1-(s+1)-s of the lower prism.
    const double nx = std::cos(M_PI / sides), ny = std::sin(M_PI / sides);  // outward normal of edge 0-1
    const uint32_t base = uint32_t(m.point_count()), s0 = uint32_t(sides);
    for (uint32_t q : {0u, 1u, s0 + 1, s0}) m.add_point(m.x[q] + 0.5 * nx, m.y[q] + 0.5 * ny, m.z[q]);
    const uint32_t hex[8] = {0, base, base + 1, 1, s0, base + 3, base + 2, s0 + 1};
    m.add_cell(kHexahedron, hex);
    add_point_field(m);
    shuffle_points(m, rng);
    const SplitFacts f = split_and_prepare(m);
    EXPECT_EQ(f.boundary, expected_boundary_triangles(m)) << sides << " sides, trial " << trial;
    const double polygon = sides * 0.5 * std::sin(2 * M_PI / sides);
    const double edge = 2 * std::sin(M_PI / sides);
    EXPECT_NEAR(f.volume, 2 * polygon + 0.5 * edge, 1e-9);
  }
}

TEST(Tetrahedralize, PentagonalPrismsShareTheirPolygonAndQuads) { check_prisms(5, kPentagonalPrism); }
TEST(Tetrahedralize, HexagonalPrismsShareTheirPolygonAndQuads) { check_prisms(6, kHexagonalPrism); }

TEST(Tetrahedralize, HigherOrderCellsUseTheirCorners) {
  CellMesh m;
  m.source = "quadratic";
  for (double z : {0.0, 1.0})
    for (double y : {0.0, 1.0})
      for (double x : {0.0, 1.0}) m.add_point(x, y, z);
  // 12 mid-edge points after the corners (values do not matter for the split).
  for (int k = 0; k < 12; ++k) m.add_point(0.5, 0.5, 0.5);
  std::vector<uint32_t> ids = {0, 1, 3, 2, 4, 5, 7, 6};
  for (uint32_t k = 8; k < 20; ++k) ids.push_back(k);
  m.add_cell(kQuadraticHexahedron, ids);
  add_point_field(m);
  TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.tet_count(), 6u);
  EXPECT_EQ(t.origin.higher_order_cells, 1u);
  EXPECT_NEAR(summed_tet_volume(t), 1.0, 1e-12);
}

TEST(Tetrahedralize, CollapsedCellsLoseOnlyTheirFlatTets) {
  // A hexahedron with its top face collapsed to an edge is a wedge.
  CellMesh m;
  m.source = "collapsed";
  for (auto [x, y, z] : {std::array{0., 0., 0.}, {1., 0., 0.}, {1., 1., 0.}, {0., 1., 0.}, {0., 0., 1.}, {0., 1., 1.}})
    m.add_point(x, y, z);
  const uint32_t hex[8] = {0, 1, 2, 3, 4, 4, 5, 5};
  m.add_cell(kHexahedron, hex);
  add_point_field(m);
  TetMesh t = TetMesh::from_cells(m);
  EXPECT_GT(t.origin.dropped_tets, 0u);
  EXPECT_NEAR(summed_tet_volume(t), 0.5, 1e-12);
}

// A mesh of tets as they are: the split moved to the tets (from_cells of
// an rvalue) gives what the split of every cell gives (of a const mesh),
// with point and with cell data; a collapsed tet among them takes the
// whole split, which drops it.
TEST(Tetrahedralize, TetsTakenAsTheyAreEqualTheSplit) {
  CellMesh m;
  m.source = "tets";
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int p = 0; p < 40; ++p) m.add_point(u(rng), u(rng), u(rng));
  for (uint32_t c = 0; c < 60; ++c) {
    const uint32_t v[4] = {c % 40, (c + 3) % 40, (c + 7) % 40, (c + 13) % 40};
    m.add_cell(kTetra, v);
  }
  add_point_field(m);
  DataArray cell{"g", 1, {}};
  for (int c = 0; c < 60; ++c) cell.values.push_back(c * 0.5);
  m.cell_data.push_back(cell);
  for (const char* array : {"", "g"})
    for (CellDataMode mode : {CellDataMode::exact, CellDataMode::average}) {
      const TetMesh split = TetMesh::from_cells(m, {array, mode});
      const TetMesh taken = TetMesh::from_cells(CellMesh(m), {array, mode});
      EXPECT_EQ(taken.tets, split.tets) << array;
      EXPECT_EQ(taken.tet_cell, split.tet_cell) << array;
      EXPECT_EQ(taken.scalar, split.scalar) << array;
      EXPECT_EQ(taken.cell_scalar, split.cell_scalar) << array;
      EXPECT_EQ(taken.origin.cell_types, split.origin.cell_types) << array;
    }
  const uint32_t collapsed[4] = {1, 2, 2, 5};
  m.add_cell(kTetra, collapsed);
  m.cell_data[0].values.push_back(1);
  const TetMesh t = TetMesh::from_cells(std::move(m));
  EXPECT_EQ(t.origin.dropped_tets, 1u);
  EXPECT_EQ(t.tet_count(), 60u);
}

TEST(Tetrahedralize, LowerDimensionalCellsAreSkippedAndCounted) {
  CellMesh m = grid_cells(1, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex(mesh, h); }, "with faces");
  const uint32_t tri[3] = {0, 1, 2}, line[2] = {0, 1};
  m.add_cell(kTriangle, tri);
  m.add_cell(kLine, line);
  add_point_field(m);
  TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.origin.skipped_cells, 2u);
  EXPECT_EQ(t.tet_count(), 6u);
}

TEST(Tetrahedralize, RefusesMeshesWithoutVolumeAndOpenPolyhedra) {
  CellMesh flat;
  flat.source = "flat.vtu";
  for (int k = 0; k < 3; ++k) flat.add_point(k, k * k, 0);
  const uint32_t tri[3] = {0, 1, 2};
  flat.add_cell(kTriangle, tri);
  try {
    (void)TetMesh::from_cells(flat);
    ADD_FAILURE() << "a mesh of one triangle was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("flat.vtu: no 3D cells"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 triangle"), std::string::npos) << e.what();
  }
  CellMesh open = grid_cells(1, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex_polyhedron(mesh, h); }, "open.vtu");
  open.face_stream.resize(open.face_stream.size() - 5);  // drop the last face
  open.face_offsets.back() = open.face_stream.size();
  try {
    (void)TetMesh::from_cells(open);
    ADD_FAILURE() << "an open polyhedron was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("do not close"), std::string::npos) << e.what();
  }
}

TEST(Tetrahedralize, ArraySelectionAndMessages) {
  CellMesh m = grid_cells(2, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex(mesh, h); }, "arrays.vtu");
  DataArray v{"velocity", 3, {}};
  for (size_t p = 0; p < m.point_count(); ++p) {
    v.values.push_back(3 * m.x[p]);
    v.values.push_back(4 * m.x[p]);
    v.values.push_back(m.z[p]);
  }
  m.point_data.push_back(v);
  DataArray pressure{"pressure", 1, {}};
  for (size_t c = 0; c < m.cell_count(); ++c) pressure.values.push_back(double(c));
  m.cell_data.push_back(pressure);
  // The first point array by default, as its magnitude.
  TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.scalar_name, "velocity");
  EXPECT_EQ(t.origin.scalar_component, "magnitude");
  for (size_t p = 0; p < m.point_count(); ++p)
    EXPECT_DOUBLE_EQ(t.scalar[p], std::sqrt(25 * m.x[p] * m.x[p] + m.z[p] * m.z[p]));
  t = TetMesh::from_cells(m, {"velocity:y"});
  for (size_t p = 0; p < m.point_count(); ++p) EXPECT_DOUBLE_EQ(t.scalar[p], 4 * m.x[p]);
  t = TetMesh::from_cells(m, {"velocity:2"});
  for (size_t p = 0; p < m.point_count(); ++p) EXPECT_DOUBLE_EQ(t.scalar[p], m.z[p]);
  // Cell data: one constant per tet, that of its cell.
  t = TetMesh::from_cells(m, {"pressure"});
  ASSERT_EQ(t.cell_scalar.size(), t.tet_count());
  for (size_t k = 0; k < t.tet_count(); ++k) EXPECT_EQ(t.cell_scalar[k], double(t.tet_cell[k]));
  t = TetMesh::from_cells(m, {"pressure", CellDataMode::average});
  EXPECT_TRUE(t.cell_scalar.empty());
  EXPECT_DOUBLE_EQ(t.scalar[0], 0.0);                          // a corner: one cell
  EXPECT_DOUBLE_EQ(t.scalar[13], (0 + 1 + 2 + 3 + 4 + 5 + 6 + 7) / 8.0);  // the centre: all eight
  for (const char* bad : {"nope", "velocity:w", "velocity:3", "pressure:7"}) {
    try {
      (void)TetMesh::from_cells(m, {bad});
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("arrays.vtu: ", 0), 0u) << what;
      if (std::string(bad) == "nope")
        EXPECT_NE(what.find("velocity (point, 3 components), pressure (cell)"), std::string::npos) << what;
    }
  }
}

// Images: the split mesh through the walk (scalar path and packets) against
// the brute-force reference on the same tets.
void expect_matches_reference(const TetMesh& mesh, const std::string& label, uint64_t min_active = 1000) {
  auto pm = prepare(TetMesh(mesh));
  for (glm::dvec3 dir : {glm::dvec3(-1, -0.7, -0.4), glm::dvec3(0.3, 1, -0.6), glm::dvec3(1, 0, 0)})
    for (Isa isa : {Isa::scalar, Isa::automatic})
      for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
        RenderOptions o;
        o.camera.view_dir = dir;
        o.camera.width = 72;
        o.camera.height = 64;
        o.isa = isa;
        o.integrator = integrator;
        o.unit_distance = 2.0;
        const RenderResult r = render(*pm, o);
        const test::ReferenceImage ref = test::reference_render(*pm, o);
        double worst = 0;
        for (size_t k = 0; k < r.image.rgba.size(); ++k)
          worst = std::max(worst, double(std::abs(r.image.rgba[k] - ref.image.rgba[k])));
        EXPECT_LT(worst, 2e-3) << label << " " << isa_name(isa) << " dir " << dir.x << "," << dir.y << "," << dir.z;
        EXPECT_EQ(r.stats.lost_pixels, 0u) << label;
        EXPECT_GT(r.stats.active_pixels, min_active) << label;
      }
}

// Two pyramids over one n-gon (on the unit circle, z = 0), apexes at
// z = 1 and z = -1, as polyhedra that list the n-gon in opposite
// directions, with the points numbered at random.
CellMesh double_pyramid(uint32_t n, std::mt19937& rng) {
  CellMesh m;
  m.source = "double pyramid";
  for (uint32_t i = 0; i < n; ++i) m.add_point(std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0);
  m.add_point(0, 0, 1);
  m.add_point(0, 0, -1);
  for (int side = 0; side < 2; ++side) {
    const uint32_t apex = n + uint32_t(side);
    std::vector<uint32_t> stream, points(n);
    std::iota(points.begin(), points.end(), 0u);
    points.push_back(apex);
    stream.push_back(n);
    for (uint32_t i = 0; i < n; ++i) stream.push_back(side == 0 ? n - 1 - i : i);  // outward
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t a = i, b = (i + 1) % n;
      stream.insert(stream.end(), {3, side == 0 ? a : b, side == 0 ? b : a, apex});
    }
    m.add_polyhedron(points, stream);
  }
  DataArray f{"f", 1, {}};
  for (size_t p = 0; p < m.point_count(); ++p) f.values.push_back(m.x[p] + 0.5 * m.y[p] + m.z[p] * m.z[p]);
  m.point_data.push_back(f);
  shuffle_points(m, rng);
  return m;
}

// A polyhedron face of 40,000 points: split into triangles whose bounding
// boxes add up to a few times the face's (a fan from one point gives
// slivers reaching across it, whose boxes add up to 6e3 times the face's,
// and the pixel lists made room for every box: over 6 GB for a 512 x 512
// view), conforming where the two pyramids share it (listed in opposite
// directions), and cheap to cross (seen along the axis, a fan made every
// ray cross 8,100 tets; the n side triangles round the apexes are a fan by
// themselves, which rays across the axis cross whatever the split).
TEST(Tetrahedralize, LargePolygonsSplitIntoTrianglesOfHalvingSize) {
  std::mt19937 rng(11);
  const uint32_t n = 40000;
  const CellMesh cells = double_pyramid(n, rng);
  const TetMesh t = TetMesh::from_cells(cells);
  EXPECT_EQ(t.tet_count(), 2u * (n + n - 2));
  // The n-gon's triangles: the tets' faces whose three points lie on it.
  double box_areas = 0;
  uint64_t triangles = 0;
  for (size_t k = 0; k < t.tet_count(); ++k) {
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
    int on_face = 0;
    for (int c = 0; c < 4; ++c) {
      const uint32_t p = t.tets[4 * k + c];
      if (p >= cells.point_count() || cells.z[p] != 0) continue;
      ++on_face;
      x0 = std::min(x0, t.x[p]), x1 = std::max(x1, t.x[p]), y0 = std::min(y0, t.y[p]), y1 = std::max(y1, t.y[p]);
    }
    if (on_face < 3) continue;
    ++triangles;
    box_areas += (x1 - x0) * (y1 - y0);
  }
  EXPECT_EQ(triangles, 2u * (n - 2));
  EXPECT_LT(box_areas, 2 * 4 * 4.0) << "the triangles' bounding boxes, against the face's (4) on both sides";
  auto pm = prepare(TetMesh(t));
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.render_boundary_triangles, 2u * n);  // the sides: the n-gon is inside
  EXPECT_EQ(info.components, 1u);
  for (Isa isa : {Isa::scalar, Isa::automatic}) {
    RenderOptions o;
    o.camera.view_dir = {0, 0, 1};
    o.camera.width = o.camera.height = 96;
    o.isa = isa;
    const RenderResult r = render(*pm, o);
    EXPECT_EQ(r.stats.lost_pixels, 0u);
    EXPECT_GT(r.stats.active_pixels, 2000u);
    EXPECT_LT(double(r.stats.samples) / double(r.stats.active_pixels), 64) << isa_name(isa);
    std::cout << "[split] 40,000-gon, " << isa_name(isa) << ": " << double(r.stats.samples) / double(r.stats.active_pixels)
              << " tets per ray, triangles' boxes " << box_areas << "\n";
  }
}

TEST(Tetrahedralize, LargePolygonImagesMatchTheReference) {
  std::mt19937 rng(12);
  expect_matches_reference(TetMesh::from_cells(double_pyramid(1200, rng)), "double pyramid", 500);
}

TEST(Tetrahedralize, HexMeshImagesMatchTheReference) {
  std::mt19937 rng(5);
  CellMesh m = grid_cells(4, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex(mesh, h); }, "hexes");
  add_point_field(m);
  shuffle_points(m, rng);
  expect_matches_reference(TetMesh::from_cells(m), "hex mesh");
}

TEST(Tetrahedralize, MixedMeshImagesMatchTheReference) {
  std::mt19937 rng(9);
  CellMesh m = mixed_grid(4);
  shuffle_points(m, rng);
  expect_matches_reference(TetMesh::from_cells(m), "mixed mesh");
}

TEST(Tetrahedralize, CellDataImagesMatchTheReference) {
  CellMesh m = mixed_grid(4);
  DataArray material{"material", 1, {}};
  for (size_t c = 0; c < m.cell_count(); ++c) material.values.push_back(double((c * 7) % 5));
  m.cell_data.push_back(material);
  const TetMesh t = TetMesh::from_cells(m, {"material"});
  ASSERT_FALSE(t.cell_scalar.empty());
  expect_matches_reference(t, "cell data");
}

// Cell data: within a cell the scalar is constant, so the exact integral is
// the homogeneous one, alpha = 1 - exp(-tau L) and colour = c alpha.
TEST(Tetrahedralize, ConstantSegmentsIntegrateHomogeneously) {
  CellMesh m = grid_cells(1, [](CellMesh& mesh, int, int, int, const uint32_t* h) { add_hex(mesh, h); }, "one hex");
  m.cell_data.push_back({"c", 1, {2.0}});
  TetMesh t = TetMesh::from_cells(m, {"c"});
  auto pm = prepare(std::move(t));
  for (Isa isa : {Isa::scalar, Isa::automatic})
    for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
      RenderOptions o;
      o.camera.view_dir = {0, 0, -1};
      o.camera.width = o.camera.height = 33;
      o.camera.zoom = 2;
      o.isa = isa;
      o.integrator = integrator;
      o.scalar_range = std::pair{0.0, 4.0};  // the value 2 maps to s = 127.5
      o.transfer = TransferFunction({{0, 0, 0, 0, 0}, {255, 1, 0.5, 0.25, 1.5}});
      o.unit_distance = 1;
      const RenderResult r = render(*pm, o);
      const float* centre = r.image.pixel(16, 16);
      const double tau = 0.75, c = 0.5;  // the transfer function at the middle
      // The paper's formulas with constant c and o: O = o L, C = c L (1 - o L / 2).
      const bool exact = integrator == Integrator::exact;
      const double alpha = exact ? 1 - std::exp(-tau * 1.0) : tau * 1.0;
      const double weight = exact ? alpha : 1.0 * (1 - tau * 1.0 / 2);
      EXPECT_NEAR(centre[3], alpha, 1e-5) << isa_name(isa);
      EXPECT_NEAR(centre[0], c * weight, 1e-5) << isa_name(isa);
      EXPECT_NEAR(centre[1], c / 2 * weight, 1e-5) << isa_name(isa);
    }
}

}  // namespace
}  // namespace tetcast
