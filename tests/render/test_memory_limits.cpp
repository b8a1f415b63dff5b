// Memory limits: a file whose header declares more than the limit (the
// machine's available memory, or LoadOptions::max_memory / --max-memory) is
// refused before allocating, with the estimate in the message; a frame that
// is estimated above RenderOptions::max_memory is refused the same way; a
// render that cannot get its memory (an address-space limit injected in a
// child process) throws Error, and the prepared mesh renders the same image
// afterwards.
#include <exodusII.h>
#include <lzma.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "memory/memory_limit.hpp"
#include "reference/meshes.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

namespace fs = std::filesystem;

fs::path scratch() {
  static const fs::path dir = test::temp_dir("memory");
  return dir;
}

// The message of the Error `f` throws; fails the test if it throws none.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no Error thrown";
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(MemoryLimits, SizesAreWrittenReadably) {
  EXPECT_EQ(memory::format_bytes(800), "800 bytes");
  EXPECT_EQ(memory::format_bytes(64 * 1024), "64 KiB");
  EXPECT_EQ(memory::format_bytes(uint64_t(3) << 29), "1.5 GiB");
  EXPECT_GT(memory::available_bytes(), 0u);
}

// An image-data header whose extent (1500^3 points) needs far more than
// this machine has: refused from the header alone (its one data value is
// never read), with the estimate and the limit in the message.
TEST(MemoryLimits, AHeaderAskingForMoreThanTheMachineHasIsRefused) {
  const uint64_t points = uint64_t(1500) * 1500 * 1500;
  const uint64_t cells = uint64_t(1499) * 1499 * 1499;
  const uint64_t estimate = memory::grid_estimate(points, cells);
  if (estimate <= memory::available_bytes()) GTEST_SKIP() << "this machine has more than the file asks for";
  const fs::path vti = scratch() / "huge.vti";
  test::write_file(vti, R"(<?xml version="1.0"?>
<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian">
  <ImageData WholeExtent="0 1499 0 1499 0 1499" Origin="0 0 0" Spacing="1 1 1">
    <Piece Extent="0 1499 0 1499 0 1499">
      <PointData Scalars="f"><DataArray type="Float32" Name="f" format="ascii">0</DataArray></PointData>
    </Piece>
  </ImageData>
</VTKFile>
)");
  const std::string message = error_of([&] { (void)load_mesh(vti.string()); });
  EXPECT_TRUE(contains(message, "huge.vti: needs about ")) << message;
  EXPECT_TRUE(contains(message, memory::format_bytes(estimate))) << message;
  EXPECT_TRUE(contains(message, "3375000000 points")) << message;
  EXPECT_TRUE(contains(message, "the memory this machine has available")) << message;
}

// A real file under a limit it does not fit in: refused by every reader
// that reads its counts first (legacy VTK here, through LoadOptions and the
// command line's --max-memory); the same file loads under a limit it fits.
TEST(MemoryLimits, MaxMemoryRefusesAFileThatDoesNotFit) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  const std::string spx = (test::data_dir() / "spx/spx.vtk").string();
  LoadOptions small;
  small.max_memory = 64 * 1024;
  const std::string message = error_of([&] { (void)load_mesh(spx, small); });
  EXPECT_TRUE(contains(message, "spx.vtk: needs about ")) << message;
  EXPECT_TRUE(contains(message, "the limit is 64 KiB (max memory)")) << message;
  LoadOptions enough;
  enough.max_memory = uint64_t(64) << 20;
  EXPECT_EQ(load_mesh(spx, enough).tet_count(), 12936u);

  const test::CommandResult refused = test::run_cli("info '" + spx + "' --max-memory 64K");
  EXPECT_EQ(refused.status, 1);
  EXPECT_TRUE(contains(refused.output, "needs about")) << refused.output;
  EXPECT_TRUE(contains(refused.output, "64 KiB")) << refused.output;
  EXPECT_EQ(test::run_cli("info '" + spx + "' --max-memory 1G").status, 0);
  const test::CommandResult bad = test::run_cli("info '" + spx + "' --max-memory lots");
  EXPECT_EQ(bad.status, 1);
  EXPECT_TRUE(contains(bad.output, "--max-memory: 'lots' is not a size")) << bad.output;
}

