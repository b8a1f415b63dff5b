// Progress (include/tetcast/progress.hpp): reading, splitting, Prep.I and a
// frame of real samples report every stage from 0 to 1 without going back,
// on the calling thread only, at most about 100 times a stage; a callback
// that throws ends the work, and a prepared mesh whose render it ended
// renders the same image afterwards.
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

// Every call, by stage, and whether any came from another thread.
struct Recorder {
  std::map<std::string, std::vector<double>> calls;
  std::thread::id caller = std::this_thread::get_id();
  bool other_thread = false;

  Progress callback() {
    return [this](std::string_view stage, double fraction) {
      other_thread |= std::this_thread::get_id() != caller;
      calls[std::string(stage)].push_back(fraction);
    };
  }
};

// A stage's calls: from 0 to 1, never back, within [0, 1], not too many.
void expect_whole_stage(const Recorder& r, const std::string& stage, size_t at_least) {
  ASSERT_TRUE(r.calls.count(stage)) << "no call for the stage \"" << stage << "\"";
  const std::vector<double>& f = r.calls.at(stage);
  ASSERT_GE(f.size(), at_least) << stage;
  EXPECT_LE(f.size(), 102u) << stage;
  EXPECT_EQ(f.front(), 0.0) << stage;
  EXPECT_EQ(f.back(), 1.0) << stage;
  for (size_t i = 1; i < f.size(); ++i) EXPECT_LT(f[i - 1], f[i]) << stage << " call " << i;
  EXPECT_FALSE(r.other_thread) << stage << " was reported on a worker thread";
}

RenderOptions view(int size) {
  RenderOptions o;
  o.camera.view_dir = {-1, -1, -1};
  o.camera.width = o.camera.height = size;
  return o;
}

// Blunt Fin (PLOT3D grid and q file): every stage of file to image, with
// several calls each (the reader counts its values, the split and Prep.I
// their chunks, the frame its tiles).
TEST(Progress, EveryStageOfBluntFinGoesFromZeroToOne) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  Recorder r;
  LoadOptions load;
  load.q_file = (test::data_dir() / "bluntfin/bluntfinq.bin").string();
  load.progress = r.callback();
  TetMesh mesh = load_mesh((test::data_dir() / "bluntfin/bluntfinxyz.bin").string(), load);
  expect_whole_stage(r, "read", 3);
  expect_whole_stage(r, "split", 3);
  auto prepared = prepare(std::move(mesh), PrepareOptions{2, r.callback()});
  expect_whole_stage(r, "prepare", 4);
  // On two threads the calls still come from this thread alone; how many
  // depends on how many tiles this thread took (the other's are seen when
  // it next adds its own), so the count is checked on one thread.
  RenderOptions o = view(256);
  o.threads = 2;
  o.progress = r.callback();
  (void)render(*prepared, o);
  expect_whole_stage(r, "frame", 2);
  EXPECT_EQ(r.calls.size(), 4u);
  Recorder one;
  o.threads = 1;
  o.progress = one.callback();
  (void)render(*prepared, o);
  expect_whole_stage(one, "frame", 20);
}

// An unstructured .vtu counts its arrays as it reads them; the scalar
// path's frame its tiles too.
TEST(Progress, AnXmlFileCountsItsArrays) {
  TETCAST_REQUIRE_DATA("samples/Hexahedron.vtu");
  Recorder r;
  LoadOptions load;
  load.progress = r.callback();
  auto prepared = prepare(load_mesh((test::data_dir() / "samples/Hexahedron.vtu").string(), load));
  expect_whole_stage(r, "read", 4);  // 0, points, the cells' three arrays..., 1
  expect_whole_stage(r, "split", 2);
  RenderOptions o = view(64);
  o.isa = Isa::scalar;
  o.threads = 1;  // (every tile seen by this thread: the count does not depend on the other's share)
  o.progress = r.callback();
  (void)render(*prepared, o);
  expect_whole_stage(r, "frame", 5);
}

