// Bad input through the real command line: `tetcast info FILE` must fail
// with status 1 and a message that names the file and the problem, and
// never crash. Each test makes its own bad file.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace {

namespace fs = std::filesystem;
using tetcast::test::CommandResult;
using tetcast::test::run_cli;

fs::path scratch() { return tetcast::test::temp_dir("bad_input"); }

fs::path write_file(const std::string& name, const std::string& bytes) {
  const fs::path path = scratch() / name;
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::string quote(const fs::path& path) { return "'" + path.string() + "'"; }

CommandResult info(const fs::path& path, const std::string& extra = "") {
  return run_cli("info " + quote(path) + (extra.empty() ? "" : " " + extra));
}

// The command failed normally (status 1, not a crash) and its message has
// the file name and every phrase.
void expect_failure(const CommandResult& r, const fs::path& file, const std::vector<std::string>& phrases) {
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("tetcast: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(file.filename().string()), std::string::npos) << r.output;
  for (const std::string& phrase : phrases) EXPECT_NE(r.output.find(phrase), std::string::npos) << phrase << "\n" << r.output;
}

// --- VTK -------------------------------------------------------------------------------

// An ASCII VTK file with the given points (one "x y z" per entry), tets
// (as "4 a b c d" lines) and cell types; the scalar is 1 everywhere.
std::string ascii_vtk(const std::vector<std::string>& points, const std::vector<std::string>& cells,
                      const std::string& type = "10", size_t declared_points = 0) {
  std::string s = "# vtk DataFile Version 3.0\nbad input test\nASCII\nDATASET UNSTRUCTURED_GRID\n";
  s += "POINTS " + std::to_string(declared_points ? declared_points : points.size()) + " float\n";
  for (const std::string& p : points) s += p + "\n";
  size_t size = 0;
  for (const std::string& c : cells) size += 1 + std::count(c.begin(), c.end(), ' ');
  s += "CELLS " + std::to_string(cells.size()) + " " + std::to_string(size) + "\n";
  for (const std::string& c : cells) s += c + "\n";
  s += "CELL_TYPES " + std::to_string(cells.size()) + "\n";
  for (size_t i = 0; i < cells.size(); ++i) s += type + "\n";
  s += "POINT_DATA " + std::to_string(points.size()) + "\nSCALARS s float 1\nLOOKUP_TABLE default\n";
  for (size_t i = 0; i < points.size(); ++i) s += "1\n";
  return s;
}

const std::vector<std::string> kPoints = {"0 0 0", "1 0 0", "0 1 0", "0 0 1", "1 1 1"};
const std::vector<std::string> kCells = {"4 0 1 2 3", "4 1 2 3 4"};

TEST(BadInput, ValidFilePasses) {  // the baseline the other tests break
  const fs::path path = write_file("good.vtk", ascii_vtk(kPoints, kCells));
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"tets\": 2"), std::string::npos) << r.output;
}

TEST(BadInput, TruncatedAsciiVtk) {
  const std::string whole = ascii_vtk(kPoints, kCells);
  const fs::path path = write_file("truncated_ascii.vtk", whole.substr(0, whole.find("0 1 0")));
  expect_failure(info(path), path, {"POINTS", "expected 5 points", "truncated"});
}

