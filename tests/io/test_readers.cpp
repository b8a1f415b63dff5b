// Readers, writer, structured-grid split and demo mesh.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tetrahedralize/structured_grid.hpp"
#include "io/whole_mesh_readers.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using tetcast::test::data_dir;

// --- helpers ------------------------------------------------------------------

std::string data_path(const std::string& relative) { return (data_dir() / relative).string(); }

fs::path scratch() { return tetcast::test::temp_dir("readers"); }

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// Six times the signed volume of tet t.
double signed_volume6(const TetMesh& m, size_t t) {
  const uint32_t* v = &m.tets[4 * t];
  const double ax = m.x[v[1]] - m.x[v[0]], ay = m.y[v[1]] - m.y[v[0]], az = m.z[v[1]] - m.z[v[0]];
  const double bx = m.x[v[2]] - m.x[v[0]], by = m.y[v[2]] - m.y[v[0]], bz = m.z[v[2]] - m.z[v[0]];
  const double cx = m.x[v[3]] - m.x[v[0]], cy = m.y[v[3]] - m.y[v[0]], cz = m.z[v[3]] - m.z[v[0]];
  return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
}

size_t count_non_positive(const TetMesh& m, double eps = 0) {
  size_t bad = 0;
  for (size_t t = 0; t < m.tet_count(); ++t) bad += signed_volume6(m, t) <= eps;
  return bad;
}

using Triangle = std::array<uint32_t, 3>;

Triangle face(const uint32_t* tet, int skip) {
  Triangle f{};
  int n = 0;
  for (int c = 0; c < 4; ++c)
    if (c != skip) f[n++] = tet[c];
  std::sort(f.begin(), f.end());
  return f;
}

// How many tets use each triangle.
std::map<Triangle, int> triangle_uses(const std::vector<uint32_t>& tets) {
  std::map<Triangle, int> uses;
  for (size_t t = 0; t < tets.size() / 4; ++t)
    for (int f = 0; f < 4; ++f) ++uses[face(&tets[4 * t], f)];
  return uses;
}

// Connected components of tets joined through shared faces (union-find).
size_t face_components(const std::vector<uint32_t>& tets) {
  const size_t n = tets.size() / 4;
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), size_t(0));
  auto root = [&](size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  std::vector<std::pair<Triangle, size_t>> faces;
  faces.reserve(4 * n);
  for (size_t t = 0; t < n; ++t)
    for (int f = 0; f < 4; ++f) faces.emplace_back(face(&tets[4 * t], f), t);
  std::sort(faces.begin(), faces.end());
  for (size_t i = 1; i < faces.size(); ++i)
    if (faces[i].first == faces[i - 1].first) parent[root(faces[i].second)] = root(faces[i - 1].second);
  size_t components = 0;
  for (size_t t = 0; t < n; ++t) components += root(t) == t;
  return components;
}

std::pair<double, double> scalar_range(const TetMesh& m) {
  const auto [lo, hi] = std::minmax_element(m.scalar.begin(), m.scalar.end());
  return {*lo, *hi};
}

