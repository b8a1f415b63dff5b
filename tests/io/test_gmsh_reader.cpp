// The Gmsh MSH reader against independent writers and readers: files that
// the gmsh program meshes and meshio writes, compared with what meshio
// reads from the same files; the quadratic node order checked by geometry;
// time steps and sparse tags from files written out here; bad input.
#include <array>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <algorithm>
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
  static const fs::path dir = test::temp_dir("gmsh");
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

#define REQUIRE_GMSH_AND_MESHIO()                                                  \
  do {                                                                             \
    if (!test::have_program("gmsh")) GTEST_SKIP() << "no gmsh program";                  \
    if (meshio_python().empty()) GTEST_SKIP() << "no python3 with meshio and numpy"; \
  } while (0)

// Meshes `geo` with gmsh into `out`; false if gmsh fails.
bool run_gmsh(const std::string& geo, const std::string& args, const fs::path& out) {
  const fs::path geo_path = scratch() / (out.stem().string() + ".geo");
  test::write_file(geo_path, geo);
  const std::string command = "gmsh -3 '" + geo_path.string() + "' " + args + " -v 0 -o '" + out.string() + "' >/dev/null 2>&1";
  return std::system(command.c_str()) == 0 && fs::exists(out);
}

// What meshio reads from a file: points, cells (VTK type numbers, VTK node
// order, as meshio converts them) with their non-"gmsh:" cell data, and the
// point data.
constexpr const char* kMeshioDump = R"PY(
import sys, meshio, numpy as np
VTK = {"vertex": 1, "line": 3, "triangle": 5, "quad": 9, "tetra": 10, "hexahedron": 12, "wedge": 13,
       "pyramid": 14, "line3": 21, "triangle6": 22, "quad8": 23, "tetra10": 24, "hexahedron20": 25,
       "wedge15": 26, "pyramid13": 27, "quad9": 28, "hexahedron27": 29, "wedge18": 32, "line4": 35,
       "triangle10": 69, "quad16": 70, "tetra20": 71, "hexahedron64": 72, "pyramid14": 74}
m = meshio.read(sys.argv[1])
out = sys.stdout
out.write("points %d\n" % len(m.points))
for p in m.points:
    out.write("p %.17g %.17g %.17g\n" % (p[0], p[1], p[2]))
names = sorted(n for n in m.cell_data if not n.startswith("gmsh:"))
for b, c in enumerate(m.cells):
    for i, cell in enumerate(c.data):
        vals = []
        for n in names:
            vals += [float(v) for v in np.ravel(m.cell_data[n][b][i])]
        out.write("c %d %s | %s\n" % (VTK[c.type], " ".join(str(int(v)) for v in cell), " ".join("%.17g" % v for v in vals)))
for n in sorted(m.point_data):
    if n.startswith("gmsh:"):
        continue
    a = np.asarray(m.point_data[n], dtype=float).reshape(len(m.points), -1)
    out.write("pd %s %d %s\n" % (n, a.shape[1], " ".join("%.17g" % v for v in a.ravel())))
)PY";

struct Reference {
  std::vector<std::array<double, 3>> points;
  std::map<int, std::vector<std::vector<uint32_t>>> cells;  // by VTK type, in file order
  std::map<int, std::vector<double>> cell_values;           // by VTK type: the cell arrays, sorted by name
  std::map<std::string, std::pair<int, std::vector<double>>> point_data;
};

