// A first image that shows something: the built-in colour maps against
// ParaView's own presets, ParaView colour-map JSON, the automatic opacity
// (neither invisible nor opaque on real data), the default unit distance,
// and what `tetcast info` reports about a mesh of general cells.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <OpenImageIO/imageio.h>

#include "tetcast/tetcast.hpp"
#include "test_util.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tetcast;
using nlohmann::json;

fs::path scratch() { return test::temp_dir("first_image"); }

fs::path write_file(const std::string& name, const std::string& text) {
  const fs::path path = scratch() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

// The JSON `info` printed, after any warnings on stderr.
json info_json(const std::string& output) {
  size_t start = output.compare(0, 2, "{\n") == 0 ? 0 : output.find("\n{\n");
  if (start == std::string::npos) start = 0;
  return json::parse(output.substr(start));
}

// Runs a command and returns what it printed (empty when it failed).
std::string command_output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  return pclose(pipe) == 0 ? out : std::string();
}

const char* kParaViewPython = "/usr/bin/python3";

// ParaView's presets, as the installed ParaView has them, or null.
const json* paraview_presets() {
  static json presets = [] {
    const fs::path script = write_file("presets.py",
        "import json, sys\n"
        "from paraview.modules.vtkRemotingViews import vtkSMTransferFunctionPresets\n"
        "p = vtkSMTransferFunctionPresets.GetInstance()\n"
        "names = sys.argv[1:]\n"
        "out = {}\n"
        "for k in range(p.GetNumberOfPresets()):\n"
        "    if p.GetPresetName(k) in names: out[p.GetPresetName(k)] = json.loads(p.GetPresetAsString(k))\n"
        "print(json.dumps(out))\n");
    std::string args;
    for (const std::string& n : builtin_colormap_names()) args += " '" + n + "'";
    const std::string text =
        command_output(std::string(kParaViewPython) + " " + quote(script) + args + " 2>/dev/null");
    const size_t start = text.rfind("\n{");
    try {
      return json::parse(start == std::string::npos ? text : text.substr(start + 1));
    } catch (const json::exception&) {
      return json();
    }
  }();
  return presets.is_object() && !presets.empty() ? &presets : nullptr;
}

void expect_color(const std::array<double, 3>& got, double r, double g, double b, double tol,
                  const std::string& what) {
  EXPECT_NEAR(got[0], r, tol) << what;
  EXPECT_NEAR(got[1], g, tol) << what;
  EXPECT_NEAR(got[2], b, tol) << what;
}

// ------------------------------------------------------------ colour maps
TEST(ColorMaps, KnownValuesAtTheirEnds) {
  // Values as published (matplotlib's tables, ParaView's presets).
  const ColorMap viridis = builtin_colormap("viridis");
  expect_color(viridis.color_at(viridis.colors.front().x), 0.267004, 0.004874, 0.329415, 1e-6, "viridis 0");
  expect_color(viridis.color_at(viridis.colors.back().x), 0.993248, 0.906157, 0.143936, 1e-6, "viridis 1");
  const ColorMap inferno = builtin_colormap("Inferno (matplotlib)");
  expect_color(inferno.color_at(0), 0.001462, 0.000466, 0.013866, 1e-6, "inferno 0");
  expect_color(inferno.color_at(1), 0.988362, 0.998364, 0.644924, 1e-6, "inferno 1");
  const ColorMap cool = builtin_colormap("COOL TO WARM");
  expect_color(cool.color_at(0), 0.23137254902, 0.298039215686, 0.752941176471, 1e-6, "cool 0");
  expect_color(cool.color_at(0.5), 0.865, 0.865, 0.865, 1e-3, "cool 0.5");
  expect_color(cool.color_at(1), 0.705882352941, 0.0156862745098, 0.149019607843, 1e-6, "cool 1");
  const ColorMap jet = builtin_colormap("jet");
  expect_color(jet.color_at(-1), 0, 0, 0.5625, 1e-9, "jet -1");
  expect_color(jet.color_at(0.238095), 1, 1, 0, 1e-6, "jet yellow");
  expect_color(builtin_colormap("blackbody").color_at(0.4), 0.901960784314, 0, 0, 1e-9, "blackbody red");
  expect_color(builtin_colormap("gray").color_at(0.25), 0.25, 0.25, 0.25, 1e-12, "gray");
  expect_color(builtin_colormap("rainbow").color_at(0), 0.02, 0.3813, 0.9981, 1e-9, "rainbow 0");
  EXPECT_EQ(builtin_colormap_names().size(), 7u);
}