// The other readers check their headers' counts the same way.
TEST(MemoryLimits, EveryReaderChecksItsCounts) {
  const fs::path msh = scratch() / "two_tets.msh";
  test::write_file(msh, "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n"
                        "$EndNodes\n$Elements\n2\n1 4 0 1 2 3 4\n2 4 0 2 3 4 5\n$EndElements\n");
  const fs::path node = scratch() / "t.node", ele = scratch() / "t.ele";
  test::write_file(node, "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n");
  test::write_file(ele, "1 4 0\n0 0 1 2 3\n");
  const fs::path vtu = scratch() / "one_tet.vtu";
  test::write_file(vtu, R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">
  <UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
    <Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
    <Cells>
      <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
      <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      <DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
    </Cells>
  </Piece></UnstructuredGrid>
</VTKFile>
)");
  for (const fs::path& file : {msh, node, vtu}) {
    LoadOptions tiny;
    tiny.max_memory = 16;
    const std::string message = error_of([&] { (void)read_cells(file.string(), tiny); });
    EXPECT_TRUE(contains(message, file.filename().string() + ": needs about")) << message;
    EXPECT_TRUE(contains(message, "the limit is 16 bytes")) << message;
    EXPECT_NO_THROW((void)load_mesh(file.string())) << file;
  }
}

RenderOptions small_view() {
  RenderOptions o;
  o.camera.view_dir = {-1, -0.6, -0.3};
  o.camera.width = 64;
  o.camera.height = 48;
  return o;
}

// A frame above RenderOptions::max_memory is refused before allocating, with
// the estimate; the mesh renders the same image afterwards.
TEST(MemoryLimits, AFrameAboveTheLimitIsRefusedAndTheMeshStaysUsable) {
  auto pm = prepare(test::cavity_grid());
  const RenderResult before = render(*pm, small_view());
  RenderOptions big = small_view();
  big.camera.width = big.camera.height = 20000;
  big.max_memory = uint64_t(1) << 30;
  const std::string message = error_of([&] { (void)render(*pm, big); });
  EXPECT_TRUE(contains(message, "render: needs about ")) << message;
  EXPECT_TRUE(contains(message, "20000 x 20000 image")) << message;
  EXPECT_TRUE(contains(message, "the limit is 1.0 GiB (max memory)")) << message;
  RenderOptions tiny = small_view();
  tiny.max_memory = 1000;
  EXPECT_TRUE(contains(error_of([&] { (void)render(*pm, tiny); }), "render: needs about"));
  const RenderResult after = render(*pm, small_view());
  EXPECT_EQ(before.image.rgba, after.image.rgba);
  EXPECT_EQ(before.stats.samples, after.stats.samples);
}

// A render whose allocations fail (the address space limited in a child
// process, no estimate in the way) throws Error, not std::bad_alloc or a
// crash, and the prepared mesh then renders the image it rendered before.
TEST(MemoryLimits, ARenderThatCannotGetItsMemoryThrowsErrorAndTheMeshStaysUsable) {
#ifdef TETCAST_TEST_SANITIZED
  GTEST_SKIP() << "the sanitizers reserve more address space than the limit leaves";
#else
  // Everything in the child: the thread pool does not survive a fork.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto pm = prepare(test::cavity_grid(), 1);
    RenderOptions opt = small_view();
    opt.threads = 1;
    const RenderResult before = render(*pm, opt);
    // Room for what is mapped now and a little more, not for 20000 x 20000.
    std::ifstream status("/proc/self/status");
    std::string key;
    long vm_kib = 0;
    while (status >> key)
      if (key == "VmSize:") {
        status >> vm_kib;
        break;
      }
    const rlim_t cap = rlim_t(vm_kib + 512 * 1024) * 1024;
    const rlimit limit{cap, cap};
    if (setrlimit(RLIMIT_AS, &limit) != 0) _exit(2);
    RenderOptions big = opt;
    big.camera.width = big.camera.height = 20000;
    big.max_memory = UINT64_MAX;
    int code = 3;
    try {
      (void)render(*pm, big);
    } catch (const Error& e) {
      code = std::string(e.what()).find("out of memory") != std::string::npos ? 0 : 4;
    } catch (...) {
      code = 5;
    }
    if (code == 0) {
      const RenderResult after = render(*pm, opt);
      if (after.image.rgba != before.image.rgba || after.stats.samples != before.stats.samples) code = 6;
    }
    _exit(code);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: no limit set, 3: no error, 4: another message, 5: not an Error, "
                                       "6: another image afterwards";
#endif
}

// --- hostile files under --max-memory ----------------------------------------------

