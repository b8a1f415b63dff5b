// Scalars replaced on a prepared mesh (a time step, another array) against
// the same mesh prepared afresh with those values: the same image to the
// bit on every instruction set, through Prep.I's dropped, reoriented and
// renumbered tets and renumbered points.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "test_util.hpp"
#include "tetcast/tetcast.hpp"

namespace tetcast {
namespace {

std::vector<Isa> isas() {
  std::vector<Isa> out{Isa::scalar};
  for (Isa isa : packet_isas())
    if (isa_supported(isa)) out.push_back(isa);
  return out;
}

// An orthographic view and a perspective camera inside the mesh (the near
// zone's walk in world space).
std::vector<RenderOptions> views(const PreparedMesh& pm) {
  RenderOptions a;
  a.camera.view_dir = {-1, -0.6, -0.3};
  a.camera.width = 96, a.camera.height = 72;
  RenderOptions b = a;
  const Bounds& bb = pm.bounds;
  SceneCamera s;
  s.position = {0.5 * (bb.lo[0] + bb.hi[0]), 0.45 * (bb.lo[1] + bb.hi[1]), 0.5 * (bb.lo[2] + bb.hi[2])};
  s.focal_point = {bb.hi[0], bb.hi[1], bb.hi[2]};
  s.view_angle = 50;
  b.camera.scene = s;
  a.scalar_range = b.scalar_range = std::pair{pm.scalar_min, pm.scalar_max};
  return {a, b};
}

void expect_same_images(const PreparedMesh& replaced, const PreparedMesh& fresh, const char* what) {
  ASSERT_EQ(replaced.scalar_min, fresh.scalar_min) << what;
  ASSERT_EQ(replaced.scalar_max, fresh.scalar_max) << what;
  for (Isa isa : isas()) {
    std::vector<RenderOptions> vs = views(fresh);
    for (size_t v = 0; v < vs.size(); ++v) {
      vs[v].isa = isa;
      const RenderResult a = render(replaced, vs[v]), b = render(fresh, vs[v]);
      EXPECT_GT(b.stats.active_pixels, 100u) << what;
      EXPECT_EQ(a.stats.samples, b.stats.samples) << what << " " << isa_name(isa) << " view " << v;
      EXPECT_TRUE(a.image.rgba == b.image.rgba) << what << ": " << isa_name(isa) << " view " << v;
    }
  }
}

double other_field(double x, double y, double z) { return std::sin(3 * x) + y * z - 0.5 * x * x; }

// A grid big enough for the curve order (Prep.I renumbers points and tets),
// its points shuffled, every third tet given in negative orientation, and a
// flat tet that Prep.I drops.
TetMesh large_mesh() {
  TetMesh m = test::shuffled_points(test::unit_cube_grid(61), 7);
  for (size_t t = 0; t < m.tet_count(); t += 3) std::swap(m.tets[4 * t], m.tets[4 * t + 1]);
  // Four coplanar points of the z = 0 face, no three of them a face of the grid.
  auto find = [&](double x, double y) {
    for (uint32_t p = 0; p < m.point_count(); ++p)
      if (m.x[p] == x && m.y[p] == y && m.z[p] == 0) return p;
    return uint32_t(0);
  };
  const double h = 1.0 / 60;
  m.tets.insert(m.tets.end(), {find(0, 0), find(2 * h, 0), find(2 * h, 2 * h), find(0, 2 * h)});
  EXPECT_GE(m.tet_count(), kCurveOrderTets);
  return m;
}

TEST(WithScalars, PointValuesOnARenumberedMeshMatchAFreshPreparation) {
  TetMesh input = large_mesh();
  auto pm = prepare(input, 2);
  ASSERT_FALSE(pm->point_source.empty()) << "the curve order should have renumbered the points";
  ASSERT_GT(pm->connectivity.dropped_degenerate, 0u);
  ASSERT_GT(pm->connectivity.reoriented, 0u);
  std::vector<double> values(input.point_count());
  for (size_t p = 0; p < values.size(); ++p) values[p] = other_field(input.x[p], input.y[p], input.z[p]);
  auto replaced = with_scalars(pm, values, ScalarAssociation::point, "other");
  EXPECT_TRUE(replaced->shares_geometry(*pm));
  EXPECT_EQ(scalar_name(*replaced), "other");
  input.scalar = values;
  auto fresh = prepare(std::move(input), 2);
  expect_same_images(*replaced, *fresh, "point values");
}

TEST(WithScalars, CellValuesFollowTheKeptTetsSourceCells) {
  TetMesh input = large_mesh();
  auto pm = prepare(input, 2);  // point data
  std::vector<double> values(input.tet_count());
  for (size_t t = 0; t < values.size(); ++t) values[t] = test::hash_unit(t);
  auto replaced = with_scalars(pm, values, ScalarAssociation::cell);
  input.cell_scalar = values;
  auto fresh = prepare(std::move(input), 2);
  expect_same_images(*replaced, *fresh, "cell values");
  // And back to point values from the cell-data mesh.
  std::vector<double> points(fresh->mesh.point_count());
  for (size_t p = 0; p < points.size(); ++p) points[p] = double(p % 11);
  auto back = with_scalars(fresh, points);
  EXPECT_TRUE(back->cell_scalars().empty());
}

TEST(WithScalars, SmallMeshWithoutRenumbering) {
  TetMesh input = make_demo_mesh();
  auto pm = prepare(input);
  EXPECT_TRUE(pm->point_source.empty());
  std::vector<double> values(input.point_count());
  for (size_t p = 0; p < values.size(); ++p) values[p] = other_field(input.x[p], input.y[p], input.z[p]);
  auto replaced = with_scalars(pm, values);
  input.scalar = values;
  expect_same_images(*replaced, *prepare(std::move(input)), "demo point values");
}

// A hex grid with a point and a cell array per step, as a reader gives it.
CellMesh hex_step(int n, int step) {
  CellMesh m;
  m.source = "hex grid";
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) m.add_point(i, j * 1.1, k * 0.9);
  auto id = [&](int i, int j, int k) { return uint32_t(i + n * (j + n * k)); };
  for (int k = 0; k + 1 < n; ++k)
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const uint32_t c[8] = {id(i, j, k),         id(i + 1, j, k),         id(i + 1, j + 1, k),
                               id(i, j + 1, k),     id(i, j, k + 1),         id(i + 1, j, k + 1),
                               id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        m.add_cell(kHexahedron, c);
      }
  m.add_cell(kTriangle, std::vector<uint32_t>{0, 1, uint32_t(n)});  // a 2D cell, not rendered
  DataArray p{"p", 1, {}}, c{"c", 3, {}};
  for (size_t q = 0; q < m.point_count(); ++q) p.values.push_back(std::cos(0.3 * step + m.x[q] * 0.2) * m.z[q]);
  for (size_t q = 0; q < m.cell_count(); ++q)
    for (int d = 0; d < 3; ++d) c.values.push_back(test::hash_unit(q * 3 + d + 1000 * step));
  m.point_data.push_back(p);
  m.cell_data.push_back(c);
  return m;
}

TEST(WithScalars, AnotherStepsArraysMatchTheStepPreparedWhole) {
  auto pm = prepare(TetMesh::from_cells(hex_step(9, 0)));
  for (const char* array : {"p", "c:1", "c"}) {
    CellMesh step = hex_step(9, 3);
    CellMesh arrays_only;
    arrays_only.source = step.source;
    arrays_only.point_data = step.point_data;
    arrays_only.cell_data = step.cell_data;
    ASSERT_EQ(scalars_need_prepare(*pm, arrays_only, {array}), "");
    auto replaced = with_scalars(pm, arrays_only, {array});
    expect_same_images(*replaced, *prepare(TetMesh::from_cells(step, {array})), array);
  }
  // Averaged cell data needs the cells; a changed point count is a new geometry.
  EXPECT_NE(scalars_need_prepare(*pm, hex_step(9, 1), {"c", CellDataMode::average}), "");
  EXPECT_THROW(with_scalars(pm, hex_step(8, 1), {"p"}), Error);
}

TEST(WithScalars, WrongCountsAndNonFiniteValuesAreRefused) {
  auto pm = prepare(test::unit_cube_grid(4));
  std::vector<double> v(pm->mesh.point_count() + 1, 0.0);
  EXPECT_THROW(with_scalars(pm, v), Error);
  v.pop_back();
  v[3] = std::nan("");
  EXPECT_THROW(with_scalars(pm, v), Error);
  EXPECT_THROW(with_scalars(pm, std::vector<double>(5, 1.0), ScalarAssociation::cell), Error);
}

// Renders of the original and of replaced scalars run at once: each sees its
// own values (the geometry is shared and read-only).
TEST(WithScalars, ConcurrentRendersOfMeshesSharingTheGeometry) {
  TetMesh input = test::cavity_grid();
  auto pm = prepare(input);
  std::vector<std::shared_ptr<const PreparedMesh>> meshes{pm};
  std::vector<RenderResult> serial;
  for (int k = 1; k < 4; ++k) {
    std::vector<double> v(input.point_count());
    for (size_t p = 0; p < v.size(); ++p) v[p] = other_field(k * input.x[p], input.y[p], input.z[p]);
    meshes.push_back(with_scalars(pm, v));
  }
  RenderOptions o = views(*pm)[0];
  o.scalar_range.reset();
  for (auto& m : meshes) serial.push_back(render(*m, o));
  std::vector<RenderResult> parallel(meshes.size());
  std::vector<std::thread> workers;
  for (size_t k = 0; k < meshes.size(); ++k) workers.emplace_back([&, k] { parallel[k] = render(*meshes[k], o); });
  for (auto& w : workers) w.join();
  for (size_t k = 0; k < meshes.size(); ++k) EXPECT_TRUE(parallel[k].image.rgba == serial[k].image.rgba) << k;
  EXPECT_FALSE(serial[1].image.rgba == serial[2].image.rgba);
}

// --- files written by ParaView and VTK ---------------------------------------

namespace fs = std::filesystem;
using nlohmann::json;

std::string script(const std::string& name) { return std::string(TETCAST_SOURCE_DIR) + "/tests/reference/" + name; }

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The series time_series_pv.py writes with pvpython, and the values it
// fetched from ParaView's pipeline.
struct ParaViewSeries {
  fs::path dir;
  json values;
  bool ok = false;
};

const ParaViewSeries& paraview_series() {
  static ParaViewSeries s = [] {
    ParaViewSeries out;
    out.dir = test::temp_dir("time_series_pv");
    if (!test::have_program("pvpython")) return out;
    const std::string command = "pvpython '" + script("time_series_pv.py") + "' '" + out.dir.string() + "' > /dev/null 2>&1";
    if (std::system(command.c_str()) != 0) return out;
    out.values = json::parse(file_bytes(out.dir / "values.json"), nullptr, false);
    out.ok = out.values.is_array() && out.values.size() == 5;
    return out;
  }();
  return s;
}

#define REQUIRE_PARAVIEW()                          \
  const ParaViewSeries& pv = paraview_series();     \
  if (!pv.ok) GTEST_SKIP() << "no pvpython to write the series"

void expect_values(const CellMesh& step, const json& ref, const std::string& where) {
  const SelectedScalar f = select_scalar(step, "f"), g = select_scalar(step, "g");
  EXPECT_FALSE(f.cell) << where;
  EXPECT_TRUE(g.cell) << where;
  EXPECT_EQ(f.values, ref["f"].get<std::vector<double>>()) << where;
  EXPECT_EQ(g.values, ref["g"].get<std::vector<double>>()) << where;
}

TEST(TimeSeries, ParaViewCollection) {
  REQUIRE_PARAVIEW();
  const TimeSeries series = open_time_series((pv.dir / "fixed.pvd").string());
  EXPECT_EQ(series.kind, "pvd");
  ASSERT_EQ(series.size(), 5u);
  for (size_t k = 0; k < series.size(); ++k) {
    EXPECT_EQ(series.times[k], pv.values[k]["time"].get<double>());
    const CellMesh step = read_time_step(series, k);
    EXPECT_EQ(step.time_step, int(k));
    expect_values(step, pv.values[k], "fixed.pvd step " + std::to_string(k));
  }
  // The registry reads a .pvd as a mesh file too: its last step by default.
  const CellMesh last = read_cells((pv.dir / "fixed.pvd").string());
  EXPECT_NE(last.format.find(".pvd"), std::string::npos) << last.format;
  expect_values(last, pv.values[4], "fixed.pvd read whole");
  LoadOptions second;
  second.time_step = 1;
  expect_values(read_cells((pv.dir / "fixed.pvd").string(), second), pv.values[1], "fixed.pvd --time-step 1");
}

TEST(TimeSeries, NumberedFilesGroupedByName) {
  REQUIRE_PARAVIEW();
  // Any file of the series names it; files of other names stay out.
  std::ofstream((pv.dir / "num_x.vtu").string()) << "not part of it";
  const TimeSeries series = open_time_series((pv.dir / "num_0003.vtu").string());
  EXPECT_EQ(series.kind, "file series");
  ASSERT_EQ(series.size(), 5u);
  for (size_t k = 0; k < series.size(); ++k) {
    EXPECT_EQ(fs::path(series.files[k]).filename().string(), "num_000" + std::to_string(k) + ".vtu");
    EXPECT_EQ(series.times[k], double(k));
    expect_values(read_time_step(series, k), pv.values[k], series.files[k]);
  }
  EXPECT_EQ(file_series((pv.dir / "fixed.pvd").string()).size(), 1u);
}

TEST(TimeSeries, StepsOnThePreparedMeshMatchEachStepPreparedAfresh) {
  REQUIRE_PARAVIEW();
  const TimeSeries series = open_time_series((pv.dir / "fixed.pvd").string());
  for (const char* array : {"f", "g"}) {
    auto pm = prepare(TetMesh::from_cells(read_time_step(series, 0), {array}));
    for (size_t k = 1; k < series.size(); ++k) {
      const CellMesh step = read_time_step(series, k);
      ASSERT_EQ(scalars_need_prepare(*pm, step, {array}), "") << k;
      auto replaced = with_scalars(pm, step, {array});
      EXPECT_TRUE(replaced->shares_geometry(*pm));
      expect_same_images(*replaced, *prepare(TetMesh::from_cells(step, {array})),
                         (std::string(array) + " step " + std::to_string(k)).c_str());
    }
  }
}

TEST(TimeSeries, MovingMeshIsToldApart) {
  REQUIRE_PARAVIEW();
  const TimeSeries series = open_time_series((pv.dir / "moving.pvd").string());
  ASSERT_GT(series.size(), 3u);
  const CellMesh first = read_time_step(series, 0), later = read_time_step(series, 3);
  auto pm = prepare(TetMesh::from_cells(first));
  EXPECT_NE(scalars_need_prepare(*pm, later), "");
  EXPECT_NE(geometry_fingerprint(first), geometry_fingerprint(later));
  EXPECT_EQ(geometry_fingerprint(first), geometry_fingerprint(read_time_step(series, 0)));
}

// Broken collections: a clear error naming the file, no crash.
TEST(TimeSeries, BadCollectionsAreRefused) {
  const fs::path dir = test::temp_dir("time_series_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  auto message = [](const std::string& path) {
    try {
      read_cells(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head = "<VTKFile type=\"Collection\" version=\"0.1\"><Collection>";
  const std::string self = write("self.pvd", head + "<DataSet timestep=\"0\" file=\"self.pvd\"/></Collection></VTKFile>");
  EXPECT_NE(message(self).find("is a collection itself"), std::string::npos) << message(self);
  const std::string missing = write("missing.pvd", head + "<DataSet timestep=\"0\" file=\"nowhere.vtu\"/></Collection></VTKFile>");
  EXPECT_NE(message(missing).find("nowhere.vtu"), std::string::npos) << message(missing);
  const std::string empty = write("empty.pvd", head + "</Collection></VTKFile>");
  EXPECT_NE(message(empty).find("lists no DataSet"), std::string::npos) << message(empty);
  const std::string no_file = write("nofile.pvd", head + "<DataSet timestep=\"0\"/></Collection></VTKFile>");
  EXPECT_NE(message(no_file).find("names no file"), std::string::npos) << message(no_file);
  const std::string bad_time = write("badtime.pvd", head + "<DataSet timestep=\"soon\" file=\"a.vtu\"/></Collection></VTKFile>");
  EXPECT_NE(message(bad_time).find("not a number"), std::string::npos) << message(bad_time);
  const std::string broken = write("broken.pvd", head + "<DataSet");
  EXPECT_NE(message(broken).find("broken.pvd"), std::string::npos) << message(broken);
  const test::CommandResult r = test::run_cli("animate '" + self + "' -o '" + (dir / "frames").string() + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("self.pvd"), std::string::npos) << r.output;
}

// A file VTK's Exodus writer wrote with three time steps (see
// exodus_vtk_writer.py): a step's arrays read alone equal the step read
// whole, and render as the step prepared afresh.
TEST(TimeSeries, ExodusStepArraysAlone) {
  const std::string python = test::python_with("vtkmodules.vtkIOExodus");
  if (python.empty()) GTEST_SKIP() << "no VTK Exodus writer";
  const fs::path path = test::temp_dir("time_series_exodus") / "mixed.exo";
  ASSERT_EQ(std::system((python + " '" + script("exodus_vtk_writer.py") + "' '" + path.string() + "' > /dev/null 2>&1").c_str()), 0);
  const TimeSeries series = open_time_series(path.string());
  EXPECT_EQ(series.kind, "file");
  ASSERT_EQ(series.times, (std::vector<double>{0.5, 1.0, 1.5}));
  LoadOptions arrays;
  arrays.arrays_only = true;
  auto pm = prepare(TetMesh::from_cells(read_time_step(series, 0), {"temperature"}));
  auto pm_cells = prepare(TetMesh::from_cells(read_time_step(series, 0), {"pressure"}));
  for (size_t k = 0; k < series.size(); ++k) {
    const CellMesh alone = read_time_step(series, k, arrays);
    LoadOptions whole_options;
    whole_options.time_step = int(k);
    const CellMesh whole = read_cells(path.string(), whole_options);
    EXPECT_EQ(alone.point_count(), 0u) << "the geometry was read again";
    EXPECT_EQ(alone.cell_count(), 0u);
    EXPECT_EQ(alone.time_step, int(k));
    ASSERT_EQ(alone.point_data.size(), whole.point_data.size());
    ASSERT_EQ(alone.cell_data.size(), whole.cell_data.size());
    for (size_t a = 0; a < whole.point_data.size(); ++a) {
      EXPECT_EQ(alone.point_data[a].name, whole.point_data[a].name);
      EXPECT_EQ(alone.point_data[a].values, whole.point_data[a].values) << whole.point_data[a].name;
    }
    for (size_t a = 0; a < whole.cell_data.size(); ++a)
      EXPECT_EQ(alone.cell_data[a].values, whole.cell_data[a].values) << whole.cell_data[a].name;
    expect_same_images(*with_scalars(pm, alone, {"temperature"}),
                       *prepare(TetMesh::from_cells(whole, {"temperature"})), "exodus temperature");
    expect_same_images(*with_scalars(pm_cells, alone, {"pressure"}),
                       *prepare(TetMesh::from_cells(whole, {"pressure"})), "exodus pressure");
  }
}

// `tetcast animate`: a frame per step, each the image `tetcast render`
// makes of that step with the same transfer function and range.
TEST(TimeSeries, AnimateCommand) {
  REQUIRE_PARAVIEW();
  const fs::path out = test::temp_dir("time_series_cli");
  const fs::path tf = out / "tf.txt";
  std::ofstream(tf.string()) << "0 0 0 1 0.2\n128 0 1 0 0.6\n255 1 0 0 1\n";
  const std::string pvd = (pv.dir / "fixed.pvd").string();
  const std::string common = " --size 40x32 --tf '" + tf.string() + "' --scalar f";
  const test::CommandResult r = test::run_cli("animate '" + pvd + "'" + common + " -o '" + (out / "frames").string() +
                                              "' --stats-json '" + (out / "stats.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const json stats = json::parse(file_bytes(out / "stats.json"), nullptr, false);
  ASSERT_TRUE(stats.is_array());
  ASSERT_EQ(stats.size(), 5u);
  const std::vector<double> range = stats[0]["scalar_range"].get<std::vector<double>>();
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.17g,%.17g", range[0], range[1]);
  for (size_t k = 0; k < stats.size(); ++k) {
    EXPECT_EQ(stats[k]["prepared_again"].get<bool>(), k == 0);
    EXPECT_EQ(stats[k]["scalar_range"].get<std::vector<double>>(), range) << "one range for every frame";
    for (const char* key : {"read_s", "update_s", "frame_s"}) EXPECT_GE(stats[k][key].get<double>(), 0) << key;
    const std::string frame = (out / "frames" / ("frame_000" + std::to_string(k) + ".png")).string();
    const std::string single = (out / ("single_" + std::to_string(k) + ".png")).string();
    const test::CommandResult one = test::run_cli("render '" + pvd + "'" + common + " --time-step " + std::to_string(k) +
                                                  " --scalar-range " + buf + " -o '" + single + "'");
    ASSERT_EQ(one.status, 0) << one.output;
    EXPECT_EQ(file_bytes(frame), file_bytes(single)) << "step " << k;
  }
  // A moving mesh is prepared again at every step, and the command says so.
  const test::CommandResult moving = test::run_cli("animate '" + (pv.dir / "moving.pvd").string() +
                                                   "' --size 24 --time-steps 0:6:3 -o '" + (out / "moving").string() + "'");
  ASSERT_EQ(moving.status, 0) << moving.output;
  EXPECT_NE(moving.output.find("prepared again"), std::string::npos) << moving.output;
  EXPECT_TRUE(fs::exists(out / "moving" / "frame_0002.png"));
  // Bad ranges: a clear message, no frames.
  for (const char* bad : {"3:9", "2:1", "a:b", "0:4:0"}) {
    const test::CommandResult e = test::run_cli("animate '" + pvd + "' --time-steps " + bad + " -o '" + (out / "bad").string() + "'");
    EXPECT_NE(e.status, 0) << bad;
    EXPECT_NE(e.output.find("--time-steps"), std::string::npos) << e.output;
    EXPECT_FALSE(fs::exists(out / "bad")) << bad;
  }
}

}  // namespace
}  // namespace tetcast