TEST(ColorMaps, UnknownNameListsTheKnownOnes) {
  try {
    builtin_colormap("plasma");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("plasma"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("viridis"), std::string::npos);
  }
}

// Every control point of ParaView's own preset: the full maps exactly,
// viridis and inferno (every 8th of 256 kept) to within 0.01 in between.
TEST(ColorMaps, MatchParaViewPresetsAtTheirControlPoints) {
  const json* presets = paraview_presets();
  if (!presets) GTEST_SKIP() << "ParaView's python (" << kParaViewPython << ") is not available";
  for (const std::string& name : builtin_colormap_names()) {
    ASSERT_TRUE(presets->contains(name)) << name;
    const ColorMap ours = builtin_colormap(name);
    const std::vector<double> rgb = (*presets)[name]["RGBPoints"].get<std::vector<double>>();
    const bool subsampled = rgb.size() / 4 > ours.colors.size();
    EXPECT_EQ(subsampled, name.find("matplotlib") != std::string::npos) << name;
    for (size_t i = 0; i < rgb.size(); i += 4)
      expect_color(ours.color_at(rgb[i]), rgb[i + 1], rgb[i + 2], rgb[i + 3], subsampled ? 0.01 : 1e-5,
                   name + " point " + std::to_string(i / 4));
  }
}

// Between the points of "Cool to Warm", the Diverging (Msh) interpolation
// as VTK's own colour transfer function computes it.
TEST(ColorMaps, DivergingInterpolationMatchesVtk) {
  const fs::path script = write_file("diverging.py",
      "from vtkmodules.vtkRenderingCore import vtkColorTransferFunction\n"
      "f = vtkColorTransferFunction()\n"
      "f.SetColorSpaceToDiverging()\n"
      "f.AddRGBPoint(0, 0.23137254902, 0.298039215686, 0.752941176471)\n"
      "f.AddRGBPoint(0.5, 0.865, 0.865, 0.865)\n"
      "f.AddRGBPoint(1, 0.705882352941, 0.0156862745098, 0.149019607843)\n"
      "for k in range(41):\n"
      "    print('%.17g %.17g %.17g' % f.GetColor(k / 40))\n");
  const std::string text = command_output(std::string(kParaViewPython) + " " + quote(script) + " 2>/dev/null");
  if (text.empty()) GTEST_SKIP() << "VTK's python modules are not available";
  const ColorMap cool = builtin_colormap("cool-to-warm");
  std::istringstream in(text);
  for (int k = 0; k <= 40; ++k) {
    std::array<double, 3> vtk{};
    ASSERT_TRUE(in >> vtk[0] >> vtk[1] >> vtk[2]) << k;
    expect_color(cool.color_at(k / 40.0), vtk[0], vtk[1], vtk[2], 2e-3, "x = " + std::to_string(k / 40.0));
  }
  // The transfer function made from it follows the curve to within 1/256.
  ColorMap map = cool;
  map.opacity = {{0, 0.2}, {1, 0.2}};
  const TransferFunction tf = TransferFunction::from_colormap(map);
  for (int k = 0; k <= 40; ++k) {
    const ColorAttenuation v = tf.at(255.0 * k / 40);
    const std::array<double, 3> c = cool.color_at(k / 40.0);
    expect_color({v.r, v.g, v.b}, c[0], c[1], c[2], 1.5 / 256, "tf at " + std::to_string(k));
    EXPECT_NEAR(v.a, -std::log(0.8), 1e-12);
  }
}

// ------------------------------------------------------------------ JSON
// A preset in data units ([10, 30]), as ParaView exports it.
const char* kPresetJson = R"([
  {
    "ColorSpace" : "RGB",
    "Name" : "test map",
    "RGBPoints" : [ 10, 0, 0, 1,   20, 0, 1, 0,   30, 1, 0, 0 ],
    "Points" : [ 10, 0, 0.5, 0,   30, 0.5, 0.5, 0 ]
  },
  { "Name" : "second", "RGBPoints" : [ 0, 1, 1, 1, 1, 1, 1, 1 ] }
])";

