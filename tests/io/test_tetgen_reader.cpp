// The TetGen .node/.ele reader against files the tetgen program writes,
// compared with what meshio reads from them; 10-node tets checked by
// geometry; bad input.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/reader_registry.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  static const fs::path dir = test::temp_dir("tetgen");
  return dir;
}


// The command's output; *status is its exit code.
std::string capture(const std::string& command, int* status = nullptr) {
  const test::CommandResult r = test::run_command(command);
  if (status) *status = r.status;
  return r.output;
}

// A python3 with meshio and numpy, or empty.
const std::string& meshio_python() {
  static const std::string python = test::python_with("meshio, numpy");
  return python;
}

bool have_tetgen() { return std::system("command -v tetgen >/dev/null 2>&1") == 0; }

#define REQUIRE_TETGEN_AND_MESHIO()                                                   \
  do {                                                                                \
    if (!have_tetgen()) GTEST_SKIP() << "no tetgen program";                          \
    if (meshio_python().empty()) GTEST_SKIP() << "no python3 with meshio and numpy"; \
  } while (0)

// A unit cube with a second region inside (a smaller cube), as a .poly.
const char* kTwoRegions = R"(# two nested cubes
16 3 0 1
1 0 0 0 0
2 1 0 0 0
3 1 1 0 0
4 0 1 0 0
5 0 0 1 0
6 1 0 1 0
7 1 1 1 0
8 0 1 1 0
9 0.3 0.3 0.3 0
10 0.7 0.3 0.3 0
11 0.7 0.7 0.3 0
12 0.3 0.7 0.3 0
13 0.3 0.3 0.7 0
14 0.7 0.3 0.7 0
15 0.7 0.7 0.7 0
16 0.3 0.7 0.7 0
12 1
1 0 1
4 1 2 3 4
1 0 1
4 5 6 7 8
1 0 1
4 1 2 6 5
1 0 1
4 2 3 7 6
1 0 1
4 3 4 8 7
1 0 1
4 4 1 5 8
1 0 2
4 9 10 11 12
1 0 2
4 13 14 15 16
1 0 2
4 9 10 14 13
1 0 2
4 10 11 15 14
1 0 2
4 11 12 16 15
1 0 2
4 12 9 13 16
0
2
1 0.1 0.1 0.1 10 0.01
2 0.5 0.5 0.5 20 0.005
)";

// Runs tetgen on `input` in the scratch directory; the output base name.
fs::path run_tetgen(const std::string& input_name, const std::string& input, const std::string& switches) {
  const fs::path in = scratch() / input_name;
  test::write_file(in, input);
  const std::string command = "tetgen -" + switches + "Q '" + in.string() + "' >/dev/null 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return scratch() / (in.stem().string() + ".1");
}

// meshio's reading: points, tets (0-based), point data and cell data.
struct Reference {
  std::vector<double> xyz;
  std::vector<uint32_t> tets;
  std::map<std::string, std::vector<double>> point_data, cell_data;
};

Reference meshio_read(const fs::path& ele) {
  const fs::path script = scratch() / "dump.py";
  test::write_file(script, R"PY(
import sys, meshio, numpy as np
m = meshio.read(sys.argv[1])
print("xyz", " ".join("%.17g" % v for v in m.points.ravel()))
print("tets", " ".join(str(int(v)) for v in np.vstack([c.data for c in m.cells]).ravel()))
for n, a in m.point_data.items():
    print("pd", n, " ".join("%.17g" % v for v in np.ravel(a)))
for n, a in m.cell_data.items():
    print("cd", n, " ".join("%.17g" % v for v in np.concatenate([np.ravel(x) for x in a])))
)PY");
  int status = 0;
  const std::string text = capture(meshio_python() + " '" + script.string() + "' '" + ele.string() + "' 2>/dev/null", &status);
  EXPECT_EQ(status, 0);
  Reference r;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream w(line);
    std::string kind, name;
    w >> kind;
    if (kind == "pd" || kind == "cd") w >> name;
    std::vector<double> v;
    double d;
    while (w >> d) v.push_back(d);
    if (kind == "xyz") r.xyz = v;
    if (kind == "tets") r.tets.assign(v.begin(), v.end());
    if (kind == "pd") r.point_data[name] = v;
    if (kind == "cd") r.cell_data[name] = v;
  }
  return r;
}

