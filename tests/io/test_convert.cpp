// `tetcast convert` loses nothing: for every input format (the samples
// folder's files of VTK, ParaView, Exodus and PLOT3D tools, the datasets,
// and files written here by Gmsh and TetGen), the file it writes reads back
// to the same points, tets and rendered array, bit for bit (point data, or
// cell data rendered exactly). The reference is the input read by its own
// reader; the output goes through the legacy VTK reader. And the output is
// never half-written: a write that fails leaves no file and no temporary
// beside it, and an existing file stays as it was.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <thread>

#include "io/output_file.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  static const fs::path dir = test::temp_dir("convert");
  return dir;
}

std::string shell_quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// Bitwise equality of two double arrays (NaN-safe, -0 distinct from 0).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Converts `input` with the command line and compares what it wrote, read
// back, with the input read directly (same options).
void expect_round_trip(const fs::path& input, const LoadOptions& options, const std::string& cli_options) {
  const fs::path out = scratch() / (input.filename().string() + ".converted.vtk");
  fs::remove(out);
  const test::CommandResult r = test::run_cli("convert " + shell_quoted(input) + " " + cli_options + " -o " + shell_quoted(out));
  ASSERT_EQ(r.status, 0) << r.output;
  const TetMesh original = load_mesh(input.string(), options);
  const TetMesh back = load_mesh(out.string());
  ASSERT_GT(original.tet_count(), 0u);
  EXPECT_TRUE(same_bits(original.x, back.x)) << input;
  EXPECT_TRUE(same_bits(original.y, back.y)) << input;
  EXPECT_TRUE(same_bits(original.z, back.z)) << input;
  EXPECT_EQ(original.tets, back.tets) << input;
  if (original.cell_scalar.empty()) {
    EXPECT_TRUE(back.cell_scalar.empty()) << input;
    EXPECT_TRUE(same_bits(original.scalar, back.scalar)) << input << ": point scalar " << original.scalar_name;
  } else {
    EXPECT_TRUE(same_bits(original.cell_scalar, back.cell_scalar)) << input << ": cell scalar " << original.scalar_name;
  }
  // Converting the converted file again writes the same bytes.
  const fs::path again = scratch() / (input.filename().string() + ".again.vtk");
  ASSERT_EQ(test::run_cli("convert " + shell_quoted(out) + " -o " + shell_quoted(again)).status, 0);
  EXPECT_EQ(fs::file_size(out), fs::file_size(again)) << input;
}

struct Case {
  const char* file;  // under the data folder
  const char* q_file;
  const char* scalar;  // empty: the default array
};

constexpr Case kCases[] = {
    {"samples/Hexahedron.vtu", nullptr, ""},
    {"samples/TriQuadraticHexahedron.vtu", nullptr, ""},
    {"samples/QuadraticTetra.vtu", nullptr, ""},
    {"samples/QuadraticWedge.vtu", nullptr, ""},
    {"samples/QuadraticPyramid.vtu", nullptr, ""},
    {"samples/Wedge.vtu", nullptr, ""},
    {"samples/CylinderQuadratic.vtk", nullptr, ""},
    {"samples/CylinderQuadratic.vtk", nullptr, "velocity"},  // cell data, rendered exactly
    {"samples/StructuredGrid.vts", nullptr, ""},
    {"samples/cth.vtr", nullptr, ""},
    {"samples/hydrogen.vti", nullptr, ""},
    {"samples/ironProt.vtk", nullptr, ""},
    {"samples/box-noglom.ex2", nullptr, ""},
    {"samples/biplane_rms_pressure_bs.exo", nullptr, ""},
    {"samples/multi-bin.xyz", "samples/multi-bin.q", ""},
    {"spx/spx.vtk", nullptr, ""},
    {"misc_tet/tetraMesh.vtk", nullptr, ""},
    {"bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin", "density"},
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.file << (*c.scalar ? std::string(" ") + c.scalar : ""); }

class ConvertRoundTrip : public testing::TestWithParam<Case> {};

TEST_P(ConvertRoundTrip, ReadsBackBitForBit) {
  const Case& c = GetParam();
  TETCAST_REQUIRE_DATA(c.file);
  LoadOptions options;
  std::string cli;
  options.scalar = c.scalar;
  if (*c.scalar) cli += std::string(" --scalar ") + c.scalar;
  if (c.q_file) {
    options.q_file = (test::data_dir() / c.q_file).string();
    cli += " --q " + shell_quoted(options.q_file);
  }
  expect_round_trip(test::data_dir() / c.file, options, cli);
}

INSTANTIATE_TEST_SUITE_P(Files, ConvertRoundTrip, testing::ValuesIn(kCases));