TEST(ColorMapJson, GivesThePointsOfTheFile) {
  const fs::path path = write_file("preset.json", kPresetJson);
  EXPECT_TRUE(is_json_file(path.string()));
  const ColorMap map = load_colormap_json(path.string());
  EXPECT_EQ(map.name, "test map");  // the first preset of the array
  ASSERT_EQ(map.colors.size(), 3u);
  expect_color(map.color_at(20), 0, 1, 0, 0, "x = 20");
  expect_color(map.color_at(15), 0, 0.5, 0.5, 1e-12, "x = 15");
  EXPECT_NEAR(map.opacity_at(20), 0.25, 1e-12);

  // The same file as --tf: the colour range becomes [0,255]; opacity o per
  // unit distance becomes attenuation -ln(1 - o).
  const TransferFunction tf = TransferFunction::load(path.string());
  auto at = [&](double s) { return tf.at(s); };
  EXPECT_NEAR(at(0).b, 1, 1e-12);
  EXPECT_NEAR(at(0).a, 0, 1e-12);
  EXPECT_NEAR(at(127.5).g, 1, 1e-12);
  EXPECT_NEAR(at(127.5).a, -std::log(1 - 0.25), 1e-3);
  EXPECT_NEAR(at(255).r, 1, 1e-12);
  EXPECT_NEAR(at(255).a, -std::log(0.5), 1e-12);
  for (int k = 0; k <= 50; ++k) {  // the attenuation curve is followed closely
    const double s = 255.0 * k / 50, o = 0.5 * k / 50;
    EXPECT_NEAR(std::exp(-at(s).a), 1 - o, 1.0 / 256) << s;
  }
}

TEST(ColorMapJson, MidpointAndSharpnessShapeTheOpacityAsParaView) {
  const ColorMap map = parse_colormap_json(
      R"({"RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1], "Points": [0, 0, 0.25, 0, 1, 1, 0.5, 0]})", "<test>");
  EXPECT_NEAR(map.opacity_at(0.25), 0.5, 1e-12);   // the midpoint reaches half the change
  EXPECT_NEAR(map.opacity_at(0.125), 0.25, 1e-12);
  const ColorMap step = parse_colormap_json(
      R"({"RGBPoints": [0, 0, 0, 0, 1, 1, 1, 1], "Points": [0, 0, 0.5, 1, 1, 1, 0.5, 0]})", "<test>");
  EXPECT_EQ(step.opacity_at(0.49), 0);  // sharpness 1: a step at the midpoint
  EXPECT_EQ(step.opacity_at(0.51), 1);
}

TEST(ColorMapJson, BadFilesAreRefusedWithTheFileAndTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 0", "not valid JSON"},
      {"[]", "no colour map"},
      {"[{\"Name\": \"x\"}]", "RGBPoints"},
      {"[{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 0]}]", "not a multiple of 4"},
      {"[{\"RGBPoints\": [0, 0, \"a\", 1, 1, 1, 0, 0]}]", "is not a number"},
      {"[{\"RGBPoints\": [0, 0, 0, 2, 1, 1, 0, 0]}]", "outside [0,1]"},
      {"[{\"RGBPoints\": [1, 0, 0, 1, 0, 1, 0, 0]}]", "below the previous"},
      {"[{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 0, 0], \"ColorSpace\": \"XYZ\"}]", "ColorSpace"},
      {"[{\"RGBPoints\": [0, 0, 0, 1, 1, 1, 0, 0], \"Points\": [0, 1.5, 0.5, 0]}]", "opacity"},
      {"[{\"RGBPoints\": {\"x\": 1}}]", "not an array"},
      {"[3]", "JSON object"},
      {"[{\"RGBPoints\": [1e999, 0, 0, 0, 1, 1, 1, 1]}]", "not valid JSON"},
  };
  int k = 0;
  for (const auto& [text, phrase] : cases) {
    const fs::path path = write_file("bad" + std::to_string(k++) + ".json", text);
    try {
      TransferFunction::load(path.string());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path.string()), std::string::npos) << what;
      EXPECT_NE(what.find(phrase), std::string::npos) << phrase << " / " << what;
    }
  }
}