std::optional<Reference> meshio_read(const fs::path& path) {
  const fs::path script = scratch() / "dump.py";
  if (!fs::exists(script)) test::write_file(script, kMeshioDump);
  int status = 0;
  const std::string text = capture(meshio_python() + " '" + script.string() + "' '" + path.string() + "' 2>/dev/null", &status);
  if (status != 0) return std::nullopt;
  Reference r;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    if (kind == "p") {
      std::array<double, 3> p{};
      words >> p[0] >> p[1] >> p[2];
      r.points.push_back(p);
    } else if (kind == "c") {
      int type;
      words >> type;
      std::vector<uint32_t> ids;
      std::string w;
      while (words >> w && w != "|") ids.push_back(uint32_t(std::stoul(w)));
      r.cells[type].push_back(ids);
      double v;
      while (words >> v) r.cell_values[type].push_back(v);
    } else if (kind == "pd") {
      std::string name;
      int components;
      words >> name >> components;
      std::vector<double> values;
      double v;
      while (words >> v) values.push_back(v);
      r.point_data[name] = {components, values};
    }
  }
  return r;
}

// The mesh as read, grouped like the reference.
void expect_same_as_meshio(const CellMesh& m, const Reference& r) {
  ASSERT_EQ(m.point_count(), r.points.size());
  for (size_t i = 0; i < r.points.size(); ++i) {
    ASSERT_EQ(m.x[i], r.points[i][0]) << i;
    ASSERT_EQ(m.y[i], r.points[i][1]) << i;
    ASSERT_EQ(m.z[i], r.points[i][2]) << i;
  }
  std::map<int, std::vector<std::vector<uint32_t>>> cells;
  std::map<int, std::vector<double>> values;
  std::vector<const DataArray*> arrays;
  for (const DataArray& a : m.cell_data) arrays.push_back(&a);
  std::sort(arrays.begin(), arrays.end(), [](auto* a, auto* b) { return a->name < b->name; });
  for (size_t c = 0; c < m.cell_count(); ++c) {
    cells[m.types[c]].emplace_back(m.connectivity.begin() + ptrdiff_t(m.offsets[c]),
                                   m.connectivity.begin() + ptrdiff_t(m.offsets[c + 1]));
    for (const DataArray* a : arrays)
      for (int k = 0; k < a->components; ++k) values[m.types[c]].push_back(a->values[c * size_t(a->components) + size_t(k)]);
  }
  ASSERT_EQ(cells.size(), r.cells.size());
  for (const auto& [type, list] : r.cells) {
    SCOPED_TRACE("VTK type " + std::to_string(type));
    ASSERT_EQ(cells[type].size(), list.size());
    // meshio keeps Gmsh's order beyond the corners for these two (the
    // geometry check covers their order): the corners and the point sets.
    const int corners = type == kBiquadraticQuadraticWedge ? 6 : type == kLagrangePyramid ? 5 : 0;
    for (size_t i = 0; i < list.size(); ++i) {
      if (!corners) {
        ASSERT_EQ(cells[type][i], list[i]) << "cell " << i;
        continue;
      }
      std::vector<uint32_t> a = cells[type][i], b = list[i];
      ASSERT_TRUE(std::equal(a.begin(), a.begin() + corners, b.begin(), b.begin() + corners)) << "cell " << i;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      ASSERT_EQ(a, b) << "cell " << i;
    }
  }
  for (const auto& [type, list] : r.cell_values) EXPECT_EQ(values[type], list) << type;
  size_t compared = 0;
  for (const DataArray& a : m.point_data) {
    auto it = r.point_data.find(a.name);
    ASSERT_NE(it, r.point_data.end()) << a.name;
    EXPECT_EQ(a.components, it->second.first) << a.name;
    EXPECT_EQ(a.values, it->second.second) << a.name;
    ++compared;
  }
  EXPECT_EQ(compared, r.point_data.size());
}

