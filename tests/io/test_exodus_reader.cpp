// The Exodus II reader, against independent references: meshio and VTK's
// vtkExodusIIReader reading the same sample files (run at test time by
// tests/reference/exodus_*.py), and a mixed mesh with three time steps
// written by VTK's vtkExodusIIWriter whose values are known functions.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <exodusII.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/reader_registry.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string sample(const std::string& name) { return (test::data_dir() / "samples" / name).string(); }
fs::path scratch() { return test::temp_dir("exodus"); }
std::string script(const std::string& name) { return std::string(TETCAST_SOURCE_DIR) + "/tests/reference/" + name; }

// Debian's python3 has VTK (ParaView's modules), meshio and netCDF4.
const char* kPython = "/usr/bin/python3";

bool python_has(const std::string& modules) {
  const std::string command = std::string(kPython) + " -c 'import " + modules + "' > /dev/null 2>&1";
  return std::system(command.c_str()) == 0;
}

// Runs a reference script and parses the JSON it prints.
json run_script(const std::string& name, const std::string& args) {
  const std::string command = std::string(kPython) + " '" + script(name) + "' " + args + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return json();
  std::string output;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  if (pclose(pipe) != 0) return json();
  return json::parse(output, nullptr, false);
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const DataArray* find_array(const std::vector<DataArray>& arrays, const std::string& name) {
  for (const DataArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

int corners(int vtk_type) {
  switch (vtk_type) {
    case kTetra: case kQuadraticTetra: case kQuad: case kQuadraticQuad: case kBiquadraticQuad: return 4;
    case kHexahedron: case kQuadraticHexahedron: case kTriquadraticHexahedron: return 8;
    case kWedge: case kQuadraticWedge: case kBiquadraticQuadraticWedge: return 6;
    case kPyramid: case kQuadraticPyramid: return 5;
    case kTriangle: case kQuadraticTriangle: case kBiquadraticTriangle: return 3;
    case kLine: case kQuadraticEdge: return 2;
    default: return 1;
  }
}

// meshio's view of the file: points, cells per block, arrays (time step 0).
void expect_same_as_meshio(const CellMesh& m, const std::string& path) {
  const json ref = run_script("exodus_meshio.py", "'" + path + "'");
  ASSERT_TRUE(ref.is_object()) << "meshio could not read " << path;
  ASSERT_EQ(m.point_count(), ref["points"].get<size_t>());
  for (int c = 0; c < 3; ++c) {
    const std::vector<double>& axis = c == 0 ? m.x : c == 1 ? m.y : m.z;
    EXPECT_DOUBLE_EQ(axis.front(), ref["first_point"][c].get<double>());
    EXPECT_DOUBLE_EQ(axis.back(), ref["last_point"][c].get<double>());
  }
  size_t cell = 0;
  for (const json& block : ref["blocks"]) {
    ASSERT_LT(cell, m.cell_count());
    const std::vector<uint32_t> first = block["first"].get<std::vector<uint32_t>>();
    const int type = m.types[cell];
    // Corners are in the same place in Exodus and VTK order.
    for (int k = 0; k < corners(type); ++k) EXPECT_EQ(m.connectivity[m.offsets[cell] + size_t(k)], first[size_t(k)]);
    const size_t count = block["count"].get<size_t>();
    for (size_t c = cell; c < cell + count; ++c) EXPECT_EQ(m.types[c], type) << "cell " << c;
    cell += count;
  }
  EXPECT_EQ(cell, m.cell_count());
  auto compare = [](const std::vector<DataArray>& arrays, const json& want) {
    EXPECT_EQ(arrays.size(), want.size());
    for (const auto& [name, s] : want.items()) {
      const DataArray* a = find_array(arrays, name);
      ASSERT_NE(a, nullptr) << "no array " << name;
      EXPECT_EQ(a->components, s["components"].get<int>()) << name;
      EXPECT_EQ(a->tuples(), s["tuples"].get<size_t>()) << name;
      const auto [lo, hi] = std::minmax_element(a->values.begin(), a->values.end());
      EXPECT_DOUBLE_EQ(*lo, s["min"].get<double>()) << name;
      EXPECT_DOUBLE_EQ(*hi, s["max"].get<double>()) << name;
      const auto first = s["first"].get<std::vector<double>>();
      for (size_t k = 0; k < first.size(); ++k) EXPECT_DOUBLE_EQ(a->values[k], first[k]) << name;
    }
  };
  compare(m.point_data, ref["point_data"]);
  compare(m.cell_data, ref["cell_data"]);
}

// vtkExodusIIReader's view: per block the VTK type, count and the first
// cell's point coordinates in VTK order (higher-order node reordering).
void expect_same_as_vtk(const CellMesh& m, const std::string& path) {
  const json ref = run_script("exodus_vtk_reader.py", "'" + path + "'");
  ASSERT_TRUE(ref.is_array()) << "vtkExodusIIReader could not read " << path;
  size_t cell = 0;
  for (const json& block : ref) {
    if (block.is_null()) continue;
    ASSERT_LT(cell, m.cell_count());
    EXPECT_EQ(int(m.types[cell]), block["type"].get<int>()) << "cell " << cell;
    const json& points = block["first"];
    ASSERT_EQ(m.offsets[cell + 1] - m.offsets[cell], points.size()) << "cell " << cell;
    for (size_t k = 0; k < points.size(); ++k) {
      const uint32_t p = m.connectivity[m.offsets[cell] + k];
      const double xyz[3] = {m.x[p], m.y[p], m.z[p]};
      for (int c = 0; c < 3; ++c)  // VTK's reader gives single precision
        EXPECT_NEAR(xyz[c], points[k][c].get<double>(), 1e-6 * (1 + std::abs(xyz[c])))
            << "cell " << cell << " point " << k;
    }
    cell += block["count"].get<size_t>();
  }
  EXPECT_EQ(cell, m.cell_count());
}

std::string error_of(const std::string& path, const LoadOptions& options = {}) {
  try {
    (void)load_mesh(path, options);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// --- the samples -------------------------------------------------------------

TEST(ExodusReader, BoxOfTetsMatchesMeshio) {
  TETCAST_REQUIRE_DATA("samples/box-noglom.ex2");
  const CellMesh m = read_cells(sample("box-noglom.ex2"));
  EXPECT_EQ(m.format, "Exodus II");
  EXPECT_EQ(m.point_count(), 27u);
  EXPECT_EQ(m.cell_count(), 40u);
  EXPECT_EQ(std::count(m.types.begin(), m.types.end(), uint8_t(kTetra)), 40);
  EXPECT_EQ(m.point_data.size(), 3u);
  EXPECT_EQ(m.cell_data.size(), 6u);
  ASSERT_EQ(m.times.size(), 1u);
  EXPECT_EQ(m.time_step, 0);
  if (!python_has("meshio, netCDF4")) GTEST_SKIP() << "no meshio with netCDF4 for " << kPython;
  expect_same_as_meshio(m, sample("box-noglom.ex2"));
}

TEST(ExodusReader, BoxOfTetsPrepares) {
  TETCAST_REQUIRE_DATA("samples/box-noglom.ex2");
  const TetMesh t = load_mesh(sample("box-noglom.ex2"));
  EXPECT_EQ(t.tet_count(), 40u);
  EXPECT_EQ(t.scalar_name, "First Point Array");
  EXPECT_NE(prepare(t), nullptr);
}

TEST(ExodusReader, BiplaneBlocksMatchMeshioAndVtk) {
  TETCAST_REQUIRE_DATA("samples/biplane_rms_pressure_bs.exo");
  const std::string path = sample("biplane_rms_pressure_bs.exo");
  const CellMesh m = read_cells(path);
  EXPECT_EQ(m.point_count(), 774u);
  EXPECT_EQ(m.cell_count(), 741u);  // num_elem: every block is read
  std::map<int, size_t> by_type;
  for (uint8_t t : m.types) ++by_type[t];
  EXPECT_EQ(by_type[kHexahedron], 8u);
  EXPECT_EQ(by_type[kQuadraticHexahedron], 28u);
  EXPECT_EQ(by_type[kQuadraticTetra], 6u);
  EXPECT_EQ(by_type[kTetra], 3u);
  const TetMesh t = TetMesh::from_cells(m);
  EXPECT_EQ(t.origin.skipped_cells, 741u - 8 - 28 - 6 - 3);
  EXPECT_GT(t.tet_count(), 0u);
  if (python_has("meshio, netCDF4")) expect_same_as_meshio(m, path);
  if (python_has("vtkmodules.vtkIOExodus")) expect_same_as_vtk(m, path);
}

TEST(ExodusReader, QuadsOnlyHaveNoVolume) {
  TETCAST_REQUIRE_DATA("samples/coarseGrid.e");
  const CellMesh m = read_cells(sample("coarseGrid.e"));
  EXPECT_EQ(m.cell_count(), 100u);
  EXPECT_EQ(std::count(m.types.begin(), m.types.end(), uint8_t(kQuad)), 100);
  EXPECT_NE(error_of(sample("coarseGrid.e")).find("no 3D cells"), std::string::npos);
}

TEST(ExodusReader, RecognisedByContent) {
  TETCAST_REQUIRE_DATA("samples/box-noglom.ex2");
  const fs::path copy = scratch() / "box.bin";
  fs::copy_file(sample("box-noglom.ex2"), copy, fs::copy_options::overwrite_existing);
  EXPECT_STREQ(io::choose_reader(copy.string(), {}).format, "Exodus II");
  EXPECT_EQ(read_cells(copy.string()).cell_count(), 40u);
}

// --- a file VTK writes, with time steps --------------------------------------

struct MixedFile {
  std::string path;
  bool ok = false;
};

const MixedFile& mixed_file() {
  static MixedFile file = [] {
    MixedFile f;
    f.path = (scratch() / "mixed.exo").string();
    if (!python_has("vtkmodules.vtkIOExodus")) return f;
    const std::string command = std::string(kPython) + " '" + script("exodus_vtk_writer.py") + "' '" + f.path + "' > /dev/null 2>&1";
    f.ok = std::system(command.c_str()) == 0 && fs::exists(f.path);
    return f;
  }();
  return file;
}

#define REQUIRE_MIXED()                                                       \
  const MixedFile& mixed = mixed_file();                                      \
  if (!mixed.ok) GTEST_SKIP() << "VTK's Exodus writer (python3 vtkmodules) is not there"

// The cells exodus_vtk_writer.py writes (VTK order), by input number.
const std::vector<std::pair<int, std::vector<uint32_t>>> kMixedCells = {
    {kHexahedron, {0, 1, 4, 3, 6, 7, 10, 9}},
    {kHexahedron, {1, 2, 5, 4, 7, 8, 11, 10}},
    {kWedge, {6, 7, 12, 9, 10, 13}},
    {kPyramid, {0, 3, 4, 1, 14}},
    {kTetra, {2, 5, 8, 15}},
};
const double kMixedTimes[] = {0.5, 1.0, 1.5};

void expect_mixed_values(const CellMesh& m, int step) {
  const double t = kMixedTimes[step];
  ASSERT_EQ(m.times.size(), 3u);
  for (int s = 0; s < 3; ++s) EXPECT_DOUBLE_EQ(m.times[size_t(s)], kMixedTimes[s]);
  EXPECT_EQ(m.time_step, step);
  ASSERT_EQ(m.point_count(), 16u);
  ASSERT_EQ(m.cell_count(), 5u);
  const DataArray* temperature = find_array(m.point_data, "temperature");
  const DataArray* velocity = find_array(m.point_data, "velocity");
  const DataArray* pressure = find_array(m.cell_data, "pressure");
  ASSERT_TRUE(temperature && velocity && pressure);
  EXPECT_EQ(m.point_data.size(), 2u);  // velocityX/Y/Z became one vector
  ASSERT_EQ(velocity->components, 3);
  for (size_t p = 0; p < 16; ++p) {
    EXPECT_DOUBLE_EQ(temperature->values[p], m.x[p] + 2 * m.y[p] + 3 * m.z[p] + 10 * t) << "point " << p;
    EXPECT_DOUBLE_EQ(velocity->values[3 * p + 0], m.x[p] * t);
    EXPECT_DOUBLE_EQ(velocity->values[3 * p + 1], m.y[p] * t);
    EXPECT_DOUBLE_EQ(velocity->values[3 * p + 2], m.z[p] * t);
  }
  // The writer groups cells by type; the pressure says which input cell each is.
  std::vector<bool> seen(kMixedCells.size());
  for (size_t c = 0; c < 5; ++c) {
    const double input = (pressure->values[c] - t) / 100;
    const size_t n = size_t(std::lround(input));
    ASSERT_LT(n, kMixedCells.size());
    EXPECT_DOUBLE_EQ(pressure->values[c], 100.0 * double(n) + t);
    seen[n] = true;
    EXPECT_EQ(int(m.types[c]), kMixedCells[n].first) << "cell " << c;
    const std::vector<uint32_t> points(m.connectivity.begin() + long(m.offsets[c]),
                                       m.connectivity.begin() + long(m.offsets[c + 1]));
    EXPECT_EQ(points, kMixedCells[n].second) << "cell " << c;
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), true), 5);
}

TEST(ExodusReader, EveryTimeStepOfAVtkWrittenFile) {
  REQUIRE_MIXED();
  for (int step = 0; step < 3; ++step) {
    LoadOptions options;
    options.time_step = step;
    SCOPED_TRACE("time step " + std::to_string(step));
    expect_mixed_values(read_cells(mixed.path, options), step);
  }
  SCOPED_TRACE("the default (last) time step");
  expect_mixed_values(read_cells(mixed.path), 2);
}

// The same file in an HDF5 container, read through the child process.
TEST(ExodusReader, EveryTimeStepOfTheHdf5Copy) {
  REQUIRE_MIXED();
  if (!python_has("netCDF4")) GTEST_SKIP() << "no netCDF4 for " << kPython;
  const std::string copy = (scratch() / "mixed_hdf5.exo").string();
  const std::string command = std::string(kPython) + " '" + script("netcdf4_copy.py") + "' '" + mixed.path + "' '" + copy + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  ASSERT_EQ(file_bytes(copy).substr(1, 3), "HDF");
  for (int step = 0; step < 3; ++step) {
    LoadOptions options;
    options.time_step = step;
    SCOPED_TRACE("time step " + std::to_string(step));
    const CellMesh m = read_cells(copy, options);
    EXPECT_EQ(m.source, copy);
    expect_mixed_values(m, step);
  }
}

TEST(ExodusReader, TimeStepOutOfRangeNamesTheCount) {
  REQUIRE_MIXED();
  LoadOptions options;
  options.time_step = 3;
  EXPECT_NE(error_of(mixed.path, options).find("the file has 3 time steps"), std::string::npos);
}

TEST(ExodusReader, MixedCellsSplitIntoPositiveTets) {
  REQUIRE_MIXED();
  LoadOptions options;
  options.scalar = "pressure";
  const TetMesh t = load_mesh(mixed.path, options);
  // hexes 5 or 6 tets each, wedge 3, pyramid 2, tet 1
  EXPECT_GE(t.tet_count(), 2u * 5 + 3 + 2 + 1);
  for (size_t k = 0; k < t.tet_count(); ++k) {
    const uint32_t* v = &t.tets[4 * k];
    double e[3][3];
    for (int r = 0; r < 3; ++r) {
      e[r][0] = t.x[v[r + 1]] - t.x[v[0]];
      e[r][1] = t.y[v[r + 1]] - t.y[v[0]];
      e[r][2] = t.z[v[r + 1]] - t.z[v[0]];
    }
    const double volume6 = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                           e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                           e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
    EXPECT_GT(volume6, 0) << "tet " << k << " of cell " << t.tet_cell[k];
  }
  EXPECT_NE(prepare(t), nullptr);
}

TEST(ExodusReader, BlockWithoutAnElementVariableGetsZeroAndAWarning) {
  REQUIRE_MIXED();
  if (!python_has("netCDF4")) GTEST_SKIP() << "no netCDF4 for " << kPython;
  const fs::path copy = scratch() / "untrue.exo";
  fs::copy_file(mixed.path, copy, fs::copy_options::overwrite_existing);
  // The truth table says block 2 (the hexahedra) has no "pressure".
  const std::string command = std::string(kPython) + " -c \"import netCDF4; d = netCDF4.Dataset('" + copy.string() +
                              "', 'a'); d.variables['elem_var_tab'][1, 0] = 0; d.close()\"";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const CellMesh m = read_cells(copy.string());
  const DataArray* pressure = find_array(m.cell_data, "pressure");
  ASSERT_NE(pressure, nullptr);
  size_t zeros = 0;
  for (size_t c = 0; c < m.cell_count(); ++c) {
    if (m.types[c] == kHexahedron) EXPECT_EQ(pressure->values[c], 0.0);
    else EXPECT_GT(pressure->values[c], 0.0);
    zeros += pressure->values[c] == 0.0;
  }
  EXPECT_EQ(zeros, 2u);
  EXPECT_TRUE(std::any_of(m.warnings.begin(), m.warnings.end(), [](const std::string& w) {
    return w.find("\"pressure\" is not defined on block") != std::string::npos;
  }));
}

// A file written with the Exodus library: two tets in block 1 (unless
// `with_tets` is false) and one element of a type tetcast does not know in
// block 2; classic netCDF or HDF5.
fs::path unknown_type_file(const std::string& name, bool hdf5, bool with_tets) {
  const fs::path path = scratch() / name;
  int cpu = 8, io = 8;
  const int id = ex_create(path.c_str(), EX_CLOBBER | (hdf5 ? EX_NETCDF4 : 0), &cpu, &io);
  EXPECT_GE(id, 0);
  EXPECT_GE(ex_put_init(id, "unknown type", 3, 5, with_tets ? 3 : 1, with_tets ? 2 : 1, 0, 0), 0);
  const double x[5] = {0, 1, 0, 0, 1}, y[5] = {0, 0, 1, 0, 1}, z[5] = {0, 0, 0, 1, 1};
  EXPECT_GE(ex_put_coord(id, x, y, z), 0);
  if (with_tets) {
    EXPECT_GE(ex_put_block(id, EX_ELEM_BLOCK, 1, "TETRA", 2, 4, 0, 0, 0), 0);
    const int tets[8] = {1, 2, 3, 4, 2, 3, 4, 5};
    EXPECT_GE(ex_put_conn(id, EX_ELEM_BLOCK, 1, tets, nullptr, nullptr), 0);
  }
  EXPECT_GE(ex_put_block(id, EX_ELEM_BLOCK, 2, "SUPERELEMENT", 1, 3, 0, 0, 0), 0);
  const int element[3] = {1, 2, 3};
  EXPECT_GE(ex_put_conn(id, EX_ELEM_BLOCK, 2, element, nullptr, nullptr), 0);
  ex_close(id);
  return path;
}

// The warning about a block of an unknown element type names the block and
// counts its elements, from either container (HDF5 files are read in a
// child process, which sends the warnings back); where nothing is left to
// render, the error says so instead of "the file has no cells".
TEST(ExodusReader, UnknownElementTypesAreCountedInTheWarningAndTheError) {
  const std::string warning = "the 1 elements of block 2 (type \"SUPERELEMENT\") are left out";
  for (const bool hdf5 : {false, true}) {
    SCOPED_TRACE(hdf5 ? "HDF5" : "classic");
    const fs::path both = unknown_type_file(hdf5 ? "unknown_h.exo" : "unknown_c.exo", hdf5, true);
    const CellMesh m = read_cells(both.string());
    EXPECT_EQ(m.cell_count(), 2u);
    EXPECT_TRUE(std::any_of(m.warnings.begin(), m.warnings.end(),
                            [&](const std::string& w) { return w.find(warning) != std::string::npos; }));
    const fs::path only = unknown_type_file(hdf5 ? "only_unknown_h.exo" : "only_unknown_c.exo", hdf5, false);
    const std::string message = error_of(only.string());
    EXPECT_NE(message.find("no 3D cells"), std::string::npos) << message;
    EXPECT_NE(message.find(warning), std::string::npos) << message;
  }
}

TEST(ExodusReader, QuadraticNodeOrderIsVtkReaders) {
  if (!python_has("vtkmodules.vtkIOExodus, netCDF4")) GTEST_SKIP() << "no VTK or netCDF4 for " << kPython;
  const std::string path = (scratch() / "quadratic.exo").string();
  const std::string command = std::string(kPython) + " '" + script("exodus_vtk_quadratic.py") + "' '" + path + "' > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const CellMesh m = read_cells(path);
  ASSERT_EQ(m.cell_count(), 6u);
  std::vector<int> types(m.types.begin(), m.types.end());
  std::sort(types.begin(), types.end());
  EXPECT_EQ(types, (std::vector<int>{kQuadraticTetra, kQuadraticHexahedron, kQuadraticWedge, kQuadraticPyramid,
                                     kTriquadraticHexahedron, kBiquadraticQuadraticWedge}));
  expect_same_as_vtk(m, path);
}

// --- bad files -----------------------------------------------------------------

void write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}


// Every prefix and many corrupted copies: an Error or a mesh, never a
// crash. A prefix is never read as a mesh: the data it lacks would be zeros.
void never_crash(const std::string& whole, const std::string& extension) {
  const fs::path path = scratch() / ("cut" + extension);
  size_t readable = 0;
  for (size_t n = 0; n < whole.size(); ++n) {
    write_file(path, whole.substr(0, n));
    readable += error_of(path.string()).empty();
  }
  EXPECT_EQ(readable, 0u);
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 300; ++trial) {
    std::string bytes = whole;
    for (int k = 0; k < 4; ++k) bytes[rng() % bytes.size()] = char(rng());
    write_file(path, bytes);
    (void)error_of(path.string());
  }
}

TEST(ExodusReader, TruncatedAndCorruptedNeverCrash) {
  TETCAST_REQUIRE_DATA("samples/box-noglom.ex2");
  never_crash(file_bytes(sample("box-noglom.ex2")), ".ex2");
}

TEST(ExodusReader, TruncatedHdf5NeverCrashes) {
  TETCAST_REQUIRE_DATA("samples/biplane_rms_pressure_bs.exo");
  const std::string whole = file_bytes(sample("biplane_rms_pressure_bs.exo"));
  const fs::path path = scratch() / "cut.exo";
  for (size_t n : {size_t(8), size_t(512), size_t(4096), whole.size() / 3, whole.size() / 2, whole.size() - 100}) {
    write_file(path, whole.substr(0, n));
    EXPECT_NE(error_of(path.string()), "") << n << " bytes";
  }
}

// Four bytes changed in the HDF5 sample make libhdf5 read wild memory inside
// nc_open (found by corrupting the file at random): an Error, not a crash.
TEST(ExodusReader, Hdf5LibraryCrashIsAnError) {
  TETCAST_REQUIRE_DATA("samples/biplane_rms_pressure_bs.exo");
  std::string bytes = file_bytes(sample("biplane_rms_pressure_bs.exo"));
  ASSERT_GT(bytes.size(), 269606u);
  bytes[8045] = char(022), bytes[128806] = char(0363), bytes[265108] = char(011), bytes[269606] = char(0141);
  const fs::path path = scratch() / "wild.exo";
  write_file(path, bytes);
  const std::string message = error_of(path.string());
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
}

// A CDF-1 header, built byte by byte: dimensions (name, length), then one
// variable over `var_dims` of value type `type`, its data after the header.
std::string classic_file(const std::vector<std::pair<std::string, uint32_t>>& dims, const std::string& var,
                         const std::vector<uint32_t>& var_dims, uint32_t type) {
  std::string out("CDF\x01", 4);
  auto word = [&](uint32_t v) {
    for (int k = 3; k >= 0; --k) out.push_back(char((v >> (8 * k)) & 0xFF));
  };
  auto name = [&](const std::string& n) {
    word(uint32_t(n.size()));
    out += n;
    out.append((4 - n.size() % 4) % 4, '\0');
  };
  word(0);  // records
  word(0x0A), word(uint32_t(dims.size()));
  for (const auto& [n, length] : dims) name(n), word(length);
  word(0), word(0);  // no global attributes
  word(0x0B), word(1);
  name(var);
  word(uint32_t(var_dims.size()));
  for (uint32_t d : var_dims) word(d);
  word(0), word(0);  // no attributes
  word(type);
  word(24);  // vsize
  word(uint32_t(out.size() + 4));  // begin: right after this word
  out.append(64, '\0');
  return out;
}

// A value type a classic file cannot hold (12, a string): the netCDF
// library sizes it as 0 and divides by that inside nc_open (SIGFPE, found
// by fuzzing). Refused before the library sees it; the record dimension
// out of place, which the library reports itself, still reads as an error.
TEST(ExodusReader, ValueTypesAClassicFileCannotHoldAreRefused) {
  const fs::path path = scratch() / "bad_type.exo";
  write_file(path, classic_file({{"num_nodes", 3}}, "coordx", {0}, 12));
  std::string message = error_of(path.string());
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("value type 12"), std::string::npos) << message;

  write_file(path, classic_file({{"time_step", 0}, {"num_nodes", 3}, {"num_dim", 3}}, "vals", {1, 0, 2}, 6));
  message = error_of(path.string());
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
}

TEST(ExodusReader, TruncatedFileIsAnErrorNamingIt) {
  TETCAST_REQUIRE_DATA("samples/box-noglom.ex2");
  const std::string whole = file_bytes(sample("box-noglom.ex2"));
  const fs::path path = scratch() / "half.ex2";
  write_file(path, whole.substr(0, whole.size() / 2));
  const std::string message = error_of(path.string());
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
}

TEST(ExodusReader, NetcdfButNotExodus) {
  if (!python_has("netCDF4")) GTEST_SKIP() << "no netCDF4 for " << kPython;
  const fs::path path = scratch() / "plain.nc";
  const std::string command = std::string(kPython) +
                              " -c \"import netCDF4; d = netCDF4.Dataset('" + path.string() +
                              "', 'w', format='NETCDF3_CLASSIC'); d.createDimension('n', 3); "
                              "v = d.createVariable('v', 'f8', ('n',)); v[:] = [1, 2, 3]; d.close()\"";
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_NE(error_of(path.string()).find("a netCDF/HDF5 file but not Exodus II"), std::string::npos)
      << error_of(path.string());
}

}  // namespace
}  // namespace tetcast