// A command line run with its peak resident memory: the largest of the
// process and of every process it waited for (wait4's ru_maxrss), so the
// HDF5 reader's child counts too. An address-space limit of 8 GiB keeps a
// regression from taking the machine.
struct MeasuredRun {
  int status = -1;
  std::string output;
  uint64_t peak_bytes = 0;
};

MeasuredRun run_measured(const std::string& args) {
  MeasuredRun r;
  const fs::path out = scratch() / ("output_" + std::to_string(::getpid()));
  const std::string command = test::address_space_cap(8388608) + "exec '" + std::string(TETCAST_CLI_PATH) + "' " + args + " > '" +
                              out.string() + "' 2>&1";
  const pid_t child = fork();
  if (child < 0) return r;
  if (child == 0) {
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (wait4(child, &status, 0, &usage) != child) return r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.peak_bytes = uint64_t(usage.ru_maxrss) * 1024;
#ifdef TETCAST_TEST_SANITIZED
  r.peak_bytes = 0;  // (meaningless under the sanitizers: the peaks are not compared)
#endif
  std::ifstream in(out, std::ios::binary);
  r.output.assign(std::istreambuf_iterator<char>(in), {});
  // (the cell lists of warnings about thousands of tets are long)
  if (r.output.size() > 4000) r.output = r.output.substr(0, 1000) + " ... " + r.output.substr(r.output.size() - 2000);
  return r;
}

// The same command's peak on a one-tet file: what the program takes
// whatever the file (its code, libraries, thread pool).
uint64_t baseline_peak(const std::string& command_with_file) {
  return run_measured(command_with_file).peak_bytes;
}

const char* kOneTet = R"(# vtk DataFile Version 3.0
one tet
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 4 double
0 0 0
1 0 0
0 1 0
0 0 1
)";

// One tet repeated `copies` times (all four faces non-manifold, so each
// copy is a part of its own and every ray enters all of them).
fs::path repeated_tet(int copies) {
  const fs::path path = scratch() / ("repeated_" + std::to_string(copies) + ".vtk");
  std::string s = kOneTet;
  s += "CELLS " + std::to_string(copies) + " " + std::to_string(5 * copies) + "\n";
  for (int c = 0; c < copies; ++c) s += "4 0 1 2 3\n";
  s += "CELL_TYPES " + std::to_string(copies) + "\n";
  for (int c = 0; c < copies; ++c) s += "10\n";
  s += "POINT_DATA 4\nSCALARS s double 1\nLOOKUP_TABLE default\n0 1 2 3\n";
  test::write_file(path, s);
  return path;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// A 13 KB .vtu whose 100 point arrays of 65536 components all point at the
// same appended LZMA block (64 points: 3.1 GiB as doubles) reached 3.4 GB
// under --max-memory 1G, 13 GB without. The arrays are now counted from
// their declarations before any is decoded: refused at once, the program's
// peak is what it takes on a one-tet file, far below the limit.
TEST(MemoryLimits, LzmaArraysSharingOneBlockAreRefusedBeforeTheyAreDecoded) {
  constexpr int kArrays = 100, kPoints = 64, kComponents = 65536;
  const std::string zeros(size_t(kPoints) * kComponents * 4, '\0');
  std::string block(zeros.size() / 100 + 1024, '\0');
  size_t block_size = 0;
  ASSERT_EQ(lzma_easy_buffer_encode(9, LZMA_CHECK_CRC64, nullptr, reinterpret_cast<const uint8_t*>(zeros.data()),
                                    zeros.size(), reinterpret_cast<uint8_t*>(block.data()), &block_size, block.size()),
            LZMA_OK);
  block.resize(block_size);
  auto compressed = [](uint32_t bytes, const std::string& data) {
    const uint32_t header[4] = {1, bytes, bytes, uint32_t(data.size())};
    return std::string(reinterpret_cast<const char*>(header), sizeof header) + data;
  };
  const std::string arrays_block = compressed(uint32_t(zeros.size()), block);
  // The points: 64 float triples, the first four a tet, LZMA too.
  std::vector<float> xyz(3 * kPoints, 0.0f);
  xyz[3] = xyz[7] = xyz[11] = 1.0f;
  std::string points_block(4096, '\0');
  size_t points_size = 0;
  ASSERT_EQ(lzma_easy_buffer_encode(6, LZMA_CHECK_CRC64, nullptr, reinterpret_cast<const uint8_t*>(xyz.data()),
                                    xyz.size() * 4, reinterpret_cast<uint8_t*>(points_block.data()), &points_size,
                                    points_block.size()),
            LZMA_OK);
  points_block.resize(points_size);
  std::string arrays;
  for (int a = 0; a < kArrays; ++a)
    arrays += "<DataArray type=\"Float32\" Name=\"a" + std::to_string(a) + "\" NumberOfComponents=\"" +
              std::to_string(kComponents) + "\" format=\"appended\" offset=\"0\"/>\n";
  const std::string file =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "compressor=\"vtkLZMADataCompressor\">\n<UnstructuredGrid><Piece NumberOfPoints=\"" + std::to_string(kPoints) +
      "\" NumberOfCells=\"1\">\n<PointData>\n" + arrays +
      "</PointData>\n<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"" +
      std::to_string(arrays_block.size()) + "\"/></Points>\n<Cells>\n"
      "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 2 3</DataArray>\n"
      "<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">4</DataArray>\n"
      "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">10</DataArray>\n</Cells>\n</Piece></UnstructuredGrid>\n"
      "<AppendedData encoding=\"raw\">\n_" + arrays_block + compressed(uint32_t(xyz.size() * 4), points_block) +
      "\n</AppendedData>\n</VTKFile>\n";
  EXPECT_LT(file.size(), 16000u);
  const fs::path vtu = scratch() / "shared_lzma_block.vtu";
  test::write_file(vtu, file);

  // The library: refused with the file, the declared size and the limit.
  LoadOptions limited;
  limited.max_memory = uint64_t(1) << 30;
  const std::string message = error_of([&] { (void)read_cells(vtu.string(), limited); });
  EXPECT_TRUE(contains(message, "shared_lzma_block.vtu: Piece 0: needs about 3.1 GiB")) << message;
  EXPECT_TRUE(contains(message, "point and cell arrays")) << message;
  EXPECT_TRUE(contains(message, "the limit is 1.0 GiB (max memory)")) << message;

  // The command line: refused within the limit.
  const fs::path one = scratch() / "one_tet_for_baseline.vtk";
  test::write_file(one, std::string(kOneTet) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n");
  const uint64_t base = baseline_peak("info " + quoted(one));
  const MeasuredRun r = run_measured("info " + quoted(vtu) + " --max-memory 512M");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "shared_lzma_block.vtu: Piece 0: needs about 3.1 GiB")) << r.output;
  EXPECT_TRUE(contains(r.output, "the limit is 512 MiB (max memory)")) << r.output;
  EXPECT_LT(r.peak_bytes, base + (uint64_t(64) << 20)) << "peak " << r.peak_bytes << ", one tet " << base;
}