// VTK's corner sets of the extra points of the quadratic cells: point k is
// the mean of these corners (on a mesh with straight edges and flat faces).
std::vector<std::vector<int>> mean_of(int type) {
  const std::vector<std::vector<int>> tet = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
  std::vector<std::vector<int>> hex = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  std::vector<std::vector<int>> wedge = {{0, 1}, {1, 2}, {2, 0}, {3, 4}, {4, 5}, {5, 3}, {0, 3}, {1, 4}, {2, 5}};
  std::vector<std::vector<int>> pyramid = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {1, 4}, {2, 4}, {3, 4}};
  switch (type) {
    case kQuadraticTetra: return tet;
    case kQuadraticHexahedron: return hex;
    case kTriquadraticHexahedron:
      for (auto f : std::vector<std::vector<int>>{{0, 3, 7, 4}, {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 2, 6, 7},
                                                  {0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 2, 3, 4, 5, 6, 7}})
        hex.push_back(f);
      return hex;
    case kQuadraticWedge: return wedge;
    case kBiquadraticQuadraticWedge:
      for (auto f : std::vector<std::vector<int>>{{0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}) wedge.push_back(f);
      return wedge;
    case kQuadraticPyramid: return pyramid;
    case kLagrangePyramid: pyramid.push_back({0, 1, 2, 3}); return pyramid;
    default: return {};
  }
}

int corner_count(int type) {
  switch (type) {
    case kQuadraticTetra: return 4;
    case kQuadraticHexahedron: case kTriquadraticHexahedron: return 8;
    case kQuadraticWedge: case kBiquadraticQuadraticWedge: return 6;
    default: return 5;
  }
}

// Returns how many cells were checked.
size_t expect_vtk_node_order(const CellMesh& m) {
  size_t checked = 0;
  for (size_t c = 0; c < m.cell_count(); ++c) {
    const auto sets = mean_of(m.types[c]);
    if (sets.empty()) continue;
    const uint32_t* p = &m.connectivity[m.offsets[c]];
    const int corners = corner_count(m.types[c]);
    EXPECT_EQ(m.offsets[c + 1] - m.offsets[c], uint64_t(corners) + sets.size());
    for (size_t k = 0; k < sets.size(); ++k) {
      double mean[3] = {0, 0, 0};
      for (int v : sets[k]) {
        mean[0] += m.x[p[v]] / double(sets[k].size());
        mean[1] += m.y[p[v]] / double(sets[k].size());
        mean[2] += m.z[p[v]] / double(sets[k].size());
      }
      const uint32_t q = p[size_t(corners) + k];
      const double off = std::abs(m.x[q] - mean[0]) + std::abs(m.y[q] - mean[1]) + std::abs(m.z[q] - mean[2]);
      if (off > 1e-9) {
        ADD_FAILURE() << "cell " << c << " (VTK type " << int(m.types[c]) << "): point " << corners + k
                      << " is not the mean of its corners";
        return checked;
      }
    }
    ++checked;
  }
  return checked;
}

constexpr const char* kBoxWithHole = R"(SetFactory("OpenCASCADE");
Box(1) = {0, 0, 0, 1, 1, 1};
Sphere(2) = {0.5, 0.5, 0.5, 0.25};
BooleanDifference{ Volume{1}; Delete; }{ Volume{2}; Delete; }
Mesh.CharacteristicLengthMax = 0.3;
)";

// A transfinite box of 3 x 3 x 3 hexahedra.
constexpr const char* kHexBox = R"(Point(1) = {0, 0, 0}; Point(2) = {1, 0, 0}; Point(3) = {1, 1, 0}; Point(4) = {0, 1, 0};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Transfinite Curve{1, 2, 3, 4} = 4; Transfinite Surface{1}; Recombine Surface{1};
Extrude{0, 0, 1}{ Surface{1}; Layers{3}; Recombine; }
)";

// Prisms: a triangulated square extruded in layers.
constexpr const char* kPrismBox = R"(Point(1) = {0, 0, 0, 0.4}; Point(2) = {1, 0, 0, 0.4}; Point(3) = {1, 1, 0, 0.4}; Point(4) = {0, 1, 0, 0.4};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Extrude{0, 0, 1}{ Surface{1}; Layers{2}; Recombine; }
)";

