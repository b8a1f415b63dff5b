// Memory limits: a file whose header declares more than the limit (the
// machine's available memory, or LoadOptions::max_memory / --max-memory) is
// refused before allocating, with the estimate in the message; a frame that
// is estimated above RenderOptions::max_memory is refused the same way; a
// render that cannot get its memory (an address-space limit injected in a
// child process) throws Error, and the prepared mesh renders the same image
// afterwards.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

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
  const uint64_t estimate = memory::mesh_estimate(points, cells, 8 * cells);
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

}  // namespace
}  // namespace tetcast