TEST(ColorMapJson, CommandLineRefusesBadJsonAndWritesNothing) {
  const fs::path bad = write_file("cli_bad.json", "[{\"RGBPoints\": [0, 0, 0, 1, 1]");
  const fs::path out = scratch() / "never.png";
  const test::CommandResult r = test::run_cli("render --demo --size 16 --tf " + quote(bad) + " -o " + quote(out));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cli_bad.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not valid JSON"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  const test::CommandResult both = test::run_cli("render --demo --size 16 --tf " + quote(bad) +
                                                 " --colormap jet -o " + quote(out));
  EXPECT_EQ(both.status, 1);
  const test::CommandResult unknown = test::run_cli("render --demo --size 16 --colormap nope -o " + quote(out));
  EXPECT_EQ(unknown.status, 1);
  EXPECT_NE(unknown.output.find("nope"), std::string::npos) << unknown.output;
  EXPECT_FALSE(fs::exists(out));
}

// ------------------------------------------------------- automatic ramp
TEST(AutoTransferFunction, TransparentWhereTheMassIsOpaqueInTheTails) {
  // 90 % of the values at 0 (a background), the rest spread over (0, 1].
  std::vector<double> values(9000, 0.0);
  for (int i = 1; i <= 1000; ++i) values.push_back(i / 1000.0);
  const TransferFunction tf = auto_transfer_function(values, 0, 1, builtin_colormap("gray"), 20);
  EXPECT_LT(tf.at(0).a, 0.05 * tf.at(200).a);
  EXPECT_GT(tf.at(200).a, 0);
  EXPECT_NEAR(tf.at(255).r, 1, 1e-9);  // gray: the top is white
  EXPECT_NEAR(tf.at(0).r, 0, 1e-9);
  // The mean optical depth over the values is about 1.5 / path_units per unit distance.
  double mean = 0;
  for (double v : values) mean += tf.at(255 * v).a / values.size();
  EXPECT_GT(mean * 20, 0.5);
  EXPECT_LT(mean * 20, 3);
}

// The 130 histogram points are thinned to at most 32 (docs/formats.md):
// the thinned function must still follow the documented opacity formula,
// evaluated here bin by bin.
TEST(AutoTransferFunction, ThinnedToThirtyTwoPointsThatFollowTheHistogram) {
  std::mt19937 rng(7);
  std::normal_distribution<double> bulk(0.3, 0.08), tail(0.75, 0.05);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<double> values;
  for (int i = 0; i < 20000; ++i) values.push_back(std::clamp(unit(rng) < 0.8 ? bulk(rng) : tail(rng), 0.0, 1.0));
  const double path_units = 10;
  const ColorMap gray = builtin_colormap("gray");
  const TransferFunction tf = auto_transfer_function(values, 0, 1, gray, path_units);
  EXPECT_LE(tf.points().size(), 32u);
  EXPECT_GE(tf.points().size(), 8u);  // a two-bump histogram needs more than a few lines

  // The formula: counts in 128 bins, smoothed [1 2 1], w = max(0.03, 1 - sqrt(m / m_max)),
  // attenuation 1.5 w / (mean w * path_units), capped at 4.
  constexpr int kBins = 128;
  std::vector<double> count(kBins), mass(kBins), weight(kBins);
  for (double v : values) count[std::min(int(v * kBins), kBins - 1)] += 1;
  for (int i = 0; i < kBins; ++i)
    mass[i] = (2 * count[i] + count[std::max(i - 1, 0)] + count[std::min(i + 1, kBins - 1)]) / 4;
  const double peak = *std::max_element(mass.begin(), mass.end());
  double mean = 0;
  for (int i = 0; i < kBins; ++i) {
    weight[i] = std::max(0.03, 1 - std::sqrt(mass[i] / peak));
    mean += weight[i] * count[i] / double(values.size());
  }
  double full = 0, worst = 0;
  for (int i = 0; i < kBins; ++i) full = std::max(full, std::min(4.0, 1.5 * weight[i] / (mean * path_units)));
  for (int i = 0; i < kBins; ++i) {
    const double s = 255.0 * (i + 0.5) / kBins;
    const double expected = std::min(4.0, 1.5 * weight[i] / (mean * path_units));
    worst = std::max(worst, std::abs(tf.at(s).a - expected) / full);
  }
  std::cout << "[thinned] " << tf.points().size() << " points, attenuation within " << worst << " of the largest\n";
  EXPECT_LT(worst, 0.05) << "attenuation off the histogram's by this fraction of its largest";
}

