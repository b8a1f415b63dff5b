// The legacy VTK reader against VTK itself: python3 with vtkmodules writes
// legacy files (ASCII and binary, versions 4.2 and 5.1) of every 3D cell
// type, a polyhedron, structured, rectilinear and structured-points grids
// with point and cell arrays, reads them back with VTK's reader and
// describes them (tests/scripts/legacy_vtk_reference.py); the CellMesh must
// hold the same points, cells and arrays, and its tets the volume VTK
// measures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/whole_mesh_readers.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path scratch() { return test::temp_dir("legacy_vtk"); }

// A python3 that has VTK's modules (ParaView's are Debian's python3's), or "".
const std::string& vtk_python() {
  static const std::string python = [] {
    for (const char* candidate : {"/usr/bin/python3", "python3"}) {
      const std::string probe = std::string(candidate) + " -c 'import vtkmodules.vtkIOLegacy' >/dev/null 2>&1";
      if (std::system(probe.c_str()) == 0) return std::string(candidate);
    }
    return std::string();
  }();
  return python;
}

std::string script() { return (fs::path(TETCAST_SOURCE_DIR) / "tests" / "scripts" / "legacy_vtk_reference.py").string(); }

json load_json(const fs::path& path) {
  std::ifstream in(path);
  return json::parse(in);
}

// The files VTK wrote and what VTK reads in them, made once.
const json& reference() {
  static const json ref = [] {
    const std::string command = vtk_python() + " '" + script() + "' '" + scratch().string() + "'";
    if (vtk_python().empty() || std::system(command.c_str()) != 0) return json();
    return load_json(scratch() / "reference.json");
  }();
  return ref;
}

#define REQUIRE_VTK_REFERENCE()                                                  \
  do {                                                                           \
    if (vtk_python().empty()) GTEST_SKIP() << "no python3 with vtkmodules";      \
    ASSERT_FALSE(reference().is_null()) << "the reference script failed";        \
  } while (0)