// Hexahedra below, tetrahedra above: gmsh puts pyramids on the quads between.
constexpr const char* kHexTetPyramid = R"(Point(1) = {0, 0, 0}; Point(2) = {1, 0, 0}; Point(3) = {1, 1, 0}; Point(4) = {0, 1, 0};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Transfinite Curve{1, 2, 3, 4} = 3; Transfinite Surface{1}; Recombine Surface{1};
out[] = Extrude{0, 0, 1}{ Surface{1}; Layers{2}; Recombine; };
Extrude{0, 0, 1}{ Surface{out[0]}; }
)";

struct GmshCase {
  const char* name;
  const char* geo;
  const char* args;
  std::vector<int> expect_types;  // 3D VTK types that must be there
};

TEST(GmshReader, FilesGmshWritesMatchMeshio) {
  REQUIRE_GMSH_AND_MESHIO();
  const std::vector<GmshCase> cases = {
      {"hole", kBoxWithHole, "", {kTetra}},
      {"hole2", kBoxWithHole, "-order 2", {kQuadraticTetra}},
      {"hex", kHexBox, "", {kHexahedron}},
      {"hex27", kHexBox, "-order 2", {kTriquadraticHexahedron}},
      {"hex20", kHexBox, "-order 2 -string 'Mesh.SecondOrderIncomplete=1;'", {kQuadraticHexahedron}},
      {"hex64", kHexBox, "-order 3", {kLagrangeHexahedron}},
      {"prism", kPrismBox, "", {kWedge}},
      {"prism18", kPrismBox, "-order 2", {kBiquadraticQuadraticWedge}},
      {"prism15", kPrismBox, "-order 2 -string 'Mesh.SecondOrderIncomplete=1;'", {kQuadraticWedge}},
      {"mixed", kHexTetPyramid, "", {kTetra, kHexahedron, kPyramid}},
      {"mixed2", kHexTetPyramid, "-order 2", {kQuadraticTetra, kTriquadraticHexahedron, kLagrangePyramid}},
      {"mixed2i", kHexTetPyramid, "-order 2 -string 'Mesh.SecondOrderIncomplete=1;'",
       {kQuadraticTetra, kQuadraticHexahedron, kQuadraticPyramid}},
      {"tet20", kBoxWithHole, "-order 3", {kLagrangeTetrahedron}},
  };
  size_t meshio_compared = 0;
  for (size_t k = 0; k < cases.size(); ++k)
    for (const char* format : {"msh22", "msh41"})
      for (const char* binary : {"", "-bin"}) {
        const GmshCase& c = cases[k];
        // The first three cases in all four encodings, the others in two.
        if (k >= 3 && (format[3] == '2') != (*binary != 0)) continue;
        const std::string label = std::string(c.name) + "_" + format + (*binary ? "_bin" : "");
        SCOPED_TRACE(label);
        const fs::path path = scratch() / (label + ".msh");
        ASSERT_TRUE(run_gmsh(c.geo, std::string(c.args) + " -format " + format + " " + binary, path));
        const CellMesh m = read_cells(path.string());
        EXPECT_EQ(m.format, std::string("Gmsh MSH ") + (format[3] == '2' ? "2.2" : "4.1") + (*binary ? " binary" : " ASCII"));
        std::map<int, size_t> by_type;
        for (uint8_t t : m.types) ++by_type[t];
        for (int t : c.expect_types) EXPECT_GT(by_type[t], 0u) << "VTK type " << t;
        // Straight-sided boxes: the quadratic points sit at their edge and face means.
        if (c.geo != kBoxWithHole) {
          const size_t checked = expect_vtk_node_order(m);
          if (std::string(c.args).find("order 2") != std::string::npos) EXPECT_GT(checked, 0u);
        }
        // meshio 5 cannot build meshes of some types (wedge15, pyramid13):
        // those files are checked by geometry only.
        if (auto r = meshio_read(path)) {
          expect_same_as_meshio(m, *r);
          ++meshio_compared;
        }
        const TetMesh t = TetMesh::from_cells(m);
        EXPECT_GT(t.tet_count(), 0u);
        EXPECT_EQ(t.origin.dropped_tets, 0u);
      }
  EXPECT_GE(meshio_compared, 20u);
}