TEST(AutoTransferFunction, ConstantAndEmptyInputGiveAValidFunction) {
  const std::vector<double> constant(100, 3.0);
  EXPECT_GE(auto_transfer_function(constant, 3, 3, builtin_colormap("jet"), 10).points().size(), 2u);
  EXPECT_GE(auto_transfer_function({}, 0, 1, builtin_colormap("jet"), 10).points().size(), 2u);
}

TEST(DefaultUnitDistance, DiagonalOverCubeRootOfCells) {
  Bounds b;
  b.hi[0] = 3, b.hi[1] = 4, b.hi[2] = 12;  // diagonal 13
  EXPECT_DOUBLE_EQ(default_unit_distance(b, 1000), 1.3);
  EXPECT_DOUBLE_EQ(default_unit_distance(b, 0), 13);
  EXPECT_DOUBLE_EQ(default_unit_distance(Bounds{}, 10), 1);
}

// Premultiplied float RGBA of an EXR.
std::vector<float> read_exr(const fs::path& path, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return {};
  w = in->spec().width, h = in->spec().height;
  std::vector<float> px(size_t(w) * h * 4);
  in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data());
  return px;
}

// The first image of a dataset with no transfer function given: something
// is there, it is neither invisible nor opaque, and it has more than one colour.
void expect_informative_first_image(const std::string& mesh_args, const std::string& name) {
  const fs::path out = scratch() / (name + ".exr"), stats = scratch() / (name + ".json");
  const test::CommandResult r = test::run_cli("render " + mesh_args + " --size 96 --threads 2 -o " + quote(out) +
                                              " --stats-json " + quote(stats));
  ASSERT_EQ(r.status, 0) << r.output;
  int w = 0, h = 0;
  const std::vector<float> px = read_exr(out, w, h);
  ASSERT_EQ(size_t(w) * h * 4, px.size());
  double alpha_sum = 0, lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};
  size_t active = 0;
  for (size_t p = 0; p < px.size(); p += 4) {
    const float a = px[p + 3];
    if (a <= 1e-4f) continue;
    ++active;
    alpha_sum += a;
    if (a > 0.05f)
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], double(px[p + c] / a));
        hi[c] = std::max(hi[c], double(px[p + c] / a));
      }
  }
  ASSERT_GT(active, size_t(w) * h / 20) << name << ": almost nothing visible";
  const double mean_alpha = alpha_sum / active;
  EXPECT_GT(mean_alpha, 0.05) << name << ": nearly invisible";
  EXPECT_LT(mean_alpha, 0.95) << name << ": nearly opaque";
  double spread = 0;
  for (int c = 0; c < 3; ++c) spread = std::max(spread, hi[c] - lo[c]);
  EXPECT_GT(spread, 0.15) << name << ": one colour";
  // The stats name the unit distance used: the mesh's default.
  std::ifstream in(stats);
  const json s = json::parse(in);
  EXPECT_GT(s.at("unit_distance").get<double>(), 0);
}

TEST(FirstImage, BluntFinWithTheAutomaticTransferFunction) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  const fs::path d = test::data_dir() / "bluntfin";
  expect_informative_first_image(quote(d / "bluntfinxyz.bin") + " --q " + quote(d / "bluntfinq.bin"), "bluntfin");
}

TEST(FirstImage, SpxWithTheAutomaticTransferFunction) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  expect_informative_first_image(quote(test::data_dir() / "spx" / "spx.vtk"), "spx");
  expect_informative_first_image(quote(test::data_dir() / "spx" / "spx.vtk") + " --colormap viridis", "spx_viridis");
}

TEST(FirstImage, DefaultUnitDistanceIsParaViewsRule) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  const fs::path spx = test::data_dir() / "spx" / "spx.vtk";
  const test::CommandResult r = test::run_cli("info " + quote(spx));
  ASSERT_EQ(r.status, 0) << r.output;
  const json info = info_json(r.output);
  // Bounds and cell count from the data README: 12936 tets in
  // [-2.970, 2.970] x [-3.473, 3.473] x [-4.6975, 4.6975].
  const double diagonal = std::sqrt(4 * (2.96967 * 2.96967 + 3.47329 * 3.47329 + 4.6975 * 4.6975));
  EXPECT_NEAR(info.at("default_unit_distance").get<double>(), diagonal / std::cbrt(12936.0), 1e-4);
  // A given --unit-distance is what the stats report.
  const fs::path stats = scratch() / "ud.json";
  ASSERT_EQ(test::run_cli("render " + quote(spx) + " --size 16 --unit-distance 0.25 -o " +
                          quote(scratch() / "ud.png") + " --stats-json " + quote(stats)).status, 0);
  std::ifstream in(stats);
  EXPECT_DOUBLE_EQ(json::parse(in).at("unit_distance").get<double>(), 0.25);
}