const DataArray* find(const std::vector<DataArray>& arrays, const std::string& name) {
  for (const DataArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

void expect_same_arrays(const std::vector<DataArray>& got, const json& expected, const char* kind) {
  std::set<std::string> names;
  for (const json& e : expected) {
    const std::string name = e["name"];
    names.insert(name);
    SCOPED_TRACE(std::string(kind) + " array " + name);
    const DataArray* a = find(got, name);
    ASSERT_NE(a, nullptr);
    EXPECT_EQ(a->components, e["components"].get<int>());
    const std::vector<double> values = e["values"];
    ASSERT_EQ(a->values.size(), values.size());
    for (size_t i = 0; i < values.size(); ++i)
      ASSERT_NEAR(a->values[i], values[i], 1e-12 * std::max(1.0, std::abs(values[i]))) << "value " << i;
  }
  for (const DataArray& a : got) EXPECT_TRUE(names.count(a.name)) << kind << " array " << a.name << " is not VTK's";
}

void expect_same_cells(const CellMesh& m, const json& cells) {
  ASSERT_EQ(m.cell_count(), cells.size());
  for (size_t c = 0; c < cells.size(); ++c) {
    SCOPED_TRACE("cell " + std::to_string(c));
    const json& e = cells[c];
    ASSERT_EQ(int(m.types[c]), e["type"].get<int>());
    std::vector<uint32_t> points(m.connectivity.begin() + long(m.offsets[c]), m.connectivity.begin() + long(m.offsets[c + 1]));
    std::vector<uint32_t> expected = e["points"];
    if (m.types[c] != kPolyhedron) {
      EXPECT_EQ(points, expected);
      continue;
    }
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(points, expected);  // the reader keeps a polyhedron's points sorted
    ASSERT_FALSE(m.face_offsets.empty());
    const std::vector<uint32_t> faces(m.face_stream.begin() + long(m.face_offsets[c]),
                                      m.face_stream.begin() + long(m.face_offsets[c + 1]));
    EXPECT_EQ(faces, e["faces"].get<std::vector<uint32_t>>());
  }
}

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

double tet_volume(const TetMesh& m) {
  double sum = 0;
  for (size_t t = 0; t < m.tet_count(); ++t) {
    const uint32_t* v = &m.tets[4 * t];
    double e[3][3];
    for (int r = 0; r < 3; ++r) {
      e[r][0] = m.x[v[r + 1]] - m.x[v[0]];
      e[r][1] = m.y[v[r + 1]] - m.y[v[0]];
      e[r][2] = m.z[v[r + 1]] - m.z[v[0]];
    }
    sum += std::abs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                    e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) / 6;
  }
  return sum;
}

TEST(LegacyVtk, VtkWrittenFilesReadAsVtkReadsThem) {
  REQUIRE_VTK_REFERENCE();
  ASSERT_EQ(reference().size(), 16u);
  for (const auto& [name, e] : reference().items()) {
    SCOPED_TRACE(name);
    const CellMesh m = read_cells((scratch() / name).string());
    EXPECT_EQ(m.format.rfind("legacy VTK ", 0), 0u) << m.format;
    const json& points = e["points"];
    ASSERT_EQ(m.point_count(), points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      ASSERT_NEAR(m.x[i], points[i][0].get<double>(), 1e-12) << "point " << i;
      ASSERT_NEAR(m.y[i], points[i][1].get<double>(), 1e-12) << "point " << i;
      ASSERT_NEAR(m.z[i], points[i][2].get<double>(), 1e-12) << "point " << i;
    }
    EXPECT_EQ(m.cell_count(), e["cell_count"].get<size_t>());
    if (e.contains("cells")) {
      expect_same_cells(m, e["cells"]);
    } else {
      EXPECT_TRUE(m.structured());
      EXPECT_EQ(m.structured_dims[0], e["dims"][0].get<int>());
      EXPECT_EQ(m.structured_dims[1], e["dims"][1].get<int>());
      EXPECT_EQ(m.structured_dims[2], e["dims"][2].get<int>());
    }
    expect_same_arrays(m.point_data, e["point_data"], "point");
    expect_same_arrays(m.cell_data, e["cell_data"], "cell");
    EXPECT_EQ(m.active_scalars, e["active_scalars"].get<std::string>());
    // The string arrays ("names", "cell_names") are skipped, with a warning each.
    const bool structured_points = name.rfind("points_", 0) == 0;
    EXPECT_EQ(m.warnings.size(), structured_points ? 1u : 2u);
    for (const std::string& w : m.warnings) EXPECT_NE(w.find("string array"), std::string::npos) << w;
  }
}

TEST(LegacyVtk, TetsHaveTheVolumeVtkMeasures) {
  REQUIRE_VTK_REFERENCE();
  for (const auto& [name, e] : reference().items()) {
    SCOPED_TRACE(name);
    const TetMesh t = load_mesh((scratch() / name).string());
    const double expected = e["volume"];
    EXPECT_NEAR(tet_volume(t), expected, 1e-9 * expected);
    EXPECT_EQ(t.origin.cells, e["cell_count"].get<size_t>());
  }
}

TEST(LegacyVtk, AsciiAndBinaryAgreeOnCells) {
  REQUIRE_VTK_REFERENCE();
  for (const char* c : {"unstructured", "structured", "rectilinear", "points"})
    for (const char* v : {"42", "51"}) {
      SCOPED_TRACE(std::string(c) + " " + v);
      const CellMesh a = read_cells((scratch() / (std::string(c) + "_ascii_" + v + ".vtk")).string());
      const CellMesh b = read_cells((scratch() / (std::string(c) + "_binary_" + v + ".vtk")).string());
      EXPECT_EQ(a.types, b.types);
      EXPECT_EQ(a.offsets, b.offsets);
      EXPECT_EQ(a.connectivity, b.connectivity);
      EXPECT_EQ(a.face_stream, b.face_stream);
      EXPECT_EQ(a.structured_dims, b.structured_dims);
      ASSERT_EQ(a.point_data.size(), b.point_data.size());
      for (size_t i = 0; i < a.point_data.size(); ++i) EXPECT_EQ(a.point_data[i].name, b.point_data[i].name);
    }
}

// Cut anywhere, a VTK-written file is refused with an Error or (cut after a
// whole section) read as a valid CellMesh; never a crash.
TEST(LegacyVtk, EveryCutOfVtkFilesIsRefusedOrValid) {
  REQUIRE_VTK_REFERENCE();
  for (const char* name : {"unstructured_binary_42.vtk", "unstructured_ascii_51.vtk", "points_binary_51.vtk",
                           "rectilinear_binary_42.vtk"}) {
    SCOPED_TRACE(name);
    std::ifstream in(scratch() / name, std::ios::binary);
    const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(whole.size(), 1000u);
    const fs::path cut = scratch() / "cut.vtk";
    size_t readable = 0, cuts = 0;
    for (size_t n = 0; n < whole.size(); n += 1 + n % 7 + whole.size() / 200, ++cuts) {
      write_file(cut, whole.substr(0, n));
      try {
        validate_cells(read_cells(cut.string()));
        ++readable;
      } catch (const Error&) {
      }
    }
    EXPECT_LT(readable, cuts / 10) << "most cuts lose data a later count or section needs";
  }
}

// --- the samples ------------------------------------------------------------------

json summary(const std::string& file) {
  const fs::path out = scratch() / (fs::path(file).filename().string() + ".json");
  const std::string command = vtk_python() + " '" + script() + "' --summary '" + file + "' '" + out.string() + "'";
  if (std::system(command.c_str()) != 0) return json();
  return load_json(out);
}

void expect_summary(const std::vector<DataArray>& arrays, const json& expected) {
  for (const json& e : expected) {
    const std::string name = e["name"];
    SCOPED_TRACE(name);
    const DataArray* a = find(arrays, name);
    ASSERT_NE(a, nullptr);
    ASSERT_EQ(a->components, e["components"].get<int>());
    ASSERT_EQ(a->tuples(), e["tuples"].get<size_t>());
    for (int c = 0; c < a->components; ++c) {
      double lo = INFINITY, hi = -INFINITY;
      for (size_t i = 0; i < a->tuples(); ++i) {
        lo = std::min(lo, a->values[i * a->components + c]);
        hi = std::max(hi, a->values[i * a->components + c]);
      }
      EXPECT_DOUBLE_EQ(lo, e["ranges"][c][0].get<double>());
      EXPECT_DOUBLE_EQ(hi, e["ranges"][c][1].get<double>());
      EXPECT_DOUBLE_EQ(a->values[c], e["first"][c].get<double>());
    }
  }
}

TEST(LegacyVtk, CylinderQuadraticSample) {
  TETCAST_REQUIRE_DATA("samples/CylinderQuadratic.vtk");
  if (vtk_python().empty()) GTEST_SKIP() << "no python3 with vtkmodules";
  const std::string path = (test::data_dir() / "samples/CylinderQuadratic.vtk").string();
  const json e = summary(path);
  ASSERT_FALSE(e.is_null());
  const CellMesh m = read_cells(path);
  EXPECT_EQ(m.point_count(), 2814u);
  EXPECT_EQ(m.point_count(), e["points"].get<size_t>());
  ASSERT_EQ(m.cell_count(), 1522u);
  EXPECT_EQ(std::count(m.types.begin(), m.types.end(), uint8_t(kQuadraticTetra)), 1522);
  EXPECT_EQ(m.connectivity.size(), 10u * 1522);  // all ten points of each kept
  expect_summary(m.point_data, e["point_data"]);
  expect_summary(m.cell_data, e["cell_data"]);
  // Rendered by the velocity's magnitude: the magnitude range VTK gives.
  TetMesh t = TetMesh::from_cells(m, ScalarSelection{"velocity"});
  EXPECT_EQ(t.tet_count(), 1522u);
  const auto [lo, hi] = std::minmax_element(t.scalar.begin(), t.scalar.end());
  EXPECT_NEAR(*lo, e["point_data"][0]["magnitude"][0].get<double>(), 1e-12);
  EXPECT_NEAR(*hi, e["point_data"][0]["magnitude"][1].get<double>(), 1e-12);
  const auto prepared = prepare(std::move(t), 1);
  EXPECT_NE(prepared, nullptr);
}

TEST(LegacyVtk, IronProtSample) {
  TETCAST_REQUIRE_DATA("samples/ironProt.vtk");
  if (vtk_python().empty()) GTEST_SKIP() << "no python3 with vtkmodules";
  const std::string path = (test::data_dir() / "samples/ironProt.vtk").string();
  const json e = summary(path);
  ASSERT_FALSE(e.is_null());
  const CellMesh m = read_cells(path);
  EXPECT_EQ(m.structured_dims, (std::array<int, 3>{68, 68, 68}));
  EXPECT_EQ(m.point_count(), e["points"].get<size_t>());
  EXPECT_EQ(m.cell_count(), e["cells"].get<size_t>());
  EXPECT_EQ(m.x.back(), e["last_point"][0].get<double>());
  EXPECT_EQ(m.z.back(), e["last_point"][2].get<double>());
  expect_summary(m.point_data, e["point_data"]);
  TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.tet_count(), 5u * 67 * 67 * 67);
  EXPECT_NE(prepare(std::move(t), 1), nullptr);
}