// meshio writes point and cell data ($NodeData, $ElementData) in the four
// encodings; the arrays must be what meshio reads back.
TEST(GmshReader, DataMeshioWritesMatchesMeshio) {
  REQUIRE_GMSH_AND_MESHIO();
  // meshio writes MSH 4.1 of one cell type only, and cannot read back the
  // cell data of 2.2 files of several: a tet mesh (the hand-written files
  // below have element data on several types).
  const fs::path tets = scratch() / "data_tets.msh";
  ASSERT_TRUE(run_gmsh(kBoxWithHole, "-format msh41", tets));
  const std::string script = R"PY(
import sys, meshio, numpy as np
def write(source, formats, d):
    m = meshio.read(source)
    cells = [(c.type, c.data) for c in m.cells if c.type in ("tetra", "hexahedron", "pyramid")]
    if len(set(t for t, _ in cells)) == 1:
        cells = [(cells[0][0], np.vstack([c for _, c in cells]))]
    p = m.points
    pd = {"T": p[:, 0] + 2 * p[:, 1] - p[:, 2] / 3, "V": np.column_stack([p[:, 2], -p[:, 0], p[:, 1] * 0.5])}
    cd = {"P": [np.arange(len(c), dtype=float) * 0.25 + i for i, (t, c) in enumerate(cells)],
          "gmsh:physical": [np.ones(len(c), dtype=int) for t, c in cells],
          "gmsh:geometrical": [np.ones(len(c), dtype=int) for t, c in cells]}
    out = meshio.Mesh(p, cells, point_data=pd, cell_data=cd)
    for fmt in formats:
        for b in (False, True):
            meshio.write("%s/meshio_%s_%d.msh" % (d, fmt, int(b)), out, file_format=fmt, binary=b)
write(sys.argv[1], ["gmsh22", "gmsh"], sys.argv[2])
)PY";
  test::write_file(scratch() / "write_data.py", script);
  ASSERT_EQ(std::system((meshio_python() + " '" + (scratch() / "write_data.py").string() + "' '" + tets.string() +
                         "' '" + scratch().string() + "' >/dev/null 2>&1").c_str()),
            0);
  for (const char* name : {"meshio_gmsh22_0", "meshio_gmsh22_1", "meshio_gmsh_0", "meshio_gmsh_1"}) {
    SCOPED_TRACE(name);
    const fs::path path = scratch() / (std::string(name) + ".msh");
    const CellMesh m = read_cells(path.string());
    ASSERT_EQ(m.point_data.size(), 2u);
    ASSERT_EQ(m.cell_data.size(), 1u);
    EXPECT_EQ(m.cell_data[0].name, "P");
    auto r = meshio_read(path);
    ASSERT_TRUE(r);
    expect_same_as_meshio(m, *r);
    // The vector renders by magnitude, a component by name.
    const TetMesh t = load_mesh(path.string(), LoadOptions{"V:y"});
    EXPECT_EQ(t.scalar_name, "V");
    for (size_t i = 0; i < m.point_count(); ++i) ASSERT_EQ(t.scalar[i], -m.x[i]);
  }
}

// --- hand-written files: sparse tags, time steps --------------------------------------