// ------------------------------------------------------------------ info
// A legacy VTK file of a CellMesh: two hexahedra, a wedge and a vertex,
// a point vector and a cell scalar.
CellMesh general_cells() {
  CellMesh m;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 4; ++i) m.add_point(i, j, k);
  auto id = [](int i, int j, int k) { return uint32_t(i + 4 * (j + 2 * k)); };
  for (int i = 0; i < 2; ++i) {
    const uint32_t hex[8] = {id(i, 0, 0), id(i + 1, 0, 0), id(i + 1, 1, 0), id(i, 1, 0),
                             id(i, 0, 1), id(i + 1, 0, 1), id(i + 1, 1, 1), id(i, 1, 1)};
    m.add_cell(kHexahedron, hex);
  }
  const uint32_t wedge[6] = {id(2, 0, 0), id(3, 0, 0), id(2, 1, 0), id(2, 0, 1), id(3, 0, 1), id(2, 1, 1)};
  m.add_cell(kWedge, wedge);
  const uint32_t vertex[1] = {id(3, 1, 1)};
  m.add_cell(kVertex, vertex);
  DataArray velocity{"velocity", 3, {}};
  for (size_t p = 0; p < m.point_count(); ++p) velocity.values.insert(velocity.values.end(), {m.x[p], 2 * m.y[p], 0});
  m.point_data.push_back(velocity);
  m.cell_data.push_back({"pressure", 1, {1, 2, 3, 4}});
  return m;
}

std::string legacy_vtk(const CellMesh& m) {
  std::ostringstream s;
  s << "# vtk DataFile Version 4.2\ngeneral cells\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " << m.point_count()
    << " double\n";
  for (size_t p = 0; p < m.point_count(); ++p) s << m.x[p] << " " << m.y[p] << " " << m.z[p] << "\n";
  s << "CELLS " << m.cell_count() << " " << m.cell_count() + m.connectivity.size() << "\n";
  for (size_t c = 0; c < m.cell_count(); ++c) {
    s << m.offsets[c + 1] - m.offsets[c];
    for (uint64_t k = m.offsets[c]; k < m.offsets[c + 1]; ++k) s << " " << m.connectivity[k];
    s << "\n";
  }
  s << "CELL_TYPES " << m.cell_count() << "\n";
  for (uint8_t t : m.types) s << int(t) << "\n";
  s << "POINT_DATA " << m.point_count() << "\nVECTORS velocity double\n";
  for (double v : m.point_data[0].values) s << v << "\n";
  s << "CELL_DATA " << m.cell_count() << "\nSCALARS pressure double 1\nLOOKUP_TABLE default\n";
  for (double v : m.cell_data[0].values) s << v << "\n";
  return s.str();
}