// --- files made here: cases VTK does not write -----------------------------------------

std::string read_error(const std::string& name, const std::string& text) {
  const fs::path path = scratch() / name;
  write_file(path, text);
  try {
    const TetMesh m = load_mesh(path.string());
    return "";
  } catch (const Error& e) {
    return e.what();
  }
}

const std::string kHead = "# vtk DataFile Version 4.2\nt\nASCII\n";
const std::string kTwoTets =
    "DATASET UNSTRUCTURED_GRID\nPOINTS 5 float\n0 0 0 1 0 0 0 1 0 0 0 1 1 1 1\n"
    "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10 10\n";

TEST(LegacyVtk, AllAttributeKindsAreKept) {
  const fs::path path = scratch() / "attributes.vtk";
  write_file(path, kHead + kTwoTets +
                       "POINT_DATA 5\nSCALARS s double 2\nLOOKUP_TABLE t\n1 2 3 4 5 6 7 8 9 10\n"
                       "LOOKUP_TABLE t 2\n0 0 0 1 1 1 1 1\n"
                       "TENSORS6 t6 float\n1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\n"
                       "COLOR_SCALARS c 1\n0 0.5 1 0.25 0.75\n"
                       "CELL_DATA 2\nNORMALS n float\n0 0 1 0 1 0\nGLOBAL_IDS g int\n7 8\n");
  const CellMesh m = read_cells(path.string());
  ASSERT_EQ(m.point_data.size(), 3u);
  EXPECT_EQ(m.point_data[0].components, 2);
  EXPECT_EQ(m.point_data[0].values[9], 10);
  EXPECT_EQ(m.point_data[1].name, "t6");
  EXPECT_EQ(m.point_data[1].components, 6);
  EXPECT_EQ(m.point_data[2].values, (std::vector<double>{0, 128, 255, 64, 191}));
  EXPECT_EQ(m.active_scalars, "s");
  ASSERT_EQ(m.cell_data.size(), 2u);
  EXPECT_EQ(m.cell_data[1].values, (std::vector<double>{7, 8}));
}