// Two tets over five nodes with tags 10, 7, 300, 42, 5; values by tag.
const char* kSparse22 = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
3 1 "volume"
$EndPhysicalNames
$Nodes
5
10 0 0 0
7 1 0 0
300 0 1 0
42 0 0 1
5 1 1 1
$EndNodes
$Elements
3
100 2 2 1 1 10 7 300
3 4 2 1 1 10 7 300 42
9 4 2 1 1 7 300 42 5
$EndElements
$NodeData
1
"T"
1
0.5
3
0
1
5
5 50
7 70
10 100
42 420
300 3000
$EndNodeData
$NodeData
1
"T"
1
1.5
3
1
1
5
5 51
7 71
10 101
42 421
300 3001
$EndNodeData
$NodeData
1
"still"
1
0
3
0
1
5
5 1
7 2
10 3
42 4
300 5
$EndNodeData
$ElementData
1
"E"
1
1.5
3
1
1
2
9 -9
3 -3
$EndElementData
$Periodic
0
$EndPeriodic
)";

TEST(GmshReader, SparseTagsAndTimeSteps) {
  const fs::path path = scratch() / "sparse.msh";
  test::write_file(path, kSparse22);
  for (int step : {-1, 0, 1}) {
    SCOPED_TRACE(step);
    LoadOptions o;
    o.time_step = step;
    const CellMesh m = read_cells(path.string(), o);
    ASSERT_EQ(m.point_count(), 5u);
    ASSERT_EQ(m.cell_count(), 3u);
    EXPECT_EQ(m.types, (std::vector<uint8_t>{kTriangle, kTetra, kTetra}));
    EXPECT_EQ(m.connectivity, (std::vector<uint32_t>{0, 1, 2, 0, 1, 2, 3, 1, 2, 3, 4}));
    EXPECT_EQ(m.times, (std::vector<double>{0.5, 1.5}));
    EXPECT_EQ(m.time_step, step == 0 ? 0 : 1);
    ASSERT_EQ(m.point_data.size(), 2u);
    EXPECT_EQ(m.point_data[0].name, "T");
    const double add = step == 0 ? 0 : 1;
    EXPECT_EQ(m.point_data[0].values, (std::vector<double>{100 + add, 70 + add, 3000 + add, 420 + add, 50 + add}));
    // An array of one step is the same at every step.
    EXPECT_EQ(m.point_data[1].values, (std::vector<double>{3, 2, 5, 4, 1}));
    // Step 0 has no element data of its own: the first step's is used.
    ASSERT_EQ(m.cell_data.size(), 1u);
    EXPECT_EQ(m.cell_data[0].values, (std::vector<double>{0, -3, -9}));
  }
  LoadOptions o;
  o.time_step = 2;
  EXPECT_THROW(read_cells(path.string(), o), Error);
  const TetMesh t = load_mesh(path.string(), LoadOptions{"E"});
  EXPECT_EQ(t.tet_count(), 2u);
  EXPECT_EQ(t.origin.skipped_cells, 1u);
}

// The same tets as 4.1 ASCII: entities, two node blocks (the second with
// parametric coordinates), a block of points.
const char* kSparse41 = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
1 0 0 1
1 0 0 0 0
1 0 0 0 1 1 1 1 2 0
$EndEntities
$Nodes
2 5 5 300
0 1 0 2
10
5
0 0 0
1 1 1
3 1 1 3
7
300
42
1 0 0 0.1 0.2 0.3
0 1 0 0.1 0.2 0.3
0 0 1 0.1 0.2 0.3
$EndNodes
$Elements
2 3 3 100
3 1 4 2
3 10 7 300 42
9 7 300 42 5
0 1 15 1
100 10
$EndElements
)";

TEST(GmshReader, Version41Blocks) {
  const fs::path path = scratch() / "v41.msh";
  test::write_file(path, kSparse41);
  const CellMesh m = read_cells(path.string());
  ASSERT_EQ(m.point_count(), 5u);
  EXPECT_EQ(m.x, (std::vector<double>{0, 1, 1, 0, 0}));
  EXPECT_EQ(m.z, (std::vector<double>{0, 1, 0, 0, 1}));
  EXPECT_EQ(m.types, (std::vector<uint8_t>{kTetra, kTetra, kVertex}));
  // Tags 10, 5, 7, 300, 42 are points 0..4.
  EXPECT_EQ(m.connectivity, (std::vector<uint32_t>{0, 2, 3, 4, 2, 3, 4, 1, 0}));
  EXPECT_EQ(m.format, "Gmsh MSH 4.1 ASCII");
  const std::string good = kSparse41;
  for (size_t n = 0; n + 1 < good.size(); ++n) {
    test::write_file(scratch() / "cut41.msh", good.substr(0, n));
    EXPECT_THROW(read_cells((scratch() / "cut41.msh").string()), Error) << n;
  }
}