const DataArray* find(const std::vector<DataArray>& arrays, const std::string& name) {
  for (const DataArray& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

void expect_same_as_meshio(const CellMesh& m, const Reference& r) {
  ASSERT_EQ(3 * m.point_count(), r.xyz.size());
  for (size_t i = 0; i < m.point_count(); ++i) {
    ASSERT_EQ(m.x[i], r.xyz[3 * i]) << i;
    ASSERT_EQ(m.y[i], r.xyz[3 * i + 1]) << i;
    ASSERT_EQ(m.z[i], r.xyz[3 * i + 2]) << i;
  }
  EXPECT_EQ(m.connectivity, r.tets);
  EXPECT_EQ(m.types, std::vector<uint8_t>(r.tets.size() / 4, kTetra));
  // meshio's names: tetgen:attrK (1-based) and tetgen:ref for the marker;
  // tetgen:ref for the first region attribute.
  for (const auto& [name, values] : r.point_data) {
    const std::string ours = name == "tetgen:ref" ? "boundary_marker" : "attribute_" + std::to_string(std::stoi(name.substr(11)) - 1);
    const DataArray* a = find(m.point_data, ours);
    ASSERT_TRUE(a) << ours;
    EXPECT_EQ(a->values, values) << name;
  }
  EXPECT_EQ(m.point_data.size(), r.point_data.size());
  if (r.cell_data.count("tetgen:ref")) {
    const DataArray* a = find(m.cell_data, "region");
    ASSERT_TRUE(a);
    EXPECT_EQ(a->values, r.cell_data.at("tetgen:ref"));
  }
}

TEST(TetgenReader, RegionsAndIndexBasesMatchMeshio) {
  REQUIRE_TETGEN_AND_MESHIO();
  for (const char* switches : {"pq1.4a0.01A", "pq1.4a0.01Az"}) {
    SCOPED_TRACE(switches);
    const fs::path base = run_tetgen("regions.poly", kTwoRegions, switches);
    for (const char* ext : {".ele", ".node"}) {
      const CellMesh m = read_cells(base.string() + ext);
      EXPECT_EQ(m.format, "TetGen .node/.ele");
      expect_same_as_meshio(m, meshio_read(base.string() + ".ele"));
      const DataArray* region = find(m.cell_data, "region");
      ASSERT_TRUE(region);
      std::map<double, size_t> regions;
      for (double v : region->values) ++regions[v];
      EXPECT_EQ(regions.size(), 2u);
      EXPECT_TRUE(regions.count(10) && regions.count(20));
    }
    const TetMesh t = load_mesh(base.string() + ".ele", LoadOptions{"region"});
    EXPECT_GT(t.tet_count(), 100u);
    EXPECT_EQ(t.cell_scalar.size(), t.tet_count());
  }
}

// Point attributes and markers: tetgen keeps them for the input points
// and interpolates them for the points it adds.
TEST(TetgenReader, PointAttributesMatchMeshio) {
  REQUIRE_TETGEN_AND_MESHIO();
  std::string node = "# 27 points of a 3 x 3 x 3 lattice, 2 attributes, markers\n27 3 2 1\n";
  int n = 1;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i, ++n)
        node += std::to_string(n) + " " + std::to_string(0.5 * i) + " " + std::to_string(0.5 * j + 0.01 * i) + " " +
                std::to_string(0.5 * k) + " " + std::to_string(i + 10 * j) + " " + std::to_string(-k) + " " +
                std::to_string(n % 3) + "\n";
  const fs::path base = run_tetgen("lattice.node", node, "");
  const CellMesh m = read_cells(base.string() + ".node");
  ASSERT_EQ(m.point_data.size(), 3u);
  EXPECT_EQ(m.point_data[0].name, "attribute_0");
  EXPECT_EQ(m.point_data[2].name, "boundary_marker");
  expect_same_as_meshio(m, meshio_read(base.string() + ".ele"));
}

// -o2: 10-node tets, whose points 4..9 are the midpoints of VTK's edges.
TEST(TetgenReader, QuadraticTetsInVtkOrder) {
  if (!have_tetgen()) GTEST_SKIP() << "no tetgen program";
  const fs::path base = run_tetgen("quadratic.poly", kTwoRegions, "pq1.4a0.02o2");
  const CellMesh m = read_cells(base.string() + ".ele");
  ASSERT_GT(m.cell_count(), 10u);
  const int edges[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
  for (size_t c = 0; c < m.cell_count(); ++c) {
    ASSERT_EQ(m.types[c], kQuadraticTetra);
    const uint32_t* p = &m.connectivity[m.offsets[c]];
    for (int e = 0; e < 6; ++e) {
      const uint32_t a = p[edges[e][0]], b = p[edges[e][1]], q = p[4 + e];
      ASSERT_NEAR(m.x[q], 0.5 * (m.x[a] + m.x[b]), 1e-12) << c << " " << e;
      ASSERT_NEAR(m.y[q], 0.5 * (m.y[a] + m.y[b]), 1e-12) << c << " " << e;
      ASSERT_NEAR(m.z[q], 0.5 * (m.z[a] + m.z[b]), 1e-12) << c << " " << e;
    }
  }
  const TetMesh t = load_mesh(base.string() + ".ele");
  EXPECT_EQ(t.tet_count(), m.cell_count());
}

// --- bad input ------------------------------------------------------------------------------

const char* kNode = "# a tet and a point\n5 3 1 1\n0 0 0 0 1.5 1\n1 1 0 0 2.5 1\n2 0 1 0 3.5 0\n3 0 0 1 4.5 1\n4 1 1 1 5 0\n";
const char* kEle = "2 4 1\n0 0 1 2 3 7\n1 1 2 3 4 8\n";

void expect_error(const std::string& node, const std::string& ele, const std::string& fragment) {
  test::write_file(scratch() / "bad.node", node);
  test::write_file(scratch() / "bad.ele", ele);
  try {
    read_cells((scratch() / "bad.ele").string());
    ADD_FAILURE() << "no error; expected one with \"" << fragment << "\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(TetgenReader, SmallFilesAndBadInput) {
  test::write_file(scratch() / "good.node", kNode);
  test::write_file(scratch() / "good.ele", kEle);
  const CellMesh m = read_cells((scratch() / "good.node").string());
  EXPECT_EQ(m.point_count(), 5u);
  EXPECT_EQ(m.connectivity, (std::vector<uint32_t>{0, 1, 2, 3, 1, 2, 3, 4}));
  ASSERT_EQ(m.point_data.size(), 2u);
  EXPECT_EQ(m.point_data[0].values, (std::vector<double>{1.5, 2.5, 3.5, 4.5, 5}));
  EXPECT_EQ(m.point_data[1].values, (std::vector<double>{1, 1, 0, 1, 0}));
  ASSERT_EQ(m.cell_data.size(), 1u);
  EXPECT_EQ(m.cell_data[0].values, (std::vector<double>{7, 8}));
  EXPECT_STREQ(io::choose_reader((scratch() / "good.ele").string(), {}).format, "TetGen .node/.ele");

  expect_error(kNode, with(kEle, "1 1 2 3 4 8", "1 1 2 3 5 8"), "has node 5 but the points are 0 to 4");
  expect_error(kNode, with(kEle, "1 1 2 3 4 8", "1 1 2 3 -1 8"), "out of range");
  expect_error(with(kNode, "5 3 1 1", "5000000000 3 1 1"), kEle, "the point count is 5000000000");
  expect_error(kNode, with(kEle, "2 4 1", "2000000000 4 1"), "the tet count is 2000000000");
  expect_error(with(kNode, "5 3 1 1", "5 2 1 1"), kEle, "dimension 2");
  expect_error(kNode, with(kEle, "2 4 1", "2 6 1"), "6 nodes per tet");
  expect_error(with(kNode, "3 0 0 1 4.5 1", "7 0 0 1 4.5 1"), kEle, "point index 7 where 3 was expected");
  expect_error(with(kNode, "5 3 1 1", "6 3 1 1"), kEle, "truncated");
  expect_error(kNode, with(kEle, "2 4 1", "3 4 1"), "truncated");
  expect_error(kNode, with(kEle, "0 0 1 2 3 7", "0 0 1 2 3"), "the line ends");
  expect_error(kNode, with(kEle, "0 0 1 2 3 7", "0 0 1 2 3 7 9"), "more values than the header says");
  expect_error(with(kNode, "0 0 0 0 1.5 1", "0 0 0 x 1.5 1"), kEle, "found \"x\"");
  std::remove((scratch() / "bad.ele").string().c_str());
  test::write_file(scratch() / "lonely.node", kNode);
  EXPECT_THROW(read_cells((scratch() / "lonely.node").string()), Error);
  // Every truncation of either file is an error.
  const std::string node = kNode, ele = kEle;
  for (size_t n = 0; n + 1 < node.size(); ++n) {
    test::write_file(scratch() / "cut.node", node.substr(0, n));
    test::write_file(scratch() / "cut.ele", ele);
    EXPECT_THROW(read_cells((scratch() / "cut.ele").string()), Error) << n;
  }
  for (size_t n = 0; n + 1 < ele.size(); ++n) {
    test::write_file(scratch() / "cut.node", node);
    test::write_file(scratch() / "cut.ele", ele.substr(0, n));
    EXPECT_THROW(read_cells((scratch() / "cut.ele").string()), Error) << n;
  }
}

}  // namespace
}  // namespace tetcast