// Big-endian (or little-endian) byte building for the binary test files.
class ByteBuilder {
 public:
  explicit ByteBuilder(bool big_endian = true) : big_(big_endian) {}
  ByteBuilder& text(const std::string& s) {
    bytes_ += s;
    return *this;
  }
  template <class T>
  ByteBuilder& put(T value) {
    char b[sizeof(T)];
    std::memcpy(b, &value, sizeof(T));
    if (big_) std::reverse(b, b + sizeof(T));  // the test machine is little-endian
    bytes_.append(b, sizeof(T));
    return *this;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  bool big_;
  std::string bytes_;
};

// Two tets sharing the face (1,2,3), both positive.
constexpr double kPoints[5][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
constexpr uint32_t kTets[8] = {0, 1, 2, 3, 1, 2, 3, 4};

void expect_two_tets(const TetMesh& m) {
  ASSERT_EQ(m.point_count(), 5u);
  ASSERT_EQ(m.tet_count(), 2u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(m.x[i], kPoints[i][0]);
    EXPECT_EQ(m.y[i], kPoints[i][1]);
    EXPECT_EQ(m.z[i], kPoints[i][2]);
  }
  EXPECT_EQ(m.tets, std::vector<uint32_t>(kTets, kTets + 8));
}

// --- VTK: the datasets ---------------------------------------------------------

TEST(ReadVtk, TetraMesh) {
  TETCAST_REQUIRE_DATA("misc_tet/tetraMesh.vtk");
  const TetMesh m = read_vtk(data_path("misc_tet/tetraMesh.vtk"));
  EXPECT_EQ(m.point_count(), 55u);
  EXPECT_EQ(m.tet_count(), 160u);
  EXPECT_EQ(m.scalar_name, "scalars");
  EXPECT_EQ(m.source, data_path("misc_tet/tetraMesh.vtk"));
  EXPECT_DOUBLE_EQ(m.x[0], 9.78032f);
  EXPECT_DOUBLE_EQ(m.y[0], -1.80307f);
  EXPECT_DOUBLE_EQ(m.z[0], 0.98754f);
  EXPECT_EQ(scalar_range(m), std::make_pair(0.0, 4.0));
}

TEST(ReadVtk, Spx) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  const TetMesh m = read_vtk(data_path("spx/spx.vtk"));
  EXPECT_EQ(m.point_count(), 2896u);
  EXPECT_EQ(m.tet_count(), 12936u);
  const auto [lo, hi] = scalar_range(m);
  EXPECT_NEAR(lo, 0.0, 1e-6);
  EXPECT_NEAR(hi, 2.254, 1e-6);
  const Bounds b = mesh_bounds(m);
  EXPECT_NEAR(b.lo[0], -2.970, 1e-3);
  EXPECT_NEAR(b.hi[1], 3.473, 1e-3);
  EXPECT_NEAR(b.lo[2], -4.6975, 1e-4);
  // The README's checks: all tets positive as stored, 27252 triangles of which 2760 on the boundary.
  EXPECT_EQ(count_non_positive(m), 0u);
  const auto uses = triangle_uses(m.tets);
  EXPECT_EQ(uses.size(), 27252u);
  EXPECT_EQ(std::count_if(uses.begin(), uses.end(), [](const auto& u) { return u.second == 1; }), 2760);
}

TEST(ReadVtk, LoadMeshDispatchesOnExtension) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  const TetMesh a = load_mesh(data_path("spx/spx.vtk"));
  const TetMesh b = read_vtk(data_path("spx/spx.vtk"));
  EXPECT_EQ(a.tets, b.tets);
  EXPECT_EQ(a.scalar, b.scalar);
}

TEST(ReadVtk, UnknownScalarListsTheNames) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  try {
    read_vtk(data_path("spx/spx.vtk"), "nope");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spx.vtk"), std::string::npos) << m;
    EXPECT_NE(m.find("nope"), std::string::npos) << m;
    EXPECT_NE(m.find("scalars"), std::string::npos) << m;
  }
}

// --- VTK: files made here -----------------------------------------------------------

std::string ascii_points() {
  std::string s = "POINTS 5 float\n";
  for (const auto& p : kPoints)
    s += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  return s;
}

TEST(ReadVtk, Version51Ascii) {
  const fs::path path = scratch() / "v51.vtk";
  write_file(path,
             "# vtk DataFile Version 5.1\nvtk output\nASCII\nDATASET UNSTRUCTURED_GRID\n" + ascii_points() +
                 "METADATA\nINFORMATION 2\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 1.7\n"
                 "NAME L2_NORM_FINITE_RANGE LOCATION vtkDataArray\nDATA 2 0 1.7\n\n"
                 "CELLS 3 8\nOFFSETS vtktypeint64\n0 4 8\nCONNECTIVITY vtktypeint64\n0 1 2 3\n1 2 3 4\n"
                 "CELL_TYPES 2\n10\n10\n\n"
                 "CELL_DATA 2\nFIELD FieldData 1\nquality 1 2 double\n0.5 0.7\n\n"
                 "POINT_DATA 5\nFIELD FieldData 2\ndensity 1 5 double\n0.1 0.2 0.3 0.4 +0.5\n"
                 "METADATA\nCOMPONENT_NAMES\nd\n\n"
                 "velocity 3 5 float\n3 4 0  0 0 1  1 0 0  0 2 0  0 0 0\n");
  TetMesh m = read_vtk(path.string());
  expect_two_tets(m);
  EXPECT_EQ(m.scalar_name, "density");
  EXPECT_EQ(m.scalar, (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5}));
  // A vector array gives its magnitude.
  m = read_vtk(path.string(), "velocity");
  EXPECT_EQ(m.scalar, (std::vector<double>{5, 1, 1, 2, 0}));
  // The cell array is rendered as cell data, constant in each tet.
  m = read_vtk(path.string(), "quality");
  EXPECT_EQ(m.scalar_name, "quality");
  EXPECT_EQ(m.cell_scalar, (std::vector<double>{0.5, 0.7}));
  EXPECT_THROW(read_vtk(path.string(), "qualities"), Error);
}

