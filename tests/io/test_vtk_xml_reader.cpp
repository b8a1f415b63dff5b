// The VTK XML reader against VTK itself: tests/vtk_xml_reference.py writes
// meshes with VTK's XML writers in every encoding (ascii, base64, appended
// raw and base64; no compression, zlib, LZ4, LZMA; UInt32/UInt64 headers;
// Int32/Int64 ids; both byte orders) and dumps what VTK had in memory; each
// file must read back as exactly that. Plus the parallel files (seamless
// after welding), the VTK XML samples, and bad input.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// A python3 that has ParaView's vtkmodules (the first that imports them).
std::string vtk_python() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    const std::string cmd = std::string(py) + " -c 'import vtkmodules.vtkIOXML' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return "";
}

// The files VTK wrote, once for the whole test program.
class VtkFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!test::have_data("spx/spx.vtk")) return;
    const std::string py = vtk_python();
    if (py.empty()) return;
    dir_ = new fs::path(test::temp_dir("vtk_xml"));
    const std::string cmd = py + " '" + std::string(TETCAST_SOURCE_DIR) + "/tests/vtk_xml_reference.py' '" +
                            dir_->string() + "' '" + (test::data_dir() / "spx/spx.vtk").string() + "' >" +
                            (*dir_ / "python.log").string() + " 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      ADD_FAILURE() << "the VTK script failed: " << slurp(*dir_ / "python.log");
      return;
    }
    reference_ = new json(json::parse(slurp(*dir_ / "reference.json")));
  }
  static void TearDownTestSuite() {
    if (dir_) fs::remove_all(*dir_);
    delete dir_;
    delete reference_;
    dir_ = nullptr;
    reference_ = nullptr;
  }
  void SetUp() override {
    if (!test::have_data("spx/spx.vtk")) GTEST_SKIP() << "no dataset spx/spx.vtk";
    if (!reference_) GTEST_SKIP() << "no python3 with vtkmodules";
  }
  static fs::path file(const std::string& name) { return *dir_ / name; }
  static const json& ref() { return *reference_; }

  static inline fs::path* dir_ = nullptr;
  static inline json* reference_ = nullptr;
};