TEST(LegacyVtk, HexahedraAreAccepted) {
  const fs::path path = scratch() / "hex.vtk";
  write_file(path, kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS 8 float\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
                           "CELLS 1 9\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 1\n12\n");
  const TetMesh t = read_vtk(path.string());
  EXPECT_EQ(t.tet_count(), 6u);
  EXPECT_NEAR(tet_volume(t), 1.0, 1e-12);
}

// Two hexahedra that share a face, each listed with its 20 nodes (the
// corners, then the edge midpoints) under the linear type 12, as
// finite-element exporters write them: the corners make the cells, as in
// VTK, the midpoints are left, and a warning counts the cells.
TEST(LegacyVtk, HexahedraWithTwentyPointsUseTheirCorners) {
  std::string points;
  uint32_t count = 0;
  auto add = [&](double x, double y, double z) {
    points += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
    return count++;
  };
  std::vector<uint32_t> corner;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 3; ++i) corner.push_back(add(i, j, k));
  auto id = [&](int i, int j, int k) { return corner[size_t(i + 3 * (j + 2 * k))]; };
  std::string cells;
  for (int i = 0; i < 2; ++i) {
    const uint32_t c[8] = {id(i, 0, 0), id(i + 1, 0, 0), id(i + 1, 1, 0), id(i, 1, 0),
                           id(i, 0, 1), id(i + 1, 0, 1), id(i + 1, 1, 1), id(i, 1, 1)};
    cells += "20";
    for (uint32_t v : c) cells += " " + std::to_string(v);
    // The 12 edge midpoints in VTK's quadratic order (bottom, top, verticals).
    static constexpr int kEdges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                          {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (auto [a, b] : kEdges) {
      auto coord = [&](uint32_t v, int axis) {
        const int ijk[3] = {int(v % 3), int(v / 3 % 2), int(v / 6)};
        return double(ijk[axis]);
      };
      cells += " " + std::to_string(add(0.5 * (coord(c[a], 0) + coord(c[b], 0)), 0.5 * (coord(c[a], 1) + coord(c[b], 1)),
                                        0.5 * (coord(c[a], 2) + coord(c[b], 2))));
    }
    cells += "\n";
  }
  const fs::path path = scratch() / "hex20.vtk";
  write_file(path, kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS " + std::to_string(count) + " float\n" + points +
                       "CELLS 2 42\n" + cells + "CELL_TYPES 2\n12 12\n");
  const CellMesh m = read_cells(path.string());
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_EQ(m.warnings[0], path.string() +
                               ": 2 cells have more points than their type (the first: cell 0, a hexahedron with 20 "
                               "points, not 8); only the type's points, the first ones (its corners), are used, as VTK does");
  const TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.tet_count(), 12u);
  EXPECT_NEAR(tet_volume(t), 2.0, 1e-12);
  for (uint32_t v : t.tets) EXPECT_LT(v, 12u);  // corners only
  // The shared face splits alike from both sides: interior, not boundary.
  const MeshInfo info = mesh_info(*prepare(TetMesh(t)));
  EXPECT_EQ(info.boundary_triangles, 20u);
  EXPECT_EQ(info.components, 1u);
}