// A legacy (4.2) or 5.1 binary file with the two tets and several arrays.
std::string binary_vtk(bool version51) {
  ByteBuilder b;
  b.text(std::string("# vtk DataFile Version ") + (version51 ? "5.1" : "4.2") +
         "\nbinary test\nBINARY\nDATASET UNSTRUCTURED_GRID\nFIELD FieldData 1\nTIME 1 1 double\n");
  b.put(1.5).text("\nPOINTS 5 float\n");
  for (const auto& p : kPoints) b.put(float(p[0])).put(float(p[1])).put(float(p[2]));
  b.text("\nMETADATA\nINFORMATION 0\n\n");
  if (version51) {
    b.text("CELLS 3 8\nOFFSETS vtktypeint64\n");
    for (int64_t o : {0, 4, 8}) b.put(o);
    b.text("\nCONNECTIVITY vtktypeint64\n");
    for (uint32_t v : kTets) b.put(int64_t(v));
  } else {
    b.text("CELLS 2 10\n");
    for (int t = 0; t < 2; ++t) {
      b.put(int32_t(4));
      for (int c = 0; c < 4; ++c) b.put(int32_t(kTets[4 * t + c]));
    }
  }
  b.text("\nCELL_TYPES 2\n").put(int32_t(10)).put(int32_t(10));
  b.text("\nCELL_DATA 2\nSCALARS cellval int 1\nLOOKUP_TABLE default\n").put(int32_t(7)).put(int32_t(8));
  b.text("\nPOINT_DATA 5\nVECTORS vel float\n");
  for (int i = 0; i < 15; ++i) b.put(float(i));
  b.text("\nSCALARS temp double\nLOOKUP_TABLE default\n");
  for (int i = 0; i < 5; ++i) b.put(double(i) / 4);
  b.text("\nLOOKUP_TABLE mytable 2\n");
  for (int i = 0; i < 8; ++i) b.put(uint8_t(10 * i));
  b.text("\nFIELD arrays 3\npressure 1 5 float\n");
  for (int i = 0; i < 5; ++i) b.put(float(100 + i));
  b.text("\nnames 1 5 string\n");
  for (const char* s : {"a", "bb", "", "dddd", "e"}) b.put(uint8_t(0xC0 | std::strlen(s))).text(s);
  b.text("\nids 1 5 vtktypeint64\n");
  for (int i = 0; i < 5; ++i) b.put(int64_t(-i));
  b.text("\n");
  return b.bytes();
}