const DataArray* find(const std::vector<DataArray>& arrays, const std::string& name) {
  for (const DataArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

void expect_arrays(const std::vector<DataArray>& got, const json& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (const json& w : want) {
    const DataArray* a = find(got, w["name"]);
    ASSERT_TRUE(a) << what << ": no array " << w["name"];
    EXPECT_EQ(a->components, w["components"].get<int>()) << what << " " << a->name;
    EXPECT_EQ(a->values, w["values"].get<std::vector<double>>()) << what << " " << a->name;
  }
}

void expect_points(const CellMesh& m, const json& want, const std::string& what) {
  const std::vector<double> p = want["points"];
  ASSERT_EQ(m.point_count() * 3, p.size()) << what;
  for (size_t i = 0; i < m.point_count(); ++i) {
    ASSERT_EQ(m.x[i], p[3 * i]) << what << " point " << i;
    ASSERT_EQ(m.y[i], p[3 * i + 1]) << what << " point " << i;
    ASSERT_EQ(m.z[i], p[3 * i + 2]) << what << " point " << i;
  }
}

void expect_same_unstructured(const CellMesh& m, const json& want, const std::string& what) {
  expect_points(m, want, what);
  EXPECT_EQ(std::vector<int>(m.types.begin(), m.types.end()), want["types"].get<std::vector<int>>()) << what;
  EXPECT_EQ(m.offsets, want["offsets"].get<std::vector<uint64_t>>()) << what;
  EXPECT_EQ(m.connectivity, want["connectivity"].get<std::vector<uint32_t>>()) << what;
  const auto faces = want["faces"].get<std::vector<std::vector<uint32_t>>>();
  ASSERT_EQ(m.face_offsets.size(), faces.size() + 1) << what;
  for (size_t c = 0; c < faces.size(); ++c) {
    const std::vector<uint32_t> got(m.face_stream.begin() + long(m.face_offsets[c]),
                                    m.face_stream.begin() + long(m.face_offsets[c + 1]));
    EXPECT_EQ(got, faces[c]) << what << " cell " << c;
  }
  expect_arrays(m.point_data, want["point_data"], what + " point data");
  expect_arrays(m.cell_data, want["cell_data"], what + " cell data");
  EXPECT_EQ(m.active_scalars, want["active_scalars"].get<std::string>()) << what;
}

TEST_F(VtkFiles, EveryEncodingOfTheMixedMeshReadsAsVtkWroteIt) {
  int n = 0;
  for (const json& f : ref()["files"]) {
    if (f["mesh"] != "mixed") continue;
    const std::string name = f["file"];
    CellMesh m = read_cells(file(name).string());
    expect_same_unstructured(m, ref()["meshes"]["mixed"], name);
    EXPECT_EQ(m.format, "VTK XML UnstructuredGrid (.vtu)");
    // The string array is skipped, with a warning that names it.
    const bool warned = std::any_of(m.warnings.begin(), m.warnings.end(),
                                    [](const std::string& w) { return w.find("\"label\"") != std::string::npos; });
    EXPECT_TRUE(warned) << name;
    ++n;
  }
  EXPECT_EQ(n, 98);  // 2 ascii, 96 binary and appended combinations
}

TEST_F(VtkFiles, EveryEncodingOfSpxMatchesTheLegacyFile) {
  const CellMesh legacy = read_cells((test::data_dir() / "spx/spx.vtk").string());
  ASSERT_EQ(legacy.point_count(), ref()["meshes"]["spx"]["points"].get<size_t>());
  int n = 0;
  for (const json& f : ref()["files"]) {
    if (f["mesh"] != "spx") continue;
    const std::string name = f["file"];
    const CellMesh m = read_cells(file(name).string());
    ASSERT_EQ(m.point_count(), legacy.point_count()) << name;
    EXPECT_EQ(m.x, legacy.x) << name;
    EXPECT_EQ(m.y, legacy.y) << name;
    EXPECT_EQ(m.z, legacy.z) << name;
    EXPECT_EQ(m.types, legacy.types) << name;
    EXPECT_EQ(m.offsets, legacy.offsets) << name;
    EXPECT_EQ(m.connectivity, legacy.connectivity) << name;
    const DataArray* s = find(m.point_data, "scalars");
    ASSERT_TRUE(s) << name;
    EXPECT_EQ(s->values, legacy.point_data.at(0).values) << name;
    ++n;
  }
  EXPECT_EQ(n, 98);
}

TEST_F(VtkFiles, StructuredKindsReadAsImplicitBlocks) {
  int n = 0;
  for (const json& f : ref()["files"]) {
    const std::string mesh = f["mesh"];
    if (mesh != "sgrid" && mesh != "rgrid" && mesh != "image") continue;
    const std::string name = f["file"];
    const json& want = ref()["meshes"][mesh];
    const CellMesh m = read_cells(file(name).string());
    EXPECT_EQ((std::vector<int>{m.structured_dims.begin(), m.structured_dims.end()}), want["dims"].get<std::vector<int>>()) << name;
    EXPECT_TRUE(m.types.empty()) << name;
    if (mesh == "image") {
      // Origin + direction x index x spacing: the same sums VTK does, maybe not in the same order.
      const std::vector<double> p = want["points"];
      ASSERT_EQ(m.point_count() * 3, p.size());
      for (size_t i = 0; i < m.point_count(); ++i) {
        EXPECT_NEAR(m.x[i], p[3 * i], 1e-12) << name;
        EXPECT_NEAR(m.y[i], p[3 * i + 1], 1e-12) << name;
        EXPECT_NEAR(m.z[i], p[3 * i + 2], 1e-12) << name;
      }
    } else {
      expect_points(m, want, name);
    }
    expect_arrays(m.point_data, want["point_data"], name);
    expect_arrays(m.cell_data, want["cell_data"], name);
    EXPECT_EQ(m.active_scalars, "f") << name;
    const TetMesh t = TetMesh::from_cells(m);
    EXPECT_EQ(t.tet_count(), 5u * 4 * 3 * 2) << name;  // 24 hexes, 5 tets each
    ++n;
  }
  EXPECT_GE(n, 3 * 14);
}

uint64_t boundary_triangles(const CellMesh& m) {
  return mesh_info(*prepare(TetMesh::from_cells(m))).boundary_triangles;
}

TEST_F(VtkFiles, ParallelPiecesWeldIntoOneSeamlessMesh) {
  const CellMesh whole = read_cells(file("spx_appended_none_32_64_le.vtu").string());
  const CellMesh pieces = read_cells(file("spx4.pvtu").string());
  EXPECT_EQ(pieces.format, "VTK XML PUnstructuredGrid (.pvtu)");
  // The piece files together hold more points: the interfaces are repeated.
  uint64_t piece_points = 0;
  for (int i = 0; i < 4; ++i) piece_points += read_cells(file("spx4_" + std::to_string(i) + ".vtu").string()).point_count();
  EXPECT_GT(piece_points, whole.point_count());
  EXPECT_EQ(pieces.point_count(), whole.point_count());
  EXPECT_EQ(pieces.cell_count(), whole.cell_count());
  EXPECT_EQ(boundary_triangles(pieces), boundary_triangles(whole));
  EXPECT_EQ(boundary_triangles(whole), 2760u);  // the README's count

  const CellMesh image = read_cells(file("wavelet.vti").string());
  ASSERT_TRUE(image.structured());
  for (const char* name : {"wavelet3.pvts", "wavelet3.pvti"}) {
    const CellMesh m = read_cells(file(name).string());
    EXPECT_FALSE(m.structured()) << name;  // merged pieces are explicit hexahedra
    EXPECT_EQ(m.point_count(), image.point_count()) << name;
    EXPECT_EQ(m.cell_count(), image.cell_count()) << name;
    EXPECT_EQ(boundary_triangles(m), boundary_triangles(image)) << name;
    ASSERT_EQ(m.point_data.size(), 1u) << name;
    // Point data follows the welded points: same value at the same place.
    std::map<std::array<double, 3>, double> by_place;
    for (size_t i = 0; i < image.point_count(); ++i) by_place[{image.x[i], image.y[i], image.z[i]}] = image.point_data[0].values[i];
    for (size_t i = 0; i < m.point_count(); ++i)
      ASSERT_EQ((by_place[{m.x[i], m.y[i], m.z[i]}]), m.point_data[0].values[i]) << name << " point " << i;
  }
}

// --- bad input ---------------------------------------------------------------

std::string error_of(const fs::path& p) {
  try {
    (void)load_mesh(p.string());
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_REFUSED(path, ...)                                                   \
  do {                                                                              \
    const std::string message = error_of(path);                                     \
    EXPECT_NE(message.find((path).filename().string()), std::string::npos) << message; \
    for (const char* part : std::initializer_list<const char*>{__VA_ARGS__}) EXPECT_NE(message.find(part), std::string::npos) << message; \
  } while (0)

// Where array `name`'s bytes start in appended raw data, and the '_' marker.
size_t appended_array_start(const std::string& bytes, const std::string& name) {
  std::smatch m;
  const std::regex re("Name=\"" + name + "\"[^>]*offset=\"([0-9]+)\"");
  EXPECT_TRUE(std::regex_search(bytes, m, re)) << name;
  const size_t marker = bytes.find('_', bytes.find("<AppendedData"));
  return marker + 1 + std::stoul(m[1].str());
}

TEST_F(VtkFiles, BadInputIsRefusedWithTheFileArrayAndProblem) {
  const fs::path bad = test::temp_dir("vtk_xml_bad");
  auto variant = [&](const std::string& from, const std::string& to, auto&& edit) {
    std::string bytes = slurp(file(from));
    edit(bytes);
    spit(bad / to, bytes);
    return bad / to;
  };
  auto replace = [](std::string& s, const std::string& a, const std::string& b) {
    const size_t at = s.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    s.replace(at, a.size(), b);
  };

  // Truncated: half of an appended raw file.
  EXPECT_REFUSED(variant("spx_appended_none_32_64_le.vtu", "truncated.vtu", [](std::string& s) { s.resize(s.size() / 2); }),
                 "truncated");
  EXPECT_REFUSED(variant("spx_ascii_none_32_64_le.vtu", "truncated_ascii.vtu", [](std::string& s) { s.resize(s.size() / 2); }));
  // Bad base64 in the points of an inline binary file.
  EXPECT_REFUSED(variant("mixed_binary_none_32_64_le.vtu", "bad_base64.vtu",
                         [](std::string& s) {
                           const size_t at = s.find('>', s.find("Name=\"Points\"")) + 20;
                           s[at] = '*';
                         }),
                 "\"Points\"", "bad base64");
  // Corrupt compressed blocks: the first block of the points, overwritten.
  for (const char* comp : {"zlib", "lz4", "lzma"}) {
    const std::string name = std::string("spx_appended_") + comp + "_32_64_le.vtu";
    const fs::path p = variant(name, std::string("corrupt_") + comp + ".vtu", [](std::string& s) {
      const size_t start = appended_array_start(s, "Points");
      uint32_t nblocks;
      std::memcpy(&nblocks, &s[start], 4);
      uint32_t size0;
      std::memcpy(&size0, &s[start + 12], 4);
      const size_t data = start + 4 * (3 + nblocks);
      std::fill(s.begin() + long(data), s.begin() + long(data + size0), '\xff');
    });
    EXPECT_REFUSED(p, "\"Points\"", "block 0 is corrupt");
  }
  // A block header that claims terabytes: refused before allocating.
  EXPECT_REFUSED(variant("spx_appended_zlib_64_64_le.vtu", "terabytes.vtu",
                         [](std::string& s) {
                           const size_t start = appended_array_start(s, "Points");
                           const uint64_t huge = uint64_t(1) << 41;
                           std::memcpy(&s[start + 8], &huge, 8);   // block size
                           std::memcpy(&s[start + 16], &huge, 8);  // last block size
                         }),
                 "\"Points\"");
  EXPECT_REFUSED(variant("spx_appended_lzma_64_64_le.vtu", "terablocks.vtu",
                         [](std::string& s) {
                           const size_t start = appended_array_start(s, "Points");
                           const uint64_t huge = uint64_t(1) << 40;
                           std::memcpy(&s[start], &huge, 8);  // block count
                         }),
                 "\"Points\"", "blocks");
  // A lone (last) block under a block size of terabytes is fine: only the
  // last block's size counts, and nothing of the block size is allocated.
  {
    const fs::path p = variant("spx_appended_zlib_64_64_le.vtu", "lone_block.vtu", [](std::string& s) {
      const size_t start = appended_array_start(s, "types");
      uint64_t nblocks;
      std::memcpy(&nblocks, &s[start], 8);
      ASSERT_EQ(nblocks, 1u);
      const uint64_t huge = uint64_t(1) << 47;
      std::memcpy(&s[start + 8], &huge, 8);
    });
    EXPECT_EQ(read_cells(p.string()).types, read_cells(file("spx_appended_zlib_64_64_le.vtu").string()).types);
  }
  // An offset past the appended data.
  EXPECT_REFUSED(variant("mixed_appended_none_32_64_le.vtu", "offset.vtu",
                         [](std::string& s) {
                           const std::regex re("(Name=\"connectivity\"[^>]*offset=\")[0-9]+");
                           s = std::regex_replace(s, re, "$0123456789", std::regex_constants::format_first_only);
                         }),
                 "\"connectivity\"", "past the end");
  // NumberOfPoints that does not match the arrays.
  EXPECT_REFUSED(variant("mixed_appended_zlib_32_64_be.vtu", "count.vtu",
                         [&](std::string& s) { replace(s, "NumberOfPoints=\"20\"", "NumberOfPoints=\"21\""); }),
                 "\"Points\"", "wrong count");
  EXPECT_REFUSED(variant("mixed_ascii_none_32_64_le.vtu", "count_ascii.vtu",
                         [&](std::string& s) { replace(s, "NumberOfCells=\"5\"", "NumberOfCells=\"6\""); }),
                 "\"offsets\"", "wrong count");
  // Point ids out of range, unknown cell types (ascii files are easy to edit).
  EXPECT_REFUSED(variant("mixed_ascii_none_32_64_le.vtu", "ids.vtu",
                         [&](std::string& s) {
                           size_t at = s.find('>', s.find("Name=\"connectivity\"")) + 1;
                           while (std::isspace(static_cast<unsigned char>(s[at]))) ++at;
                           s.replace(at, 1, "77");  // the first id, 0, becomes 77 of 20 points
                         }),
                 "\"connectivity\"", "out of range");
  EXPECT_REFUSED(variant("mixed_ascii_none_32_64_le.vtu", "type.vtu",
                         [&](std::string& s) {
                           const size_t at = s.find('>', s.find("Name=\"types\"")) + 1;
                           const size_t twelve = s.find("12", at);
                           s.replace(twelve, 2, "99");
                         }),
                 "unknown cell type 99");
  // A point array one value short.
  EXPECT_REFUSED(variant("mixed_ascii_none_32_64_le.vtu", "short.vtu",
                         [&](std::string& s) { replace(s, "0.3353085692817603 ", ""); }),
                 "\"temperature\"", "wrong count");
  // Not XML at all after the root, and a PolyData.
  EXPECT_REFUSED(variant("mixed_ascii_none_32_64_le.vtu", "notxml.vtu", [&](std::string& s) { replace(s, "</Piece>", "</Peace>"); }),
                 "XML");
  spit(bad / "surface.vtp", "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\"><PolyData></PolyData></VTKFile>\n");
  EXPECT_REFUSED(bad / "surface.vtp", "VTK XML PolyData has no 3D cells");

  // Parallel files: a missing piece, a piece of the wrong kind, an extent outside.
  for (int i = 0; i < 4; ++i) fs::copy_file(file("spx4_" + std::to_string(i) + ".vtu"), bad / ("spx4_" + std::to_string(i) + ".vtu"), fs::copy_options::overwrite_existing);
  fs::copy_file(file("spx4.pvtu"), bad / "spx4.pvtu", fs::copy_options::overwrite_existing);
  ASSERT_NO_THROW(read_cells((bad / "spx4.pvtu").string()));
  fs::remove(bad / "spx4_2.vtu");
  EXPECT_REFUSED(bad / "spx4.pvtu", "Piece 2", "spx4_2.vtu", "cannot open");
  fs::copy_file(file("sgrid_ascii_none_32_32_le.vts"), bad / "spx4_2.vtu");
  EXPECT_REFUSED(bad / "spx4.pvtu", "Piece 2", "StructuredGrid", "does not fit");
  for (int i = 0; i < 3; ++i) fs::copy_file(file("wavelet3_" + std::to_string(i) + ".vts"), bad / ("wavelet3_" + std::to_string(i) + ".vts"), fs::copy_options::overwrite_existing);
  const fs::path pvts = variant("wavelet3.pvts", "wavelet3.pvts", [&](std::string& s) {
    s = std::regex_replace(s, std::regex("<Piece Extent=\"[0-9]+"), "<Piece Extent=\"-5",
                           std::regex_constants::format_first_only);
  });
  EXPECT_REFUSED(pvts, "Piece 0", "does not fit");
  fs::remove_all(bad);
}

// --- a second writer: meshio ----------------------------------------------------

// One tet in ASCII with the given text for one point coordinate and the
// values of a Float64 and a Float32 point array.
std::string ascii_tet(const std::string& coordinate, const std::string& f64, const std::string& f32) {
  return R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">
  <UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
    <PointData>
      <DataArray type="Float64" Name="wide" format="ascii">)" + f64 + R"(</DataArray>
      <DataArray type="Float32" Name="narrow" format="ascii">)" + f32 + R"(</DataArray>
    </PointData>
    <Points><DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">)" + coordinate +
         R"( 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
    <Cells>
      <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
    </Cells>
  </Piece></UnstructuredGrid>
</VTKFile>
)";
}

// ASCII values beyond the array type's range were read as 0 (1e400) or
// kept (1e39 in a Float32 array); the legacy, Gmsh and TetGen readers refuse
// them, and so does this one, naming the file, the array and the value.
// Values below the smallest normal number are read as strtod reads them.
TEST(VtkXmlAscii, ValuesBeyondTheTypesRangeAreRefused) {
  const fs::path dir = test::temp_dir("vtk_xml_range");
  const fs::path good = dir / "good.vtu";
  spit(good, ascii_tet("0", "1 2 3 1e-320", "1 2 3 1e-38"));
  const CellMesh m = read_cells(good.string());
  ASSERT_EQ(m.point_data.size(), 2u);
  EXPECT_EQ(m.point_data[0].values[3], std::strtod("1e-320", nullptr));
  EXPECT_GT(m.point_data[0].values[3], 0.0);
  EXPECT_EQ(m.point_data[1].values[3], 1e-38);

  const fs::path huge_point = dir / "huge_point.vtu";
  spit(huge_point, ascii_tet("1e400", "1 2 3 4", "1 2 3 4"));
  EXPECT_REFUSED(huge_point, "\"Points\"", "\"1e400\"", "out of the range of Float64");
  const fs::path huge_scalar = dir / "huge_scalar.vtu";
  spit(huge_scalar, ascii_tet("0", "1 -1e400 3 4", "1 2 3 4"));
  EXPECT_REFUSED(huge_scalar, "\"wide\"", "ascii value 1", "\"-1e400\"", "out of the range of Float64");
  const fs::path huge_float = dir / "huge_float.vtu";
  spit(huge_float, ascii_tet("0", "1 2 3 4", "1 2 1e39 4"));
  EXPECT_REFUSED(huge_float, "\"narrow\"", "ascii value 2", "\"1e39\"", "out of the range of Float32");
}

TEST(VtkXmlMeshio, MeshioFilesReadAsMeshioWroteThem) {
  const char* py = "/usr/bin/python3";
  if (std::system((std::string(py) + " -c 'import meshio, numpy' >/dev/null 2>&1").c_str()) != 0)
    GTEST_SKIP() << "no python3 with meshio";
  const fs::path dir = test::temp_dir("vtk_xml_meshio");
  const fs::path script = dir / "write.py";
  // Two hexahedra and a tetrahedron with point and cell data; the same mesh
  // written in meshio's three .vtu encodings, and its values as JSON.
  spit(script, R"(import json, sys, meshio, numpy as np
pts = np.array([[0,0,0],[1,0,0],[1,1,0],[0,1,0],[0,0,1],[1,0,1],[1,1,1],[0,1,1],
                [2,0,0],[2,1,0],[2,0,1],[2,1,1],[3,0.5,0.5]], dtype=float) * 0.75 + 0.125
cells = [("hexahedron", np.array([[0,1,2,3,4,5,6,7],[1,8,9,2,5,10,11,6]])), ("tetra", np.array([[8,9,10,12]]))]
pd = {"p": (pts[:, 0] ** 2 - pts[:, 1]).astype(np.float32), "v": pts[:, ::-1].copy()}
cd = {"m": [np.array([4, -2], dtype=np.int32), np.array([9], dtype=np.int32)]}
m = meshio.Mesh(pts, cells, point_data=pd, cell_data=cd)
for name, binary, comp in (("ascii", False, None), ("raw", True, None), ("zlib", True, "zlib"), ("lzma", True, "lzma")):
    meshio.vtu.write(sys.argv[1] + "/meshio_" + name + ".vtu", m, binary=binary, compression=comp)
json.dump({"points": pts.ravel().tolist(), "p": [float(x) for x in pd["p"]], "v": pd["v"].ravel().tolist(),
           "conn": [0,1,2,3,4,5,6,7,1,8,9,2,5,10,11,6,8,9,10,12], "m": [4, -2, 9]}, open(sys.argv[1] + "/ref.json", "w"))
)");
  ASSERT_EQ(std::system((std::string(py) + " '" + script.string() + "' '" + dir.string() + "' >/dev/null 2>&1").c_str()), 0);
  const json ref = json::parse(slurp(dir / "ref.json"));
  for (const char* name : {"ascii", "raw", "zlib", "lzma"}) {
    const fs::path p = dir / (std::string("meshio_") + name + ".vtu");
    const CellMesh m = read_cells(p.string());
    expect_points(m, ref, name);
    EXPECT_EQ(m.connectivity, ref["conn"].get<std::vector<uint32_t>>()) << name;
    EXPECT_EQ(m.types, (std::vector<uint8_t>{12, 12, 10})) << name;
    const DataArray* pa = find(m.point_data, "p");
    const DataArray* va = find(m.point_data, "v");
    const DataArray* ma = find(m.cell_data, "m");
    ASSERT_TRUE(pa && va && ma) << name;
    EXPECT_EQ(pa->values, ref["p"].get<std::vector<double>>()) << name;
    EXPECT_EQ(va->components, 3) << name;
    EXPECT_EQ(va->values, ref["v"].get<std::vector<double>>()) << name;
    EXPECT_EQ(ma->values, ref["m"].get<std::vector<double>>()) << name;
    EXPECT_EQ(TetMesh::from_cells(m).tet_count(), 2 * 6u + 1) << name;  // hexes split into 6 (min-id rule) or 5
  }
  fs::remove_all(dir);
}

// --- the samples in the data folder -------------------------------------------

TEST(VtkXmlSamples, EverySampleDoesWhatTheReadmeSays) {
  for (const char* name : {"Hexahedron.vtu", "TriQuadraticHexahedron.vtu", "QuadraticTetra.vtu", "QuadraticWedge.vtu",
                           "QuadraticPyramid.vtu", "Wedge.vtu", "StructuredGrid.vts", "cth.vtr", "hydrogen.vti"}) {
    const std::string rel = std::string("samples/") + name;
    if (!test::have_data(rel)) continue;
    const std::string path = (test::data_dir() / rel).string();
    const CellMesh cells = read_cells(path);
    const TetMesh mesh = load_mesh(path);
    EXPECT_GT(mesh.tet_count(), 0u) << name;
    const MeshInfo info = mesh_info(*prepare(mesh));
    EXPECT_GT(info.render_tets, 0u) << name;
    if (std::string(name) == "hydrogen.vti") {
      EXPECT_EQ((cells.structured_dims), (std::array<int, 3>{64, 64, 64}));
      EXPECT_EQ(cells.active_scalars, "probability_density");
    }
    if (std::string(name) == "cth.vtr") {
      EXPECT_EQ(cells.cell_count(), 524288u);
      EXPECT_TRUE(cells.point_data.empty());
      EXPECT_FALSE(cells.cell_data.empty());
    }
    if (std::string(name) == "Hexahedron.vtu") {
      EXPECT_EQ(cells.cell_count(), 7u);
      EXPECT_EQ(cells.active_scalars, "material");
    }
  }
  if (test::have_data("samples/ex-blow_5.vtm")) {
    try {
      (void)load_mesh((test::data_dir() / "samples/ex-blow_5.vtm").string());
      ADD_FAILURE() << "ex-blow_5.vtm has only 2D cells and must be refused";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("no 3D cells"), std::string::npos) << e.what();
    }
    // The 16 pieces are all read and merged before that.
    const CellMesh m = read_cells((test::data_dir() / "samples/ex-blow_5.vtm").string());
    EXPECT_EQ(m.format, "VTK XML vtkMultiBlockDataSet (.vtm)");
    EXPECT_GT(m.cell_count(), 0u);
  }
}

// Raw appended arrays larger than the reader's 32 MiB slices (a 1.6 M-tet
// mesh written by scripts/make_vtu_tets.py: 50 MB of Int64 connectivity)
// read as VTK's own XML reader reads them: the counts and weighted sums of
// the connectivity, the points and the point array.
TEST(VtkXmlReader, ArraysOfManySlicesReadAsVtkReadsThem) {
  const std::string py = vtk_python();
  if (py.empty()) GTEST_SKIP() << "no python3 with VTK";
  const fs::path dir = test::temp_dir("vtk_xml_slices"), vtu = dir / "tets.vtu", sums = dir / "sums.txt";
  const std::string src = TETCAST_SOURCE_DIR;
  const std::string write = py + " '" + src + "/scripts/make_vtu_tets.py' 64 '" + vtu.string() + "' >/dev/null";
  ASSERT_EQ(std::system(write.c_str()), 0);
  const std::string reference = py + " -c \"import sys, numpy as np\n"
      "from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader\n"
      "from vtkmodules.util.numpy_support import vtk_to_numpy\n"
      "r = vtkXMLUnstructuredGridReader(); r.SetFileName(sys.argv[1]); r.Update(); g = r.GetOutput()\n"
      "c = vtk_to_numpy(g.GetCells().GetConnectivityArray()).astype(np.float64)\n"
      "p = vtk_to_numpy(g.GetPoints().GetData()).astype(np.float64).reshape(-1)\n"
      "f = vtk_to_numpy(g.GetPointData().GetArray('f')).astype(np.float64)\n"
      "w = lambda n: np.arange(n) % 7 + 1.0\n"
      "print(g.GetNumberOfPoints(), g.GetNumberOfCells(), repr(float(c @ w(len(c)))), repr(float(p @ w(len(p)))), "
      "repr(float(f @ w(len(f)))))\" '" + vtu.string() + "' > '" + sums.string() + "'";
  ASSERT_EQ(std::system(reference.c_str()), 0);
  std::ifstream in(sums);
  uint64_t points = 0, cells = 0;
  double connectivity = 0, coordinates = 0, field = 0;
  in >> points >> cells >> connectivity >> coordinates >> field;
  const CellMesh m = read_cells(vtu.string());
  ASSERT_EQ(m.point_count(), points);
  ASSERT_EQ(m.cell_count(), cells);
  ASSERT_GT(m.connectivity.size() * 8, size_t(32) << 20);  // the Int64 array spans slices
  double c = 0, p = 0, f = 0;
  for (size_t i = 0; i < m.connectivity.size(); ++i) c += double(m.connectivity[i]) * double(i % 7 + 1);
  for (size_t i = 0; i < m.point_count(); ++i) {
    const double xyz[3] = {m.x[i], m.y[i], m.z[i]};
    for (int k = 0; k < 3; ++k) p += xyz[k] * double((3 * i + size_t(k)) % 7 + 1);
  }
  ASSERT_EQ(m.point_data.size(), 1u);
  for (size_t i = 0; i < m.point_data[0].values.size(); ++i) f += m.point_data[0].values[i] * double(i % 7 + 1);
  EXPECT_EQ(c, connectivity);  // (integers below 2^53: exact)
  EXPECT_NEAR(p, coordinates, 1e-9 * std::abs(coordinates));
  EXPECT_NEAR(f, field, 1e-9 * std::abs(field));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tetcast