TEST(LegacyVtk, RefusalsSayWhatAndWhere) {
  auto expect = [](const std::string& message, std::vector<std::string> phrases) {
    for (const std::string& p : phrases) EXPECT_NE(message.find(p), std::string::npos) << p << " in: " << message;
  };
  expect(read_error("poly.vtk", kHead + "DATASET POLYDATA\nPOINTS 0 float\n"), {"POLYDATA has no 3D cells"});
  expect(read_error("field.vtk", kHead + "DATASET FIELD\n"), {"DATASET \"FIELD\" is not supported"});
  expect(read_error("type.vtk", kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                        "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n99\n"),
         {"line 10", "CELL_TYPES: cell 0 has cell type 99", "unknown"});
  expect(read_error("count.vtk", kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                         "CELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n10\n"),
         {"cell 0 is a tetra with 3 points instead of 4"});
  expect(read_error("ids.vtk", kHead + kTwoTets.substr(0, kTwoTets.find("CELLS")) + "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 5\n"
                                                                                       "CELL_TYPES 2\n10 10\n"),
         {"line 9", "CELLS: cell 1 has point index 5 but there are 5 points (out of range)"});
  expect(read_error("huge.vtk", kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS 4000000000 double\n0 0 0\n"),
         {"POINTS: expected 4000000000 points", "truncated"});
  expect(read_error("huge_cells.vtk", kHead + kTwoTets.substr(0, kTwoTets.find("CELLS")) + "CELLS 2 99999999999\n4 0"),
         {"CELLS: expected 99999999999 values", "truncated"});
  expect(read_error("mismatch.vtk", kHead + kTwoTets + "POINT_DATA 5\nFIELD f 1\na 1 4 float\n1 2 3 4\n"),
         {"FIELD f array a: 4 tuples, but POINT_DATA gives 5", "mismatched"});
  expect(read_error("pointdata.vtk", kHead + kTwoTets + "POINT_DATA 4\nSCALARS s float\n1 2 3 4\n"),
         {"POINT_DATA has 4 values for 5 points"});
  expect(read_error("celldata.vtk", kHead + kTwoTets + "CELL_DATA 3\nSCALARS s float\n1 2 3\n"),
         {"CELL_DATA has 3 values for 2 cells"});
  expect(read_error("dims.vtk", kHead + "DATASET STRUCTURED_POINTS\nDIMENSIONS 100000 100000 100\n"),
         {"DIMENSIONS", "2^32-1"});
  expect(read_error("dims2.vtk", kHead + "DATASET STRUCTURED_POINTS\nDIMENSIONS 4000 4000 200\n"),
         {"3200000000 points, more than a file of"});
  expect(read_error("sgrid.vtk", kHead + "DATASET STRUCTURED_GRID\nDIMENSIONS 2 2 2\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 1 1 0\n"),
         {"POINTS has 4 points, DIMENSIONS 2 x 2 x 2 needs 8"});
  expect(read_error("flat.vtk", kHead + "DATASET STRUCTURED_POINTS\nDIMENSIONS 3 3 1\nCELL_DATA 4\nSCALARS s float\n1 2 3 4\n"),
         {"no 3D cells"});
  expect(read_error("rect.vtk", kHead + "DATASET RECTILINEAR_GRID\nDIMENSIONS 2 2 2\nX_COORDINATES 2 float\n0 1\n"
                                        "Y_COORDINATES 3 float\n0 1 2\nZ_COORDINATES 2 float\n0 1\n"),
         {"Y_COORDINATES has 3 values, DIMENSIONS 2 x 2 x 2 needs 2"});
  expect(read_error("misplaced.vtk", kHead + "DATASET STRUCTURED_POINTS\nCELLS 1 2\n"),
         {"CELLS does not belong in a STRUCTURED_POINTS data set"});
}

// A polyhedron's face stream in the cell list (as VTK writes it), broken in
// the ways a file can break it.
std::string polyhedron_file(const std::string& stream, size_t size) {
  return kHead + "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 " + std::to_string(size) +
         "\n" + stream + "\nCELL_TYPES 1\n42\n";
}

TEST(LegacyVtk, PolyhedronFaceStreams) {
  // A tetrahedron as a polyhedron: 4 faces of 3 points. Its face count 4
  // equals the point count, which is fine where a point id would not be.
  const std::string good = "17 4 3 0 2 1 3 0 1 3 3 1 2 3 3 0 3 2";
  const fs::path path = scratch() / "polyhedron.vtk";
  write_file(path, polyhedron_file(good, 18));
  const CellMesh m = read_cells(path.string());
  EXPECT_EQ(m.connectivity, (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(m.face_stream.size(), 16u);
  EXPECT_NEAR(tet_volume(TetMesh::from_cells(m)), 1.0 / 6, 1e-12);

  EXPECT_NE(read_error("three.vtk", polyhedron_file("13 3 3 0 2 1 3 0 1 3 3 1 2 3", 14)).find("at least 4 faces"),
            std::string::npos);
  EXPECT_NE(read_error("open2.vtk", polyhedron_file("17 4 3 0 2 1 3 0 1 3 3 1 2 3 3 0 3 1", 18)).find("do not close"),
            std::string::npos);
  EXPECT_NE(read_error("short.vtk", polyhedron_file("9 4 3 0 2 1 3 0 1 3", 10)).find("ends before face 2"),
            std::string::npos);
  EXPECT_NE(read_error("long.vtk", polyhedron_file("18 4 3 0 2 1 3 0 1 3 3 1 2 3 3 0 3 2 1", 19)).find("1 values are left"),
            std::string::npos);
  EXPECT_NE(read_error("range.vtk", polyhedron_file("17 4 3 0 2 1 3 0 1 3 3 1 2 3 3 0 3 9", 18))
                .find("face 3 has point index 9 but there are 4 points"),
            std::string::npos);
  EXPECT_NE(read_error("faces.vtk", polyhedron_file("5 99 3 0 2 1", 6)).find("99 faces cannot fit"), std::string::npos);
}

}  // namespace
}  // namespace tetcast