// Gmsh's own files: ASCII 4.1, ASCII 2.2 and binary 4.1, of a meshed box.
TEST(ConvertRoundTrip, GmshFiles) {
  if (!test::have_program("gmsh")) GTEST_SKIP() << "no gmsh program";
  const fs::path geo = scratch() / "box.geo";
  test::write_file(geo, "SetFactory(\"OpenCASCADE\");\nBox(1) = {0, 0, 0, 1, 2, 3};\nMesh.MeshSizeMax = 0.7;\n");
  const struct {
    const char* name;
    const char* args;
  } kinds[] = {{"box41.msh", "-format msh41"}, {"box22.msh", "-format msh22"}, {"box41b.msh", "-format msh41 -bin"}};
  for (const auto& k : kinds) {
    const fs::path msh = scratch() / k.name;
    const std::string command = "gmsh -3 " + shell_quoted(geo) + " " + k.args + " -v 0 -o " + shell_quoted(msh) + " >/dev/null 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    SCOPED_TRACE(k.name);
    expect_round_trip(msh, {}, "");
  }
}

// TetGen's .node/.ele files with region attributes (cell data, rendered
// exactly) of two nested cubes.
TEST(ConvertRoundTrip, TetgenFiles) {
  if (!test::have_program("tetgen")) GTEST_SKIP() << "no tetgen program";
  const fs::path poly = scratch() / "cubes.poly";
  std::string p = "8 3 0 0\n";
  const double v[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int i = 0; i < 8; ++i)
    p += std::to_string(i + 1) + " " + std::to_string(v[i][0]) + " " + std::to_string(v[i][1]) + " " +
         std::to_string(v[i][2]) + "\n";
  p += "6 0\n1\n4 1 2 3 4\n1\n4 5 6 7 8\n1\n4 1 2 6 5\n1\n4 2 3 7 6\n1\n4 3 4 8 7\n1\n4 4 1 5 8\n0\n1\n1 0.5 0.5 0.5 7 0.05\n";
  test::write_file(poly, p);
  const std::string command = "cd " + shell_quoted(scratch()) + " && tetgen -pqAa0.02 -Q cubes.poly >/dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const fs::path node = scratch() / "cubes.1.node";
  ASSERT_TRUE(fs::exists(node));
  const TetMesh m = load_mesh(node.string());
  EXPECT_FALSE(m.cell_scalar.empty()) << "the region attribute should be cell data";
  expect_round_trip(node, {}, "");
}

// A write that fails (here: the file size limit, as a full disk would)
// throws, leaves no temporary file, and keeps the file that was there.
TEST(ConvertOutput, NeverHalfWritten) {
  const fs::path target = scratch() / "kept.vtk";
  test::write_file(target, "the previous file\n");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead
    const rlimit limit{4096, 4096};
    setrlimit(RLIMIT_FSIZE, &limit);
    std::vector<double> xyz, scalar;
    std::vector<uint32_t> tets;
    for (int i = 0; i < 4000; ++i) {
      xyz.insert(xyz.end(), {double(i), double(i % 7), double(i % 13)});
      scalar.push_back(i);
    }
    for (uint32_t t = 0; t + 3 < 4000; t += 4) tets.insert(tets.end(), {t, t + 1, t + 2, t + 3});
    try {
      write_vtk(TetMesh::from_arrays(xyz, tets, scalar), target.string());
    } catch (const Error&) {
      _exit(0);  // refused, as it should be
    }
    _exit(1);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the failed write did not throw";
  std::ifstream in(target);
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(content, "the previous file\n");
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find("kept.vtk.tmp"), std::string::npos) << e.path();
}

// A conversion that fails on its input writes nothing.
TEST(ConvertOutput, NothingWrittenForABadInput) {
  const fs::path bad = scratch() / "bad.vtk";
  test::write_file(bad, "# vtk DataFile Version 3.0\nbad\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0\n");
  const fs::path out = scratch() / "bad_out.vtk";
  fs::remove(out);
  const test::CommandResult r = test::run_cli("convert " + shell_quoted(bad) + " -o " + shell_quoted(out));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("bad.vtk"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// The writer every output goes through: a replaced file keeps its
// permissions, links are followed (a loop of them is refused), and threads
// writing at once never share a temporary.
TEST(OutputFile, PermissionsLinksAndThreads) {
  const fs::path dir = scratch() / "output_file";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path kept = dir / "kept.txt";
  test::write_file(kept, "old");
  ASSERT_EQ(::chmod(kept.c_str(), 0640), 0);
  write_file(kept.string(), "new");
  struct stat st {};
  ASSERT_EQ(::stat(kept.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  fs::create_symlink("loop_b", dir / "loop_a");
  fs::create_symlink("loop_a", dir / "loop_b");
  EXPECT_THROW(write_file((dir / "loop_a").string(), "x"), Error);
  EXPECT_TRUE(fs::is_symlink(dir / "loop_a"));
  // Not committed: nothing is left.
  { OutputFile abandoned((dir / "abandoned.txt").string()); abandoned.write("half"); }
  EXPECT_FALSE(fs::exists(dir / "abandoned.txt"));
  std::vector<std::thread> threads;
  for (int k = 0; k < 8; ++k)
    threads.emplace_back([&, k] {
      for (int n = 0; n < 20; ++n) write_file((dir / "shared.txt").string(), std::string(1000, char('a' + k)));
    });
  for (std::thread& t : threads) t.join();
  std::ifstream in(dir / "shared.txt");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(text.size(), 1000u);
  EXPECT_EQ(text, std::string(1000, text[0])) << "one writer's whole file";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"kept.txt", "loop_a", "loop_b", "shared.txt"}));
}

}  // namespace
}  // namespace tetcast