// --- bad input ----------------------------------------------------------------------------

void expect_error(const std::string& text, const std::string& fragment, const char* name = "bad.msh") {
  const fs::path path = scratch() / name;
  test::write_file(path, text);
  try {
    read_cells(path.string());
    ADD_FAILURE() << "no error; expected one with \"" << fragment << "\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(GmshReader, BadInput) {
  const std::string good = kSparse22;
  expect_error(with(good, "$Nodes\n5\n", "$Nodes\n1000000000000\n"), "the node count is 1000000000000");
  expect_error(with(good, "$Nodes\n5\n", "$Nodes\n6\n"), "expected a node tag");
  expect_error(with(good, "$Elements\n3\n", "$Elements\n4\n"), "expected an element tag");
  expect_error(with(good, "9 4 2 1 1 7 300 42 5", "9 4 2 1 1 7 300 42 6"), "node tag 6, which is not in $Nodes");
  expect_error(with(good, "42 0 0 1", "10 0 0 1"), "node tag 10 occurs twice");
  expect_error(with(good, "2.2 0 8", "3.0 0 8"), "version 3.0 is not supported");
  expect_error(with(good, "$EndNodes", "$EndNode"), "expected \"$EndNodes\"");
  expect_error(with(good, "0\n1\n5\n5 50", "0\n1\n6\n5 50"), "6 values but there are 5 nodes");
  expect_error(with(good, "1\n1\n5\n5 51\n7 71\n", "1\n1\n4\n7 71\n"), "gives values for 4 of the 5 nodes");
  expect_error(with(good, "42 420", "43 420"), "node tag 43, which is not in the mesh");
  expect_error(with(good, "0\n1\n5\n5 50", "0\n99\n5\n5 50"), "99 components");
  expect_error(with(good, "$Periodic\n0\n$EndPeriodic\n", "$Periodic\n0\n"), "before \"$EndPeriodic\"");
  expect_error("$Nodes\n0\n$EndNodes\n", "does not start with $MeshFormat");
  // Unknown element types: skipped with a warning in ASCII files.
  const fs::path path = scratch() / "unknown_type.msh";
  test::write_file(path, with(good, "100 2 2 1 1 10 7 300", "100 77 2 1 1 10 7 300 1 2 3"));
  const CellMesh m = read_cells(path.string());
  EXPECT_EQ(m.cell_count(), 2u);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("Gmsh type 77"), std::string::npos) << m.warnings[0];
  // Every truncation of a file is an error (never a crash or a wrong mesh).
  for (size_t n = 0; n + 1 < good.size(); ++n) {
    test::write_file(scratch() / "cut.msh", good.substr(0, n));
    const bool after_data = good.compare(n + (good[n] == '\n'), 9, "$NodeData") == 0 ||
                            good.compare(n + (good[n] == '\n'), 12, "$ElementData") == 0 ||
                            good.compare(n + (good[n] == '\n'), 9, "$Periodic") == 0;
    if (after_data) continue;  // a whole file that stops after a section is valid
    EXPECT_THROW(read_cells((scratch() / "cut.msh").string()), Error) << n;
  }
}