// A PLOT3D grid whose header declares 400^3 points (317 M tets): a sparse
// file of 768 MB that holds nothing on disk. It was read whole (the file
// mapped, 1.5 GB of coordinates) before load_mesh refused it; now the
// header alone refuses it, before the file is mapped, and the message
// names the limit the user gave, not what the read left of it.
TEST(MemoryLimits, APlot3dGridIsRefusedFromItsHeaderBeforeItIsRead) {
  const fs::path xyz = scratch() / "header_400.xyz";
  {
    const int32_t dims[3] = {400, 400, 400};  // little-endian, no record markers
    std::ofstream out(xyz, std::ios::binary);
    out.write(reinterpret_cast<const char*>(dims), sizeof dims);
  }
  fs::resize_file(xyz, 12 + uint64_t(400) * 400 * 400 * 3 * 4);  // float32 x, y, z: a hole

  LoadOptions limited;
  limited.max_memory = uint64_t(256) << 20;
  const std::string message = error_of([&] { (void)read_cells(xyz.string(), limited); });
  EXPECT_TRUE(contains(message, "header_400.xyz: needs about ")) << message;
  EXPECT_TRUE(contains(message, "64000000 points and 63521199 cells")) << message;
  EXPECT_TRUE(contains(message, "the limit is 256 MiB (max memory)")) << message;

  const fs::path one = scratch() / "one_tet_for_plot3d_baseline.vtk";
  test::write_file(one, std::string(kOneTet) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n");
  const uint64_t base = baseline_peak("info " + quoted(one));
  const MeasuredRun r = run_measured("info " + quoted(xyz) + " --max-memory 256M");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "the limit is 256 MiB (max memory)")) << r.output;
  EXPECT_LT(r.peak_bytes, base + (uint64_t(64) << 20)) << "peak " << r.peak_bytes << ", one tet " << base;
  fs::remove(xyz);
}