std::string be32(uint32_t v) {
  const char b[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  return std::string(b, 4);
}

std::string be_float(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  return be32(bits);
}

TEST(BadInput, TruncatedBinaryVtk) {
  std::string s = "# vtk DataFile Version 3.0\nbinary\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 float\n";
  for (int i = 0; i < 15; ++i) s += be_float(float(i % 3 == 0));
  s += "\nCELLS 2 10\n" + be32(4) + be32(0) + be32(1);  // ends inside the cell list
  const fs::path path = write_file("truncated_binary.vtk", s);
  expect_failure(info(path), path, {"byte", "CELLS", "expected", "truncated"});
}

TEST(BadInput, WrongPointsCount) {
  const fs::path path = write_file("wrong_count.vtk", ascii_vtk(kPoints, kCells, "10", 7));
  expect_failure(info(path), path, {"line", "POINTS: expected 7 points", "CELLS"});
}

TEST(BadInput, CellIndexOutOfRange) {
  const fs::path path = write_file("out_of_range.vtk", ascii_vtk(kPoints, {"4 0 1 2 3", "4 1 2 3 55"}));
  expect_failure(info(path), path, {"line 13", "cell 1", "point index 55", "out of range"});
}

TEST(BadInput, NaNCoordinate) {
  const fs::path path = write_file("nan.vtk", ascii_vtk({"0 0 0", "1 0 0", "0 nan 0", "0 0 1", "1 1 1"}, kCells));
  expect_failure(info(path), path, {"point 2", "NaN"});
}

TEST(BadInput, InfCoordinate) {
  const fs::path path = write_file("inf.vtk", ascii_vtk({"0 0 0", "1 0 0", "0 1 0", "0 0 -inf", "1 1 1"}, kCells));
  expect_failure(info(path), path, {"point 3", "Inf"});
}

TEST(BadInput, HexahedronIsSplit) {  // once refused: only tets were read
  const std::vector<std::string> cube = {"0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 1", "1 0 1", "1 1 1", "0 1 1"};
  const fs::path path = write_file("hexahedron.vtk", ascii_vtk(cube, {"8 0 1 2 3 4 5 6 7"}, "12"));
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"tets\": 6"), std::string::npos) << r.output;
}

TEST(BadInput, UnknownCellType) {
  const fs::path path = write_file("unknown_type.vtk", ascii_vtk(kPoints, kCells, "99"));
  expect_failure(info(path), path, {"line 15", "cell 0", "cell type 99", "unknown"});
}

TEST(BadInput, WrongPointCountForCellType) {
  const fs::path path = write_file("short_tet.vtk", ascii_vtk(kPoints, {"4 0 1 2 3", "3 1 2 3"}));
  expect_failure(info(path), path, {"cell 1 is a tetra with 3 points instead of 4"});
}

TEST(BadInput, MissingFile) {
  const fs::path path = scratch() / "does_not_exist.vtk";
  expect_failure(info(path), path, {"cannot open", "No such file"});
}

TEST(BadInput, DirectoryGivenAsFile) {
  const fs::path path = scratch() / "a_directory.vtk";
  fs::create_directories(path);
  expect_failure(info(path), path, {"cannot open", "directory"});
}

TEST(BadInput, NotAVtkFile) {
  const fs::path path = write_file("garbage.vtk", "hello\nworld\n");
  expect_failure(info(path), path, {"not a legacy VTK file"});
}

TEST(BadInput, UnknownScalarName) {
  const fs::path path = write_file("scalar.vtk", ascii_vtk(kPoints, kCells));
  expect_failure(info(path, "--scalar pressure"), path, {"pressure", "the arrays are: s (point)"});
}

// --- PLOT3D ----------------------------------------------------------------------------

// A plain big-endian 3x3x3 grid and its q file.
constexpr int kDim = 3, kN = kDim * kDim * kDim;

std::string plot3d_grid() {
  std::string s = be32(kDim) + be32(kDim) + be32(kDim);
  for (int a = 0; a < 3; ++a)
    for (int p = 0; p < kN; ++p) {
      const int c[3] = {p % kDim, (p / kDim) % kDim, p / (kDim * kDim)};
      s += be_float(float(c[a]));
    }
  return s;
}

std::string plot3d_q(int nk = kDim) {
  std::string s = be32(kDim) + be32(kDim) + be32(uint32_t(nk));
  for (int h = 0; h < 4; ++h) s += be_float(0);
  for (int v = 0; v < 5; ++v)
    for (int p = 0; p < kDim * kDim * nk; ++p) s += be_float(1.0f + v + p);
  return s;
}