TEST(ReadVtk, BinaryLegacyAnd51) {
  for (bool v51 : {false, true}) {
    SCOPED_TRACE(v51 ? "5.1" : "4.2");
    const fs::path path = scratch() / "binary.vtk";
    write_file(path, binary_vtk(v51));
    TetMesh m = read_vtk(path.string());
    expect_two_tets(m);
    EXPECT_EQ(m.scalar_name, "temp");
    EXPECT_EQ(m.scalar, (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
    m = read_vtk(path.string(), "pressure");
    EXPECT_EQ(m.scalar, (std::vector<double>{100, 101, 102, 103, 104}));
    m = read_vtk(path.string(), "ids");
    EXPECT_EQ(m.scalar, (std::vector<double>{0, -1, -2, -3, -4}));
    // VECTORS are rendered by their magnitude.
    m = read_vtk(path.string(), "vel");
    for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(m.scalar[i], std::hypot(3 * i, 3 * i + 1, 3 * i + 2));
    try {
      read_vtk(path.string(), "names");
      FAIL() << "names is a string array, skipped";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("vel (point, 3 components), temp (point), pressure (point), ids (point), "
                                           "cellval (cell)"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(ReadVtk, ToleratesCaseCrLfAndTabs) {
  const fs::path path = scratch() / "crlf.vtk";
  std::string text = "#   vtk DataFile Version 3.0\r\n\r\nascii\r\ndataset unstructured_grid\r\npoints 5 FLOAT\r\n";
  for (const auto& p : kPoints) text += std::to_string(p[0]) + "\t" + std::to_string(p[1]) + "  " + std::to_string(p[2]) + "\r\n";
  text += "cells 2 10\r\n4 0 1 2 3\r\n4 1 2 3 4\r\ncell_types 2\r\n10 10\r\npoint_data 5\r\n"
          "scalars s unsigned_char 1\r\nlookup_table default\r\n1 2 3 4 5";  // no final newline
  write_file(path, text);
  const TetMesh m = read_vtk(path.string());
  expect_two_tets(m);
  EXPECT_EQ(m.scalar, (std::vector<double>{1, 2, 3, 4, 5}));
}

// Reads a file that may be broken: an Error is fine, and so is a mesh, which
// must then be valid; anything else (a crash, another exception) fails.
bool read_or_error(const fs::path& path) {
  try {
    const TetMesh m = read_vtk(path.string());
    validate_mesh(m);
    return true;
  } catch (const Error&) {
    return false;
  }
}

// Every prefix of a valid file and random corruptions of it. Some prefixes
// are complete files (cut after a whole section), hence the count.
TEST(ReadVtk, TruncatedAndCorruptedNeverCrash) {
  const fs::path path = scratch() / "cut.vtk";
  std::mt19937 rng(12345);
  for (bool v51 : {false, true}) {
    const std::string whole = binary_vtk(v51);
    size_t readable = 0;
    for (size_t n = 0; n < whole.size(); ++n) {
      write_file(path, whole.substr(0, n));
      readable += read_or_error(path);
    }
    EXPECT_LT(readable, 40u);
    for (int trial = 0; trial < 300; ++trial) {
      std::string bytes = whole;
      for (int k = 0; k < 3; ++k) bytes[rng() % bytes.size()] = char(rng());
      write_file(path, bytes);
      read_or_error(path);
    }
  }
}

TEST(ReadVtk, MessagesNameFileAndPlace) {
  const fs::path path = scratch() / "bad_index.vtk";
  write_file(path, "# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n" + ascii_points() +
                       "CELLS 2 10\n4 0 1 2 3\n4 1 2 3 99\nCELL_TYPES 2\n10 10\nPOINT_DATA 5\n"
                       "SCALARS s float\nLOOKUP_TABLE default\n1 2 3 4 5\n");
  try {
    read_vtk(path.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path.string() +
                                         ": line 13: CELLS: cell 1 has point index 99 but there are 5 points (out of range)");
  }
}

// --- VTK writer -------------------------------------------------------------------------

TEST(WriteVtk, RoundTripIsExact) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  TetMesh original = read_vtk(data_path("spx/spx.vtk"));
  original.x[0] = 1.0 / 3.0;  // a double that float could not hold
  original.scalar_name = "my scalar";
  const fs::path path = scratch() / "roundtrip.vtk";
  write_vtk(original, path.string());
  write_vtk(original, path.string());  // overwriting is fine
  const TetMesh copy = read_vtk(path.string());
  EXPECT_EQ(copy.x, original.x);
  EXPECT_EQ(copy.y, original.y);
  EXPECT_EQ(copy.z, original.z);
  EXPECT_EQ(copy.tets, original.tets);
  EXPECT_EQ(copy.scalar, original.scalar);
  EXPECT_EQ(copy.scalar_name, "my_scalar");
  for (const auto& entry : fs::directory_iterator(path.parent_path()))
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(WriteVtk, DemoRoundTrip) {
  const TetMesh original = make_demo_mesh();
  const fs::path path = scratch() / "demo.vtk";
  write_vtk(original, path.string());
  const TetMesh copy = load_mesh(path.string());
  EXPECT_EQ(copy.x, original.x);
  EXPECT_EQ(copy.tets, original.tets);
  EXPECT_EQ(copy.scalar, original.scalar);
  EXPECT_EQ(copy.scalar_name, "demo");
}

TEST(WriteVtk, FailureNamesTheFileAndLeavesNothing) {
  const TetMesh m = TetMesh::from_arrays(std::span(&kPoints[0][0], 15), kTets, std::vector<double>(5, 1.0));
  const fs::path dir = scratch() / "no_such_dir";
  try {
    write_vtk(m, (dir / "out.vtk").string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("out.vtk"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
}

// --- mesh validation ------------------------------------------------------------------------

TEST(Mesh, FromArraysValidates) {
  const std::vector<double> scalars(5, 1.0);
  const TetMesh m = TetMesh::from_arrays(std::span(&kPoints[0][0], 15), kTets, scalars, "two");
  expect_two_tets(m);
  EXPECT_EQ(m.source, "two");
  const Bounds b = mesh_bounds(m);
  EXPECT_EQ(b.hi[0], 1.0);
  EXPECT_EQ(b.lo[2], 0.0);

  std::vector<double> xyz(&kPoints[0][0], &kPoints[0][0] + 15);
  xyz[7] = std::nan("");
  try {
    TetMesh::from_arrays(xyz, kTets, scalars, "nan");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "nan: point 2: coordinate y is NaN");
  }
  std::vector<uint32_t> tets(kTets, kTets + 8);
  tets[6] = 5;
  try {
    TetMesh::from_arrays(std::span(&kPoints[0][0], 15), tets, scalars, "range");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "range: tet 1 has point index 5 but there are 5 points (out of range)");
  }
  EXPECT_THROW(TetMesh::from_arrays(std::span(&kPoints[0][0], 15), kTets, std::vector<double>(4)), Error);
  std::vector<double> inf_scalars = scalars;
  inf_scalars[4] = INFINITY;
  EXPECT_THROW(TetMesh::from_arrays(std::span(&kPoints[0][0], 15), kTets, inf_scalars), Error);
}

// --- PLOT3D -------------------------------------------------------------------------------

TEST(ReadPlot3d, BluntFin) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinq.bin");
  const std::string xyz = data_path("bluntfin/bluntfinxyz.bin"), q = data_path("bluntfin/bluntfinq.bin");
  TetMesh m = read_plot3d(xyz, q);
  EXPECT_EQ(m.point_count(), 40960u);
  EXPECT_EQ(m.tet_count(), 187395u);
  EXPECT_EQ(m.scalar_name, "density");
  auto [lo, hi] = scalar_range(m);
  EXPECT_NEAR(lo, 0.1926, 1e-4);
  EXPECT_NEAR(hi, 4.9775, 1e-4);
  const Bounds b = mesh_bounds(m);
  EXPECT_NEAR(b.lo[0], -7.8157, 1e-4);
  EXPECT_NEAR(b.hi[0], 14.3622, 1e-4);
  EXPECT_NEAR(b.hi[2], 5.7243, 1e-4);

  std::tie(lo, hi) = scalar_range(read_plot3d(xyz, q, "momentum-x"));
  EXPECT_NEAR(lo, -2.1835, 1e-4);
  EXPECT_NEAR(hi, 5.7903, 1e-4);
  std::tie(lo, hi) = scalar_range(read_plot3d(xyz, q, "energy"));
  EXPECT_NEAR(lo, 0.7690, 1e-4);
  EXPECT_NEAR(hi, 25.161, 1e-3);
  for (const char* name : {"pressure", "velocity-magnitude", "momentum-y", "momentum-z"})
    EXPECT_GT(scalar_range(read_plot3d(xyz, q, name)).second, 0) << name;

  // The 484 trailing bytes of the q file are ignored; load_mesh goes to PLOT3D with a q file.
  EXPECT_EQ(load_mesh(xyz, LoadOptions{"", q}).scalar, m.scalar);
  // Without a q file the grid has no arrays: no scalar name, 0 everywhere.
  m = load_mesh(xyz);
  EXPECT_EQ(m.scalar_name, "");
  EXPECT_EQ(scalar_range(m), std::make_pair(0.0, 0.0));
}

TEST(ReadPlot3d, Combustion) {
  TETCAST_REQUIRE_DATA("combustion/combxyz.bin");
  TETCAST_REQUIRE_DATA("combustion/combq.bin");
  const TetMesh m = read_plot3d(data_path("combustion/combxyz.bin"), data_path("combustion/combq.bin"));
  EXPECT_EQ(m.point_count(), 47025u);
  EXPECT_EQ(m.tet_count(), 215040u);
  const auto [lo, hi] = scalar_range(m);
  EXPECT_NEAR(lo, 0.1978, 1e-4);
  EXPECT_NEAR(hi, 0.7104, 1e-4);
  const Bounds b = mesh_bounds(m);
  EXPECT_NEAR(b.lo[2], 23.331, 1e-3);
  EXPECT_NEAR(b.hi[2], 36.195, 1e-3);
  // The README's triangle count: (4*215040 + 15616)/2.
  EXPECT_EQ(triangle_uses(m.tets).size(), 437888u);
}

TEST(ReadPlot3d, UnknownQuantityListsTheValidOnes) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinq.bin");
  try {
    read_plot3d(data_path("bluntfin/bluntfinxyz.bin"), data_path("bluntfin/bluntfinq.bin"), "vorticity");
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("vorticity"), std::string::npos) << m;
    EXPECT_NE(m.find("velocity-magnitude"), std::string::npos) << m;
  }
}

// PLOT3D files of a small grid in the layout variants the reader detects.
struct Plot3dLayout {
  bool big_endian = true;
  bool markers = false;
  bool block_count = false;
  bool float64 = false;
  bool iblank = false;
};

constexpr int kNi = 3, kNj = 4, kNk = 2;
constexpr int kN = kNi * kNj * kNk;

double grid_coord(int axis, int p) {
  const int i = p % kNi, j = (p / kNi) % kNj, k = p / (kNi * kNj);
  return axis == 0 ? i + 0.25 * j : axis == 1 ? 0.5 * j : 2.0 * k + 0.125 * i;
}

double q_value(int var, int p) { return var == 0 ? 1.0 + 0.5 * p : 0.25 * (var + p); }

void put_dims(ByteBuilder& b, const Plot3dLayout& l, std::array<int32_t, 3> dims) {
  if (l.block_count) {
    if (l.markers) b.put(int32_t(4));
    b.put(int32_t(1));
    if (l.markers) b.put(int32_t(4));
  }
  if (l.markers) b.put(int32_t(12));
  for (int32_t d : dims) b.put(d);
  if (l.markers) b.put(int32_t(12));
}

void put_real(ByteBuilder& b, const Plot3dLayout& l, double v) {
  if (l.float64) b.put(v);
  else b.put(float(v));
}

std::string plot3d_xyz(const Plot3dLayout& l) {
  ByteBuilder b(l.big_endian);
  put_dims(b, l, {kNi, kNj, kNk});
  const int32_t length = kN * (3 * (l.float64 ? 8 : 4) + (l.iblank ? 4 : 0));
  if (l.markers) b.put(length);
  for (int a = 0; a < 3; ++a)
    for (int p = 0; p < kN; ++p) put_real(b, l, grid_coord(a, p));
  if (l.iblank)
    for (int p = 0; p < kN; ++p) b.put(int32_t(p % 2));
  if (l.markers) b.put(length);
  return b.bytes();
}

std::string plot3d_q(const Plot3dLayout& l, std::array<int32_t, 3> dims = {kNi, kNj, kNk}) {
  ByteBuilder b(l.big_endian);
  put_dims(b, l, dims);
  const int32_t size = l.float64 ? 8 : 4;
  if (l.markers) b.put(4 * size);
  for (double h : {2.0, 0.0, 1e6, 1.0}) put_real(b, l, h);
  if (l.markers) b.put(4 * size).put(5 * kN * size);
  for (int v = 0; v < 5; ++v)
    for (int p = 0; p < kN; ++p) put_real(b, l, q_value(v, p));
  if (l.markers) b.put(5 * kN * size);
  return b.bytes();
}

TEST(ReadPlot3d, DetectsLayouts) {
  const fs::path xyz = scratch() / "grid.xyz", q = scratch() / "grid.q";
  for (int variant = 0; variant < 32; ++variant) {
    const Plot3dLayout l{bool(variant & 1), bool(variant & 2), bool(variant & 4), bool(variant & 8), bool(variant & 16)};
    SCOPED_TRACE("variant " + std::to_string(variant));
    write_file(xyz, plot3d_xyz(l));
    write_file(q, plot3d_q(l) + std::string(variant, '\0'));  // trailing bytes are allowed
    const TetMesh m = read_plot3d(xyz.string(), q.string(), "momentum-y");
    ASSERT_EQ(m.point_count(), size_t(kN));
    EXPECT_EQ(m.tet_count(), size_t(5 * (kNi - 1) * (kNj - 1) * (kNk - 1)));
    for (int p = 0; p < kN; ++p) {
      EXPECT_EQ(m.x[p], grid_coord(0, p));
      EXPECT_EQ(m.y[p], grid_coord(1, p));
      EXPECT_EQ(m.z[p], grid_coord(2, p));
      EXPECT_EQ(m.scalar[p], q_value(2, p));
    }
    EXPECT_EQ(count_non_positive(m), 0u);
  }
}

TEST(ReadPlot3d, DerivedQuantities) {
  const fs::path xyz = scratch() / "d.xyz", q = scratch() / "d.q";
  write_file(xyz, plot3d_xyz({}));
  write_file(q, plot3d_q({}));
  const int p = 5;
  const double rho = q_value(0, p), mx = q_value(1, p), my = q_value(2, p), mz = q_value(3, p), e = q_value(4, p);
  const double m2 = mx * mx + my * my + mz * mz;
  EXPECT_DOUBLE_EQ(read_plot3d(xyz.string(), q.string(), "pressure").scalar[p], 0.4 * (e - 0.5 * m2 / rho));
  EXPECT_DOUBLE_EQ(read_plot3d(xyz.string(), q.string(), "velocity-magnitude").scalar[p], std::sqrt(m2) / rho);
  EXPECT_DOUBLE_EQ(read_plot3d(xyz.string(), q.string()).scalar[p], rho);
  EXPECT_EQ(read_plot3d(xyz.string(), q.string()).scalar_name, "density");
}

TEST(ReadPlot3d, TruncatedAndMismatchedFilesAreErrors) {
  const fs::path xyz = scratch() / "t.xyz", q = scratch() / "t.q";
  for (bool markers : {false, true}) {
    const Plot3dLayout l{true, markers};
    const std::string grid = plot3d_xyz(l), solution = plot3d_q(l);
    write_file(q, solution);
    for (size_t n = 0; n < grid.size(); ++n) {
      write_file(xyz, grid.substr(0, n));
      EXPECT_THROW(read_plot3d(xyz.string(), q.string()), Error) << n;
    }
    write_file(xyz, grid);
    for (size_t n = 0; n < solution.size(); ++n) {
      write_file(q, solution.substr(0, n));
      EXPECT_THROW(read_plot3d(xyz.string(), q.string()), Error) << n;
    }
    write_file(q, plot3d_q(l, {kNi, kNj, kNk + 1}));
    try {
      read_plot3d(xyz.string(), q.string());
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("t.q: q file dims 3 x 4 x 3 do not match"), std::string::npos) << e.what();
    }
  }
}

// --- structured grid split -------------------------------------------------------------------

// A mildly curved right-handed grid, so the check does not rely on a box.
TetMesh grid_mesh(int ni, int nj, int nk, bool periodic) {
  TetMesh m;
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i) {
        if (periodic) {  // i around a cylinder, j along its axis, k outwards: right-handed
          const double angle = 2 * std::numbers::pi * i / ni, r = 1.0 + k;
          m.x.push_back(r * std::cos(angle));
          m.y.push_back(r * std::sin(angle));
          m.z.push_back(j);
        } else {
          m.x.push_back(i + 0.1 * j * j);
          m.y.push_back(j + 0.05 * i * k);
          m.z.push_back(k + 0.1 * i);
        }
      }
  m.scalar.assign(m.x.size(), 0.0);
  m.tets = split_structured_grid(ni, nj, nk, periodic);
  return m;
}

// The unique quad faces of the hexes, found from the point indices.
size_t unique_quads(int ni, int nj, int nk, bool periodic) {
  std::set<std::array<uint32_t, 4>> quads;
  const int cells_i = periodic ? ni : ni - 1;
  auto index = [&](int i, int j, int k) { return uint32_t(i % ni + ni * (j + nj * k)); };
  for (int k = 0; k + 1 < nk; ++k)
    for (int j = 0; j + 1 < nj; ++j)
      for (int i = 0; i < cells_i; ++i)
        for (int axis = 0; axis < 3; ++axis)
          for (int side = 0; side < 2; ++side) {
            std::array<uint32_t, 4> q{};
            int n = 0;
            for (int c = 0; c < 8; ++c) {
              const int d[3] = {c & 1, (c >> 1) & 1, (c >> 2) & 1};
              if (d[axis] == side) q[n++] = index(i + d[0], j + d[1], k + d[2]);
            }
            std::sort(q.begin(), q.end());
            quads.insert(q);
          }
  return quads.size();
}

void check_split(int ni, int nj, int nk, bool periodic) {
  SCOPED_TRACE(std::to_string(ni) + "x" + std::to_string(nj) + "x" + std::to_string(nk) + (periodic ? " periodic" : ""));
  const TetMesh m = grid_mesh(ni, nj, nk, periodic);
  const size_t hexes = size_t(periodic ? ni : ni - 1) * (nj - 1) * (nk - 1);
  ASSERT_EQ(m.tet_count(), 5 * hexes);
  EXPECT_EQ(count_non_positive(m, 1e-9), 0u);
  const auto uses = triangle_uses(m.tets);
  for (const auto& [tri, count] : uses) EXPECT_LE(count, 2) << tri[0] << " " << tri[1] << " " << tri[2];
  EXPECT_EQ(uses.size(), 4 * hexes + 2 * unique_quads(ni, nj, nk, periodic));
  EXPECT_EQ(face_components(m.tets), 1u);
}

TEST(SplitStructuredGrid, SmallGrids) {
  for (int ni = 2; ni <= 5; ++ni)
    for (int nj = 2; nj <= 4; ++nj)
      for (int nk = 2; nk <= 3; ++nk) check_split(ni, nj, nk, false);
}

TEST(SplitStructuredGrid, PeriodicInI) {
  for (int ni : {4, 6, 8})
    for (int nj = 2; nj <= 3; ++nj) check_split(ni, nj, 3, true);
}

TEST(SplitStructuredGrid, RejectsBadDims) {
  EXPECT_THROW(split_structured_grid(1, 3, 3), Error);
  EXPECT_THROW(split_structured_grid(3, 3, 0), Error);
  EXPECT_THROW(split_structured_grid(5, 3, 3, true), Error);
  EXPECT_THROW(split_structured_grid(70000, 70000, 2), Error);
}

// --- demo mesh ---------------------------------------------------------------------------------

TEST(DemoMesh, TwoPartsPositiveAndDeterministic) {
  const TetMesh m = make_demo_mesh();
  EXPECT_EQ(m.scalar_name, "demo");
  EXPECT_GE(m.tet_count(), 150000u);
  EXPECT_LE(m.tet_count(), 300000u);
  EXPECT_EQ(count_non_positive(m, 1e-9), 0u);
  EXPECT_EQ(face_components(m.tets), 2u);
  const auto [lo, hi] = scalar_range(m);
  EXPECT_GT(hi - lo, 0.5);
  const Bounds b = mesh_bounds(m);
  const double extent = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  EXPECT_GT(extent, 7);
  EXPECT_LT(extent, 14);
  // Every face is shared by at most two tets.
  std::vector<Triangle> faces;
  for (size_t t = 0; t < m.tet_count(); ++t)
    for (int f = 0; f < 4; ++f) faces.push_back(face(&m.tets[4 * t], f));
  std::sort(faces.begin(), faces.end());
  size_t triple = 0;
  for (size_t i = 2; i < faces.size(); ++i) triple += faces[i] == faces[i - 2];
  EXPECT_EQ(triple, 0u);
  const TetMesh again = make_demo_mesh();
  EXPECT_EQ(again.x, m.x);
  EXPECT_EQ(again.tets, m.tets);
  EXPECT_EQ(again.scalar, m.scalar);
}

}  // namespace
}  // namespace tetcast