// A raw-appended .vtu whose piece declares 40 M points and cells, its
// appended data a 1 GB hole: the whole file was mapped and read in
// (MAP_POPULATE) before the header's counts were checked. It is now mapped
// lazily: refused from the header with only the XML's pages read.
TEST(MemoryLimits, ARawAppendedVtuIsRefusedBeforeItsDataIsRead) {
  const fs::path vtu = scratch() / "header_40m.vtu";
  test::write_file(vtu, R"(<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid><Piece NumberOfPoints="40000000" NumberOfCells="40000000">
    <Points><DataArray type="Float64" NumberOfComponents="3" format="appended" offset="0"/></Points>
    <Cells>
      <DataArray type="Int64" Name="connectivity" format="appended" offset="960000008"/>
      <DataArray type="Int64" Name="offsets" format="appended" offset="2240000016"/>
      <DataArray type="UInt8" Name="types" format="appended" offset="2560000024"/>
    </Cells>
  </Piece></UnstructuredGrid>
  <AppendedData encoding="raw">
_)");
  fs::resize_file(vtu, fs::file_size(vtu) + (uint64_t(1) << 30));

  const fs::path one = scratch() / "one_tet_for_vtu_baseline.vtk";
  test::write_file(one, std::string(kOneTet) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n");
  const uint64_t base = baseline_peak("info " + quoted(one));
  const MeasuredRun r = run_measured("info " + quoted(vtu) + " --max-memory 256M");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "header_40m.vtu: needs about ")) << r.output;
  EXPECT_TRUE(contains(r.output, "the limit is 256 MiB (max memory)")) << r.output;
  EXPECT_LT(r.peak_bytes, base + (uint64_t(64) << 20)) << "peak " << r.peak_bytes << ", one tet " << base;
  fs::remove(vtu);
}

// An Exodus II HDF5 file with 400 nodal variables that were never written
// (HDF5 keeps no room for them, so the 260 KB file declares 4.8 GiB)
// reached 5 GB in the reading process and was then called corrupt. They
// are counted before they are read: refused as memory, within the limit.
// Out of memory in that process (an address-space limit) is reported as
// memory, not as a corrupt file.
TEST(MemoryLimits, UnwrittenExodusVariablesAreRefusedAsMemoryNotCorruption) {
  const fs::path exo = scratch() / "unwritten.exo";
  {
    int cpu = 8, io = 8;
    const int id = ex_create(exo.c_str(), EX_CLOBBER | EX_NETCDF4, &cpu, &io);
    ASSERT_GE(id, 0);
    constexpr int64_t kNodes = 1600000;
    constexpr int kVariables = 400;
    ASSERT_GE(ex_put_init(id, "unwritten", 3, kNodes, 1, 1, 0, 0), 0);
    ASSERT_GE(ex_put_block(id, EX_ELEM_BLOCK, 1, "TETRA", 1, 4, 0, 0, 0), 0);
    const int connectivity[4] = {1, 2, 3, 4};
    ASSERT_GE(ex_put_conn(id, EX_ELEM_BLOCK, 1, connectivity, nullptr, nullptr), 0);
    ASSERT_GE(ex_put_variable_param(id, EX_NODAL, kVariables), 0);
    std::vector<std::string> names;
    std::vector<char*> pointers;
    for (int v = 0; v < kVariables; ++v) names.push_back("v" + std::to_string(v));
    for (std::string& n : names) pointers.push_back(n.data());
    ASSERT_GE(ex_put_variable_names(id, EX_NODAL, kVariables, pointers.data()), 0);
    const double time = 0;
    ASSERT_GE(ex_put_time(id, 1, &time), 0);
    ex_close(id);
  }
  EXPECT_LT(fs::file_size(exo), uint64_t(4) << 20);

  const fs::path one = scratch() / "one_tet_for_exodus_baseline.vtk";
  test::write_file(one, std::string(kOneTet) + "CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n");
  const uint64_t base = baseline_peak("info " + quoted(one));
  const MeasuredRun r = run_measured("info " + quoted(exo) + " --max-memory 256M");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "unwritten.exo: needs about")) << r.output;
  EXPECT_TRUE(contains(r.output, "400 nodal variables of 1600000 nodes")) << r.output;
  EXPECT_TRUE(contains(r.output, "the limit is 256 MiB (max memory)")) << r.output;
  EXPECT_FALSE(contains(r.output, "corrupt")) << r.output;
  // (the coordinates, 37 MiB, are read before the variables are counted)
  EXPECT_LT(r.peak_bytes, base + (uint64_t(128) << 20)) << "peak " << r.peak_bytes << ", one tet " << base;