TEST(BadInput, Plot3dBaselinePasses) {
  const fs::path xyz = write_file("good.xyz", plot3d_grid()), q = write_file("good.q", plot3d_q());
  const CommandResult r = info(xyz, "--q " + quote(q));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("\"tets\": 40"), std::string::npos) << r.output;
}

TEST(BadInput, TruncatedPlot3dXyz) {
  const std::string grid = plot3d_grid();
  const fs::path xyz = write_file("truncated.xyz", grid.substr(0, grid.size() - 10));
  const fs::path q = write_file("for_truncated.q", plot3d_q());
  expect_failure(info(xyz, "--q " + quote(q)), xyz, {"expected 336 bytes", "3 x 3 x 3", "truncated"});
}

TEST(BadInput, TruncatedPlot3dQ) {
  const std::string solution = plot3d_q();
  const fs::path xyz = write_file("for_truncated_q.xyz", plot3d_grid());
  const fs::path q = write_file("truncated.q", solution.substr(0, solution.size() - 1));
  expect_failure(info(xyz, "--q " + quote(q)), q, {"expected", "truncated"});
}

TEST(BadInput, Plot3dQDimsMismatch) {
  const fs::path xyz = write_file("mismatch.xyz", plot3d_grid());
  const fs::path q = write_file("mismatch.q", plot3d_q(4));
  expect_failure(info(xyz, "--q " + quote(q)), q, {"3 x 3 x 4", "do not match", "3 x 3 x 3"});
}

TEST(BadInput, Plot3dUnknownQuantity) {
  const fs::path xyz = write_file("quantity.xyz", plot3d_grid()), q = write_file("quantity.q", plot3d_q());
  expect_failure(info(xyz, "--q " + quote(q) + " --scalar vorticity"), q,
                 {"unknown PLOT3D quantity", "vorticity", "density"});
}

// --- found later, by prepare() ------------------------------------------------------------

TEST(BadInput, NonManifoldFace) {
  // The triangle (0,1,2) is shared by three tets: apexes 3 and 5 above, 4 below.
  const fs::path path = write_file(
      "non_manifold.vtk", ascii_vtk({"0 0 0", "1 0 0", "0 1 0", "0.2 0.2 1", "0.2 0.2 -1", "0.3 0.3 2"},
                                    {"4 0 1 2 3", "4 0 2 1 4", "4 0 1 2 5"}));
  // Rendered, with the triangle as boundary on every side, and a warning.
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("non-manifold"), std::string::npos) << r.output;
}

TEST(BadInput, OverlappingTets) {
  // Tets 0 and 1 share the face (0,1,2) and both lie above it (folded):
  // rendered, the face a boundary face of both, with a warning.
  const fs::path path = write_file(
      "overlap.vtk", ascii_vtk({"0 0 0", "1 0 0", "0 1 0", "0.2 0.2 1", "0.3 0.3 2"}, {"4 0 1 2 3", "4 0 1 2 4"}));
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("1 faces lie between two tets on the same side"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"folded_faces\": 1"), std::string::npos) << r.output;
}

TEST(BadInput, NaNScalarsAreLeftOutWithAWarning) {
  // Point 4's value is NaN: tet 1 (points 1-4) is not rendered, tet 0 is.
  std::string text = ascii_vtk(kPoints, {"4 0 1 2 3", "4 1 2 3 4"});
  text.replace(text.rfind("1\n"), 2, "nan\n");
  const fs::path path = write_file("nan_scalar.vtk", text);
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(path.string() + ": the scalar \"s\" is NaN at 1 point (the first: point 4): the 1 tets"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"dropped_no_value_tets\": 1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"render_tets\": 1"), std::string::npos) << r.output;
}

TEST(BadInput, DegenerateTetIsDroppedWithAWarning) {
  // Two good tets and a flat one (all four points in the plane z = 5).
  std::vector<std::string> points = kPoints;
  for (const char* p : {"5 5 5", "6 5 5", "5 6 5", "6 6 5"}) points.push_back(p);
  const fs::path path = write_file("degenerate.vtk", ascii_vtk(points, {"4 0 1 2 3", "4 1 2 3 4", "4 5 6 7 8"}));
  const CommandResult r = info(path);
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("degenerate"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"dropped_degenerate_tets\": 1"), std::string::npos) << r.output;
}