// A callback that throws halfway ends the frame with its exception; the
// prepared mesh then renders what it rendered before.
TEST(Progress, AThrowingCallbackEndsTheRenderAndTheMeshStaysUsable) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  LoadOptions load;
  load.q_file = (test::data_dir() / "bluntfin/bluntfinq.bin").string();
  auto prepared = prepare(load_mesh((test::data_dir() / "bluntfin/bluntfinxyz.bin").string(), load));
  RenderOptions o = view(128);
  const RenderResult before = render(*prepared, o);
  o.progress = [](std::string_view, double f) {
    if (f >= 0.5) throw std::runtime_error("stop at half");
  };
  try {
    (void)render(*prepared, o);
    ADD_FAILURE() << "the render went on";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "stop at half");
  }
  o.progress = nullptr;
  EXPECT_EQ(render(*prepared, o).image.rgba, before.image.rgba);
}

// The same for reading and Prep.I: the exception leaves the call.
TEST(Progress, AThrowingCallbackEndsTheReadAndPrepI) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  const std::string xyz = (test::data_dir() / "bluntfin/bluntfinxyz.bin").string();
  const auto stop_in = [](std::string stage) {
    return [stage](std::string_view s, double f) {
      if (s == stage && f > 0) throw std::runtime_error("stop " + stage);
    };
  };
  LoadOptions load;
  load.progress = stop_in("read");
  EXPECT_THROW((void)read_cells(xyz, load), std::runtime_error);
  load.progress = stop_in("split");
  EXPECT_THROW((void)load_mesh(xyz, load), std::runtime_error);
  load.progress = nullptr;
  TetMesh mesh = load_mesh(xyz, load);
  EXPECT_THROW((void)prepare(std::move(mesh), PrepareOptions{0, stop_in("prepare")}), std::runtime_error);
}

std::string bluntfin_render(const std::string& extra) {
  const std::string out = (test::temp_dir("progress") / "bluntfin.png").string();
  return "render '" + (test::data_dir() / "bluntfin/bluntfinxyz.bin").string() + "' --q '" +
         (test::data_dir() / "bluntfin/bluntfinq.bin").string() + "' --size 128 -o '" + out + "' " + extra;
}

// Tests run without a terminal: the command line then draws nothing, and
// prints what it prints with --no-progress.
TEST(Progress, TheCommandLineDrawsNothingWithoutATerminal) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  const test::CommandResult plain = test::run_cli(bluntfin_render(""));
  ASSERT_EQ(plain.status, 0) << plain.output;
  EXPECT_EQ(plain.output.find('\r'), std::string::npos) << plain.output;
  EXPECT_EQ(plain.output.find("preparing"), std::string::npos) << plain.output;
  const test::CommandResult quiet = test::run_cli(bluntfin_render("--no-progress"));
  ASSERT_EQ(quiet.status, 0) << quiet.output;
  // (the same lines but for the time in "wrote ...")
  EXPECT_EQ(plain.output.substr(0, plain.output.rfind('(')), quiet.output.substr(0, quiet.output.rfind('(')));
}

// On a terminal (script(1) gives it one) the line is drawn with \r and
// cleared; --no-progress turns it off.
TEST(Progress, TheCommandLineDrawsALineOnATerminal) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  if (!test::have_program("script")) GTEST_SKIP() << "no script(1) to give the command a terminal";
  const auto on_terminal = [](const std::string& args) {
    return test::run_command("script -qfec \"'" + std::string(TETCAST_CLI_PATH) + "' " + args + "\" /dev/null");
  };
  const test::CommandResult drawn = on_terminal(bluntfin_render(""));
  ASSERT_EQ(drawn.status, 0) << drawn.output;
  for (const char* stage : {"reading", "splitting cells into tets", "preparing (Prep.I)", "rendering"})
    EXPECT_NE(drawn.output.find(stage), std::string::npos) << stage << " in " << drawn.output;
  EXPECT_NE(drawn.output.find("\r\x1b[K"), std::string::npos) << "the line is not cleared";
  const test::CommandResult quiet = on_terminal(bluntfin_render("--no-progress"));
  ASSERT_EQ(quiet.status, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("preparing"), std::string::npos) << quiet.output;
}

}  // namespace
}  // namespace tetcast