// Little-endian binary MSH 2.2 built here: the byte-order check, blocks,
// and an unknown type, which is an error (its size is unknown).
std::string binary22(int element_type, bool swapped) {
  auto i32 = [&](int32_t v) {
    std::string s(4, '\0');
    for (int b = 0; b < 4; ++b) s[size_t(swapped ? 3 - b : b)] = char((uint32_t(v) >> (8 * b)) & 0xFF);
    return s;
  };
  auto f64 = [&](double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, 8);
    std::string s(8, '\0');
    for (int b = 0; b < 8; ++b) s[size_t(swapped ? 7 - b : b)] = char((bits >> (8 * b)) & 0xFF);
    return s;
  };
  std::string s = "$MeshFormat\n2.2 1 8\n" + i32(1) + "\n$EndMeshFormat\n$Nodes\n4\n";
  const double p[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 4; ++i) s += i32(20 - i) + f64(p[i][0]) + f64(p[i][1]) + f64(p[i][2]);
  s += "\n$EndNodes\n$Elements\n1\n" + i32(element_type) + i32(1) + i32(2) + i32(1) + i32(0) + i32(0) + i32(20) +
       i32(19) + i32(18) + i32(17) + "\n$EndElements\n";
  return s;
}

TEST(GmshReader, BinaryByteOrderAndUnknownType) {
  for (bool swapped : {false, true}) {
    const fs::path path = scratch() / "b22.msh";
    test::write_file(path, binary22(4, swapped));
    const CellMesh m = read_cells(path.string());
    EXPECT_EQ(m.connectivity, (std::vector<uint32_t>{0, 1, 2, 3}));
    EXPECT_EQ(m.y, (std::vector<double>{0, 0, 1, 0}));
    expect_error(binary22(77, swapped), "unknown element type 77");
    const std::string good = binary22(4, swapped);
    for (size_t n = 0; n + 1 < good.size(); ++n) {
      test::write_file(scratch() / "bcut.msh", good.substr(0, n));
      EXPECT_THROW(read_cells((scratch() / "bcut.msh").string()), Error) << n;
    }
  }
}

// The warning about elements of unknown types was lost wherever an error
// followed: a file of such elements only was "no 3D cells (the file has no
// cells)", and the command line printed the reader's warnings only once
// the mesh was prepared. The error now carries them, with their count, and
// the command line prints them before preparing.
TEST(GmshReader, UnknownTypesAreCountedWhenNothingIsLeftOrPreparingFails) {
  const std::string nodes = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n";
  const fs::path only_unknown = scratch() / "only_unknown.msh";
  test::write_file(only_unknown, nodes + "$Elements\n3\n1 77 0 1 2 3\n2 77 0 2 3 4\n3 78 0 1 2\n$EndElements\n");
  std::string message;
  try {
    (void)load_mesh(only_unknown.string());
  } catch (const Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("no 3D cells"), std::string::npos) << message;
  EXPECT_NE(message.find("skipped 2 elements of Gmsh type 77"), std::string::npos) << message;
  EXPECT_NE(message.find("skipped 1 elements of Gmsh type 78"), std::string::npos) << message;

  // A flat tet (preparing refuses the mesh) beside an element of type 77.
  const fs::path flat = scratch() / "unknown_and_flat.msh";
  test::write_file(flat, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 1 1 0\n"
                         "$EndNodes\n$Elements\n2\n1 4 0 1 2 3 4\n2 77 0 1 2 3\n$EndElements\n");
  const test::CommandResult r = test::run_cli("info '" + flat.string() + "'");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("tetcast: warning: " + flat.string() + ": skipped 1 elements of Gmsh type 77"),
            std::string::npos)
      << r.output;
}

TEST(GmshReader, RecognisedByContent) {
  const fs::path path = scratch() / "no_extension.dat";
  test::write_file(path, kSparse22);
  EXPECT_STREQ(io::choose_reader(path.string(), {}).format, "Gmsh MSH");
  EXPECT_EQ(read_cells(path.string()).point_count(), 5u);
}

}  // namespace
}  // namespace tetcast