// --- Outputs -----------------------------------------------------------------------------
// Every file the command line writes is a regular file written whole or not
// at all: the image, --stats-json, convert's VTK file.

// Runs `tetcast ARGS` with the file size limit RLIMIT_FSIZE at `bytes`, as a
// full disk would stop its writes (the captured output goes to a file
// outside the limit's reach: it is opened before the limit is set).
CommandResult run_cli_with_file_limit(const std::string& args, rlim_t bytes) {
  const fs::path log = scratch() / "limited.log";
  const std::string command = std::string("'") + TETCAST_CLI_PATH + "' " + args;
  const pid_t child = fork();
  if (child == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    const rlimit limit{bytes, bytes};
    setrlimit(RLIMIT_FSIZE, &limit);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int raw = 0;
  waitpid(child, &raw, 0);
  CommandResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  std::ifstream in(log);
  r.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

// A fresh folder for one test's outputs.
fs::path output_dir(const std::string& name) {
  const fs::path dir = scratch() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A full disk (here the file size limit): the command fails with the
// reason, no "wrote", and the folder holds what it held before, nothing
// half-written or temporary. The PNG once came out as an empty file with
// status 0, and the limit's signal killed the process leaving a temporary.
TEST(Outputs, FullDiskLeavesNothing) {
  const fs::path dir = output_dir("full_disk");
  tetcast::test::write_file(dir / "kept.png", "the previous image\n");
  for (const std::string& out : {"kept.png", "new.png", "new.exr"}) {
    const CommandResult r = run_cli_with_file_limit("render --demo --size 128 -o " + quote(dir / out), 2048);
    EXPECT_EQ(r.status, 1) << out << "\n" << r.output;
    EXPECT_NE(r.output.find(out + ": cannot write: File too large"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("wrote"), std::string::npos) << r.output;
    EXPECT_EQ(names_in(dir), std::vector<std::string>{"kept.png"}) << out;
  }
  EXPECT_EQ(file_text(dir / "kept.png"), "the previous image\n");
  const CommandResult c = run_cli_with_file_limit("convert --demo -o " + quote(dir / "mesh.vtk"), 2048);
  EXPECT_EQ(c.status, 1) << c.output;
  EXPECT_NE(c.output.find("mesh.vtk: cannot write: File too large"), std::string::npos) << c.output;
  EXPECT_EQ(names_in(dir), std::vector<std::string>{"kept.png"});
}

// The image fits under the limit, the statistics do not: neither is left
// (the image was once written and kept, with status 1).
TEST(Outputs, FailedStatsJsonLeavesNoImage) {
  const fs::path dir = output_dir("stats_fail");
  const std::string args = "render --demo --size 16 -o " + quote(dir / "small.png") + " --stats-json " +
                           quote(dir / "stats.json");
  const CommandResult ok = run_cli(args);  // the baseline: both fit without the limit
  ASSERT_EQ(ok.status, 0) << ok.output;
  const uintmax_t png = fs::file_size(dir / "small.png"), json = fs::file_size(dir / "stats.json");
  ASSERT_LT(png + 64, json);
  fs::remove(dir / "small.png");
  fs::remove(dir / "stats.json");
  const CommandResult r = run_cli_with_file_limit(args, rlim_t(png + 32));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("stats.json: cannot write: File too large"), std::string::npos) << r.output;
  EXPECT_TRUE(names_in(dir).empty()) << r.output;
}

bool is_a_fifo(const fs::path& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
}

// A FIFO, or a link to a device, is refused and left as it is (a FIFO was
// replaced by a regular file; as root, `convert -o /dev/null` replaced
// /dev/null). A link to a regular file is followed: the file it names gets
// the output, the link stays.
TEST(Outputs, OnlyRegularFilesAreWritten) {
  const fs::path dir = output_dir("special");
  ASSERT_EQ(::mkfifo((dir / "fifo.png").c_str(), 0644), 0);
  ASSERT_EQ(::mkfifo((dir / "fifo.vtk").c_str(), 0644), 0);
  ASSERT_EQ(::mkfifo((dir / "fifo.json").c_str(), 0644), 0);
  fs::create_symlink("/dev/null", dir / "null.png");
  fs::create_symlink("/dev/null", dir / "null.vtk");
  fs::create_symlink("/dev/null", dir / "null.json");
  fs::create_directories(dir / "folder.png");
  const std::string ok_png = " -o " + quote(dir / "ok.png");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"render --demo --size 8 -o " + quote(dir / "fifo.png"), "fifo.png: cannot write: it is a FIFO"},
      {"convert --demo -o " + quote(dir / "fifo.vtk"), "fifo.vtk: cannot write: it is a FIFO"},
      {"render --demo --size 8" + ok_png + " --stats-json " + quote(dir / "fifo.json"),
       "fifo.json: cannot write: it is a FIFO"},
      {"render --demo --size 8 -o " + quote(dir / "null.png"), "the link leads to /dev/null, a character device"},
      {"convert --demo -o " + quote(dir / "null.vtk"), "the link leads to /dev/null, a character device"},
      {"render --demo --size 8" + ok_png + " --stats-json " + quote(dir / "null.json"),
       "the link leads to /dev/null, a character device"},
      {"render --demo --size 8 -o " + quote(dir / "folder.png"), "folder.png: cannot write: it is a directory"},
  };
  for (const auto& [args, phrase] : cases) {
    const CommandResult r = run_cli(args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(phrase), std::string::npos) << args << "\n" << r.output;
  }
  for (const char* name : {"fifo.png", "fifo.vtk", "fifo.json"}) EXPECT_TRUE(is_a_fifo(dir / name)) << name;
  for (const char* name : {"null.png", "null.vtk", "null.json"}) {
    EXPECT_TRUE(fs::is_symlink(dir / name)) << name;
    EXPECT_EQ(fs::read_symlink(dir / name), "/dev/null") << name;
  }
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_FALSE(fs::exists(dir / "ok.png")) << "refused before anything was written";

  fs::create_directories(dir / "real");
  fs::create_symlink("real/image.png", dir / "link.png");  // relative, not there yet
  const CommandResult r = run_cli("render --demo --size 8 -o " + quote(dir / "link.png"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::is_symlink(dir / "link.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "real" / "image.png"));
  EXPECT_EQ(file_text(dir / "real" / "image.png").substr(1, 3), "PNG");
  EXPECT_EQ(names_in(dir / "real"), std::vector<std::string>{"image.png"});
}

TEST(Outputs, ConvertChecksTheExtension) {
  const fs::path dir = output_dir("convert_ext");
  for (const char* name : {"mesh.vtu", "mesh.png", "mesh"}) {
    const CommandResult r = run_cli("convert --demo -o " + quote(dir / name));
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find("the output must end in .vtk"), std::string::npos) << r.output;
  }
  EXPECT_TRUE(names_in(dir).empty());
}

// --- Options -----------------------------------------------------------------------------
// Values that once gave another image than asked for, or a false reason.
TEST(Options, CameraAndOpacityValuesAreChecked) {
  const fs::path dir = output_dir("options");
  const std::string base = "render --demo --size 8 -o " + quote(dir / "x.png") + " ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--position 5,5,5 --parallel-scale 0", "--parallel-scale must be a positive number"},
      {"--position 5,5,5 --parallel-scale -1", "--parallel-scale must be a positive number"},
      {"--position 5,5,5 --parallel-scale nan", "--parallel-scale must be a positive number"},
      {"--parallel-scale 0", "need --position"},
      {"--unit-distance 0", "--unit-distance must be a positive number, got 0"},
      {"--unit-distance -2", "--unit-distance must be a positive number, got -2"},
      {"--position 5,5,5 --clipping-range 0.001,1e30", "spans more than 1e12 (far / near)"},
  };
  for (const auto& [args, phrase] : cases) {
    const CommandResult r = run_cli(base + args);
    EXPECT_EQ(r.status, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(phrase), std::string::npos) << args << "\n" << r.output;
  }
  EXPECT_TRUE(names_in(dir).empty());
  // A wide range the depth can hold is accepted.
  const CommandResult r = run_cli(base + "--position 5,5,5 --clipping-range 0.001,1e8");
  EXPECT_EQ(r.status, 0) << r.output;
}

// A ParaView colour map saved with a UTF-8 byte order mark is JSON (it was
// read as a text transfer function and refused).
TEST(Options, JsonTransferFunctionWithByteOrderMark) {
  const fs::path dir = output_dir("bom");
  const std::string map = R"({"ColorSpace": "RGB", "RGBPoints": [0, 0, 0, 1, 1, 1, 0, 0], "Points": [0, 0, 0.5, 0, 1, 1, 0.5, 0]})";
  tetcast::test::write_file(dir / "plain.json", map);
  tetcast::test::write_file(dir / "bom.json", "\xEF\xBB\xBF" + map);
  for (const char* name : {"plain", "bom"}) {
    const CommandResult r = run_cli("render --demo --size 16 --tf " + quote(dir / (std::string(name) + ".json")) +
                                    " -o " + quote(dir / (std::string(name) + ".png")));
    EXPECT_EQ(r.status, 0) << name << "\n" << r.output;
  }
  EXPECT_EQ(file_text(dir / "plain.png"), file_text(dir / "bom.png"));
}

// --- files that are not regular ------------------------------------------------------------

// A command run with a time limit and an address-space limit, so that a
// reader that blocked on a FIFO or read /dev/zero without end fails the test
// instead of hanging it or taking the machine's memory.
CommandResult run_bounded(const std::string& args) {
  return tetcast::test::run_command(tetcast::test::address_space_cap(4000000) + "timeout 60 '" + std::string(TETCAST_CLI_PATH) + "' " + args +
                                    " 2>&1");
}

// A FIFO as the mesh blocked in open() waiting for a writer; /dev/zero
// (here behind a .vtk name, so the legacy reader takes it) was read until
// memory ran out. Both are refused before they are read, saying what they are.
TEST(BadInput, FifoAndDeviceAsTheMeshAreRefused) {
  const fs::path fifo = scratch() / "fifo.vtk";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const CommandResult from_fifo = run_bounded("info " + quote(fifo));
  expect_failure(from_fifo, fifo, {"not a regular file", "FIFO"});
  const fs::path zero = scratch() / "zero.vtk";
  fs::remove(zero);
  fs::create_symlink("/dev/zero", zero);
  expect_failure(run_bounded("info " + quote(zero)), zero, {"not a regular file", "character device"});
  expect_failure(run_bounded("info /dev/zero"), "/dev/zero", {"not a regular file", "character device"});
}

// The same for the transfer function given with --tf (text or JSON: the
// JSON test read /dev/zero to its end, a FIFO blocked it).
TEST(BadInput, FifoAndDeviceAsTheTransferFunctionAreRefused) {
  const fs::path mesh = write_file("tf_mesh.vtk", ascii_vtk(kPoints, kCells));
  const fs::path fifo = scratch() / "tf_fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const fs::path image = scratch() / "tf.png";
  fs::remove(image);
  expect_failure(run_bounded("render " + quote(mesh) + " --tf " + quote(fifo) + " -o " + quote(image)), fifo,
                 {"not a regular file", "FIFO"});
  expect_failure(run_bounded("render " + quote(mesh) + " --tf /dev/zero -o " + quote(image)), "/dev/zero",
                 {"not a regular file", "character device"});
  EXPECT_FALSE(fs::exists(image));
}

}  // namespace
