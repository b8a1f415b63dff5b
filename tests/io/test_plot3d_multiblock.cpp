// Multi-block PLOT3D: the sample file against a decoding of its own (numpy,
// by the layout the data README gives), the welded blocks checked for a
// seam, synthetic multi-block files in every layout, recognition by size,
// and bad input.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/reader_registry.hpp"
#include "io/whole_mesh_readers.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  static const fs::path dir = test::temp_dir("plot3d_multi");
  return dir;
}

void write_file(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

std::string sample(const char* name) { return (test::data_dir() / "samples" / name).string(); }

const std::string& numpy_python() {
  static const std::string python = [] {
    for (const char* p : {"/usr/bin/python3", "python3"})
      if (std::system((std::string(p) + " -c 'import numpy' >/dev/null 2>&1").c_str()) == 0) return std::string(p);
    return std::string();
  }();
  return python;
}

using Key = std::array<double, 3>;

// The blocks as numpy decodes them: per block, dims, points, and the five q
// variables. Little-endian int32 record markers around every record.
struct Block {
  std::array<int, 3> dims{};
  std::vector<Key> points;
  std::array<std::vector<double>, 5> q;
};

std::vector<Block> numpy_decode(const std::string& xyz, const std::string& q) {
  const fs::path script = scratch() / "decode.py";
  write_file(script, R"PY(
import sys, numpy as np
def records(path):
    raw = open(path, "rb").read()
    at, out = 0, []
    while at + 4 <= len(raw):
        n = int(np.frombuffer(raw, "<i4", 1, at)[0])
        out.append(raw[at + 4:at + 4 + n])
        assert np.frombuffer(raw, "<i4", 1, at + 4 + n)[0] == n
        at += n + 8
    return out
g, s = records(sys.argv[1]), records(sys.argv[2])
nb = int(np.frombuffer(g[0], "<i4")[0])
dims = np.frombuffer(g[1], "<i4").reshape(nb, 3)
assert (np.frombuffer(s[1], "<i4").reshape(nb, 3) == dims).all()
for b in range(nb):
    n = int(np.prod(dims[b]))
    xyz = np.frombuffer(g[2 + b], "<f8")[:3 * n].reshape(3, n)
    q = np.frombuffer(s[3 + 2 * b], "<f8").reshape(5, n)
    print("block", *dims[b])
    print("xyz", " ".join("%.17g" % v for v in xyz.T.ravel()))
    for v in range(5):
        print("q", " ".join("%.17g" % x for x in q[v]))
)PY");
  std::string text;
  FILE* pipe = popen((numpy_python() + " '" + script.string() + "' '" + xyz + "' '" + q + "' 2>&1").c_str(), "r");
  char buffer[65536];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
  EXPECT_EQ(pclose(pipe), 0) << text;
  std::vector<Block> blocks;
  std::istringstream in(text);
  std::string line;
  int var = 0;
  while (std::getline(in, line)) {
    std::istringstream w(line);
    std::string kind;
    w >> kind;
    if (kind == "block") {
      blocks.emplace_back();
      w >> blocks.back().dims[0] >> blocks.back().dims[1] >> blocks.back().dims[2];
      var = 0;
    } else if (kind == "xyz") {
      Key k;
      while (w >> k[0] >> k[1] >> k[2]) blocks.back().points.push_back(k);
    } else if (kind == "q") {
      double v;
      while (w >> v) blocks.back().q[size_t(var)].push_back(v);
      ++var;
    }
  }
  return blocks;
}

const DataArray* find(const CellMesh& m, const std::string& name) {
  for (const DataArray& a : m.point_data)
    if (a.name == name) return &a;
  return nullptr;
}

// Boundary quads of a structured block, as sorted corner coordinates.
void add_boundary_quads(const Block& b, std::map<std::array<Key, 4>, int>& quads) {
  // Plain variables: lambdas cannot capture structured bindings before clang 16.
  const int ni = b.dims[0], nj = b.dims[1], nk = b.dims[2];
  auto at = [&](int i, int j, int k) { return b.points[size_t(i + ni * (j + nj * k))]; };
  auto add = [&](Key a, Key c, Key d, Key e) {
    std::array<Key, 4> q{a, c, d, e};
    std::sort(q.begin(), q.end());
    ++quads[q];
  };
  for (int k = 0; k + 1 < nk; ++k)
    for (int j = 0; j + 1 < nj; ++j)
      for (int i : {0, ni - 1}) add(at(i, j, k), at(i, j + 1, k), at(i, j, k + 1), at(i, j + 1, k + 1));
  for (int k = 0; k + 1 < nk; ++k)
    for (int i = 0; i + 1 < ni; ++i)
      for (int j : {0, nj - 1}) add(at(i, j, k), at(i + 1, j, k), at(i, j, k + 1), at(i + 1, j, k + 1));
  for (int j = 0; j + 1 < nj; ++j)
    for (int i = 0; i + 1 < ni; ++i)
      for (int k : {0, nk - 1}) add(at(i, j, k), at(i + 1, j, k), at(i, j + 1, k), at(i + 1, j + 1, k));
}

TEST(Plot3dMultiBlock, SampleMatchesNumpyAndHasNoSeam) {
  TETCAST_REQUIRE_DATA("samples/multi-bin.xyz");
  TETCAST_REQUIRE_DATA("samples/multi-bin.q");
  if (numpy_python().empty()) GTEST_SKIP() << "no python3 with numpy";
  const std::string xyz = sample("multi-bin.xyz"), q = sample("multi-bin.q");
  const std::vector<Block> blocks = numpy_decode(xyz, q);
  ASSERT_GE(blocks.size(), 2u);

  LoadOptions options;
  options.q_file = q;
  const CellMesh m = read_cells(xyz, options);
  EXPECT_EQ(m.format, "PLOT3D multi-block (" + std::to_string(blocks.size()) + " blocks)");
  // Every block point is a mesh point with the block's values there; the
  // welded mesh has as many points as there are distinct coordinates.
  std::map<Key, uint32_t> index;
  for (uint32_t i = 0; i < m.point_count(); ++i) index[{m.x[i] + 0.0, m.y[i] + 0.0, m.z[i] + 0.0}] = i;
  EXPECT_EQ(index.size(), m.point_count());
  std::set<Key> distinct;
  size_t hexes = 0;
  const DataArray *density = find(m, "density"), *momentum = find(m, "momentum"), *energy = find(m, "energy"),
                  *my = find(m, "momentum-y");
  ASSERT_TRUE(density && momentum && energy && my);
  EXPECT_EQ(momentum->components, 3);
  EXPECT_EQ(m.active_scalars, "density");
  for (const Block& b : blocks) {
    hexes += size_t(b.dims[0] - 1) * (b.dims[1] - 1) * (b.dims[2] - 1);
    for (size_t p = 0; p < b.points.size(); ++p) {
      const Key k{b.points[p][0] + 0.0, b.points[p][1] + 0.0, b.points[p][2] + 0.0};
      distinct.insert(k);
      auto it = index.find(k);
      ASSERT_NE(it, index.end()) << p;
      // A point shared by blocks carries the first block's values; the
      // sample's blocks agree on their interface anyway.
      EXPECT_EQ(density->values[it->second], b.q[0][p]) << p;
      EXPECT_EQ(momentum->values[3 * it->second + 2], b.q[3][p]) << p;
      EXPECT_EQ(my->values[it->second], b.q[2][p]) << p;
      EXPECT_EQ(energy->values[it->second], b.q[4][p]) << p;
    }
  }
  EXPECT_EQ(m.point_count(), distinct.size());
  EXPECT_LT(distinct.size(), [&] { size_t n = 0; for (const Block& b : blocks) n += b.points.size(); return n; }());
  EXPECT_EQ(m.cell_count(), hexes);

  // No seam: the boundary is the blocks' quads that no other block shares.
  std::map<std::array<Key, 4>, int> quads;
  for (const Block& b : blocks) add_boundary_quads(b, quads);
  size_t outer = 0, unwelded = 0;
  for (const auto& [quad, uses] : quads) {
    outer += uses == 1;
    unwelded += size_t(uses);
  }
  ASSERT_LT(outer, unwelded);
  const auto prepared = prepare(TetMesh::from_cells(m, {"momentum"}));
  const MeshInfo info = mesh_info(*prepared);
  EXPECT_EQ(info.boundary_triangles, 2 * outer);
  EXPECT_EQ(info.components, 1u);
  EXPECT_EQ(info.dropped_degenerate + info.dropped_inverted, 0u);

  // The old entry point and the old quantity names still work.
  const TetMesh t = read_plot3d(xyz, q, "momentum-x");
  EXPECT_EQ(t.point_count(), m.point_count());
  EXPECT_EQ(t.scalar_name, "momentum-x");
  for (size_t i = 0; i < m.point_count(); ++i) ASSERT_EQ(t.scalar[i], momentum->values[3 * i]);
}

TEST(Plot3dMultiBlock, RecognisedBySize) {
  TETCAST_REQUIRE_DATA("samples/multi-bin.xyz");
  const fs::path copy = scratch() / "grid.dat";
  fs::copy_file(sample("multi-bin.xyz"), copy, fs::copy_options::overwrite_existing);
  EXPECT_STREQ(io::choose_reader(copy.string(), {}).format, "PLOT3D");
  // Without a q file: no arrays.
  const CellMesh m = read_cells(copy.string());
  EXPECT_TRUE(m.point_data.empty());
  // One byte more and the size no longer fits any layout.
  std::ifstream in(copy, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  write_file(scratch() / "grid2.dat", bytes + "x");
  EXPECT_THROW(io::choose_reader((scratch() / "grid2.dat").string(), {}), Error);
}

// --- synthetic multi-block files ------------------------------------------------------------

struct Layout {
  bool big_endian = false;
  bool markers = true;
  bool float64 = false;
  bool iblank = false;
};

class Writer {
 public:
  explicit Writer(const Layout& l) : l_(l) {}
  template <class T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (l_.big_endian) std::reverse(b, b + sizeof(T));
    bytes_.append(b, sizeof(T));
  }
  void real(double v) {
    if (l_.float64) put(v);
    else put(float(v));
  }
  void marker(uint64_t n) {
    if (l_.markers) put(int32_t(n));
  }
  std::string bytes_;

 private:
  Layout l_;
};

// Blocks along x: block b covers x in [2b, 2b + 2] on a 3 x 3 x 2 lattice
// of step 1 (so neighbours share a 3 x 2 face of points).
constexpr int kNi = 3, kNj = 3, kNk = 2, kBlockPoints = kNi * kNj * kNk;

Key block_point(int b, int p) {
  const int i = p % kNi, j = (p / kNi) % kNj, k = p / (kNi * kNj);
  return {2.0 * b + i, 0.5 * j, 0.25 * k};
}

double density_at(const Key& k) { return 1 + k[0] + 10 * k[1] + 100 * k[2]; }

void header(Writer& w, int blocks) {
  w.marker(4);
  w.put(int32_t(blocks));
  w.marker(4);
  w.marker(12 * uint64_t(blocks));
  for (int b = 0; b < blocks; ++b) {
    w.put(int32_t(kNi));
    w.put(int32_t(kNj));
    w.put(int32_t(kNk));
  }
  w.marker(12 * uint64_t(blocks));
}

std::string grid_file(const Layout& l, int blocks) {
  Writer w(l);
  header(w, blocks);
  const uint64_t record = kBlockPoints * ((l.float64 ? 24 : 12) + (l.iblank ? 4 : 0));
  for (int b = 0; b < blocks; ++b) {
    w.marker(record);
    for (int a = 0; a < 3; ++a)
      for (int p = 0; p < kBlockPoints; ++p) w.real(block_point(b, p)[size_t(a)]);
    if (l.iblank)
      for (int p = 0; p < kBlockPoints; ++p) w.put(int32_t(1));
    w.marker(record);
  }
  return w.bytes_;
}

std::string q_file(const Layout& l, int blocks) {
  Writer w(l);
  header(w, blocks);
  const uint64_t size = l.float64 ? 8 : 4;
  for (int b = 0; b < blocks; ++b) {
    w.marker(4 * size);
    for (double h : {0.5, 0.0, 1e6, 2.0}) w.real(h);
    w.marker(4 * size);
    w.marker(5 * kBlockPoints * size);
    for (int v = 0; v < 5; ++v)
      for (int p = 0; p < kBlockPoints; ++p) w.real(v == 0 ? density_at(block_point(b, p)) : v + 0.5 * b);
    w.marker(5 * kBlockPoints * size);
  }
  return w.bytes_;
}

TEST(Plot3dMultiBlock, EveryLayout) {
  for (int variant = 0; variant < 16; ++variant) {
    const Layout l{bool(variant & 1), bool(variant & 2), bool(variant & 4), bool(variant & 8)};
    SCOPED_TRACE("variant " + std::to_string(variant));
    for (int blocks : {2, 3}) {
      const fs::path xyz = scratch() / "m.xyz", q = scratch() / "m.q";
      write_file(xyz, grid_file(l, blocks));
      write_file(q, q_file(l, blocks));
      LoadOptions o;
      o.q_file = q.string();
      const CellMesh m = read_cells(xyz.string(), o);
      // Neighbouring blocks share kNj * kNk points.
      ASSERT_EQ(m.point_count(), size_t(blocks * kBlockPoints - (blocks - 1) * kNj * kNk));
      EXPECT_EQ(m.cell_count(), size_t(blocks * (kNi - 1) * (kNj - 1) * (kNk - 1)));
      const DataArray* d = find(m, "density");
      ASSERT_TRUE(d);
      for (size_t i = 0; i < m.point_count(); ++i) ASSERT_EQ(d->values[i], density_at({m.x[i], m.y[i], m.z[i]}));
      const auto prepared = prepare(TetMesh::from_cells(m));
      const MeshInfo info = mesh_info(*prepared);
      // The outer boundary of a (2 blocks) x 2 x 1 box of unit-ish hexes.
      const size_t hi = size_t(blocks * (kNi - 1)), hj = kNj - 1, hk = kNk - 1;
      EXPECT_EQ(info.boundary_triangles, 4 * (hi * hj + hj * hk + hi * hk));
      EXPECT_EQ(info.components, 1u);
      // The q file of another block count is refused.
      write_file(q, q_file(l, blocks + 1));
      EXPECT_THROW(read_cells(xyz.string(), o), Error);
    }
  }
}

TEST(Plot3dMultiBlock, BadInput) {
  const Layout l{};
  const std::string grid = grid_file(l, 2), solution = q_file(l, 2);
  const fs::path xyz = scratch() / "bad.xyz", q = scratch() / "bad.q";
  write_file(q, solution);
  LoadOptions o;
  o.q_file = q.string();
  for (size_t n = 0; n < grid.size(); n += 3) {
    write_file(xyz, grid.substr(0, n));
    EXPECT_THROW(read_cells(xyz.string(), o), Error) << n;
  }
  write_file(xyz, grid);
  for (size_t n = 0; n < solution.size(); n += 3) {
    write_file(q, solution.substr(0, n));
    EXPECT_THROW(read_cells(xyz.string(), o), Error) << n;
  }
  // A block count that claims more blocks than the file could describe.
  std::string huge = grid;
  const int32_t many = 1 << 30;
  std::memcpy(&huge[4], &many, 4);
  write_file(xyz, huge);
  EXPECT_THROW(read_cells(xyz.string()), Error);
  // Unknown quantities are named as such.
  write_file(xyz, grid);
  write_file(q, solution);
  o.scalar = "vorticity";
  try {
    read_cells(xyz.string(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown PLOT3D quantity"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tetcast