#ifndef TETCAST_TEST_SANITIZED
  // No estimate in the way (a limit of 1 TiB), but an address space the
  // reading process cannot hold the variables in: out of memory, said so.
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::ifstream status("/proc/self/status");
    std::string key;
    long vm_kib = 0;
    while (status >> key)
      if (key == "VmSize:") {
        status >> vm_kib;
        break;
      }
    const rlim_t cap = rlim_t(vm_kib + 1024 * 1024) * 1024;
    const rlimit limit{cap, cap};
    if (setrlimit(RLIMIT_AS, &limit) != 0) _exit(2);
    LoadOptions huge;
    huge.max_memory = uint64_t(1) << 40;
    int code = 3;
    try {
      (void)read_cells(exo.string(), huge);
    } catch (const Error& e) {
      const std::string m = e.what();
      code = contains(m, "unwritten.exo") && contains(m, "out of memory") && !contains(m, "corrupt") ? 0 : 4;
      if (code) std::fprintf(stderr, "%s\n", m.c_str());
    } catch (...) {
      code = 5;
    }
    _exit(code);
  }
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died of signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: no limit set, 3: no error, 4: another message, 5: not an Error";
#endif
}

// One tet repeated 2000 times: every ray enters all 2000 copies, so the
// pixel lists of a 512 x 512 frame hold 150 million entries (2.4 GB); the
// frame reached 2.5 GB under --max-memory 500M. The lists are counted as
// the tiles claim their room, and the frame stops where they pass what the
// limit leaves: refused, naming the file and the memory, within the limit.
// `info` measures the default view's frame: with 5000 copies it printed a
// bare std::bad_alloc; it now keeps to --max-memory the same way.
TEST(MemoryLimits, PixelListsOfOverlappingCopiesAreRefusedWithinTheLimit) {
  const fs::path one = repeated_tet(1), copies = repeated_tet(2000), more = repeated_tet(5000);
  const fs::path image = scratch() / "repeated.png";
  fs::remove(image);
  const std::string limit = " --max-memory 256M";
  const uint64_t base = baseline_peak("render " + quoted(one) + " -o " + quoted(image) + limit);
  ASSERT_TRUE(fs::exists(image));
  fs::remove(image);
  const MeasuredRun r = run_measured("render " + quoted(copies) + " -o " + quoted(image) + limit);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "repeated_2000.vtk: render: needs more than")) << r.output;
  EXPECT_TRUE(contains(r.output, "pixel lists")) << r.output;
  EXPECT_TRUE(contains(r.output, "the limit is 256 MiB (max memory)")) << r.output;
  EXPECT_FALSE(fs::exists(image));
  EXPECT_LT(r.peak_bytes, base + (uint64_t(256) << 20)) << "peak " << r.peak_bytes << ", one tet " << base;

  const MeasuredRun i = run_measured("info " + quoted(more) + limit);
  EXPECT_EQ(i.status, 1) << i.output;
  EXPECT_TRUE(contains(i.output, "repeated_5000.vtk: render: needs more than")) << i.output;
  EXPECT_FALSE(contains(i.output, "bad_alloc")) << i.output;
  EXPECT_LT(i.peak_bytes, base + (uint64_t(256) << 20)) << "peak " << i.peak_bytes << ", one tet " << base;
}

// The library: the same frame under RenderOptions::max_memory throws Error
// and the prepared mesh then renders a small frame (lists well inside the
// limit) as before.
TEST(MemoryLimits, ARenderRefusedForItsListsLeavesTheMeshUsable) {
  const TetMesh mesh = load_mesh(repeated_tet(2000).string());
  auto pm = prepare(TetMesh(mesh), 1);
  RenderOptions small = small_view();
  small.camera.width = small.camera.height = 16;
  const RenderResult before = render(*pm, small);
  RenderOptions big = small_view();
  big.camera.width = big.camera.height = 512;
  big.max_memory = uint64_t(64) << 20;
  const std::string message = error_of([&] { (void)render(*pm, big); });
  EXPECT_TRUE(contains(message, "repeated_2000.vtk: render: needs more than")) << message;
  EXPECT_TRUE(contains(message, "the limit is 64 MiB (max memory)")) << message;
  const RenderResult after = render(*pm, small);
  EXPECT_EQ(before.image.rgba, after.image.rgba);
  EXPECT_GT(after.stats.active_pixels, 0u);
}

}  // namespace
}  // namespace tetcast