TEST(Info, ListsCellTypesArraysAndTheChosenScalar) {
  const CellMesh cells = general_cells();
  const fs::path path = write_file("general.vtk", legacy_vtk(cells));
  test::CommandResult r = test::run_cli("info " + quote(path) + " --scalar pressure");
  if (r.status != 0 && r.output.find("only tetrahedra") != std::string::npos)
    GTEST_SKIP() << "the legacy VTK reader of this build reads only tetrahedra";
  ASSERT_EQ(r.status, 0) << r.output;
  json info = info_json(r.output);
  // The old keys stay.
  for (const char* key : {"points", "tets", "triangles", "bbox", "scalar_range", "memory_bytes"})
    EXPECT_TRUE(info.contains(key)) << key;
  EXPECT_EQ(info["cells"], 4);
  std::map<std::string, int> types;
  for (const json& t : info["cell_types"]) types[t["name"]] = t["count"];
  EXPECT_EQ(types, (std::map<std::string, int>{{"hexahedron", 2}, {"wedge", 1}, {"vertex", 1}}));
  EXPECT_EQ(info["skipped_cells"], 1);
  EXPECT_EQ(info["points"], 16);
  ASSERT_EQ(info["arrays"].size(), 2u);
  EXPECT_EQ(info["arrays"][0]["name"], "velocity");
  EXPECT_EQ(info["arrays"][0]["association"], "point");
  EXPECT_EQ(info["arrays"][0]["components"], 3);
  EXPECT_NEAR(info["arrays"][0]["range"][1].get<double>(), std::sqrt(9.0 + 4.0), 1e-7);  // magnitude
  EXPECT_EQ(info["arrays"][1]["name"], "pressure");
  EXPECT_EQ(info["arrays"][1]["association"], "cell");
  EXPECT_EQ(info["arrays"][1]["range"], json::array({1, 3 + 1}));
  EXPECT_EQ(info["scalar"]["name"], "pressure");
  EXPECT_EQ(info["scalar"]["association"], "cell");
  EXPECT_EQ(info["scalar"]["cell_data"], "exact");
  EXPECT_EQ(info["time_steps"]["count"], 0);
  EXPECT_GT(info["mean_cell_size"].get<double>(), 0.5);
  EXPECT_GT(info["default_unit_distance"].get<double>(), 0);

  r = test::run_cli("info " + quote(path) + " --scalar velocity:y --cell-data average");
  ASSERT_EQ(r.status, 0) << r.output;
  info = info_json(r.output);
  EXPECT_EQ(info["scalar"]["component"], "y");
  EXPECT_EQ(info["scalar"]["association"], "point");
  EXPECT_EQ(info["scalar_range"], json::array({0, 2}));
}

TEST(Info, WorksOnAFileWithNoArrays) {
  CellMesh cells = general_cells();
  std::string text = legacy_vtk(cells);
  text.resize(text.find("POINT_DATA"));
  const fs::path path = write_file("no_arrays.vtk", text);
  const test::CommandResult r = test::run_cli("info " + quote(path));
  if (r.status != 0 && r.output.find("only tetrahedra") != std::string::npos)
    GTEST_SKIP() << "the legacy VTK reader of this build reads only tetrahedra";
  ASSERT_EQ(r.status, 0) << r.output;
  const json info = info_json(r.output);
  EXPECT_TRUE(info["arrays"].empty());
  EXPECT_TRUE(info["scalar"]["name"].is_null());
  EXPECT_EQ(info["cells"], 4);
}

// A PLOT3D grid of 3 x 2 x 2 points written here: hexahedra read through
// the reader registry, listed by type.
TEST(Info, StructuredHexahedraFromPlot3d) {
  const int ni = 3, nj = 2, nk = 2, n = ni * nj * nk;
  std::string bytes;
  auto put = [&](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
  for (int32_t d : {ni, nj, nk}) put(d);
  for (int axis = 0; axis < 3; ++axis)
    for (int k = 0; k < nk; ++k)
      for (int j = 0; j < nj; ++j)
        for (int i = 0; i < ni; ++i) put(float(axis == 0 ? i : axis == 1 ? j : k));
  const fs::path path = write_file("grid.xyz", bytes);
  const test::CommandResult r = test::run_cli("info " + quote(path));
  ASSERT_EQ(r.status, 0) << r.output;
  const json info = info_json(r.output);
  ASSERT_EQ(info["cell_types"].size(), 1u);
  EXPECT_EQ(info["cell_types"][0]["name"], "hexahedron");
  EXPECT_EQ(info["cell_types"][0]["type"], 12);
  EXPECT_EQ(info["cell_types"][0]["count"], (ni - 1) * (nj - 1) * (nk - 1));
  EXPECT_EQ(info["tets"], 5 * (ni - 1) * (nj - 1) * (nk - 1));
  EXPECT_EQ(info["points"], n);
  EXPECT_TRUE(info["warnings"].is_array());
  // Unit cubes: the mean cell size is 1; the unit distance sqrt(4+1+1)/cbrt(2).
  EXPECT_NEAR(info["mean_cell_size"].get<double>(), 1, 1e-9);
  EXPECT_NEAR(info["default_unit_distance"].get<double>(), std::sqrt(6.0) / std::cbrt(2.0), 1e-6);

  // No time steps in the file: --time-step is reported as ignored.
  const test::CommandResult t = test::run_cli("info " + quote(path) + " --time-step 2");
  ASSERT_EQ(t.status, 0) << t.output;
  EXPECT_NE(t.output.find("no time steps"), std::string::npos) << t.output;
  EXPECT_EQ(info_json(t.output)["time_steps"]["count"], 0);
}

}  // namespace
