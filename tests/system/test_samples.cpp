// Every file of the samples folder (../shared/data/samples: real files
// written by VTK, ParaView, Exodus and PLOT3D tools) does what its README
// row says: it renders through the command line with no option but the
// output, giving an image that shows the data (neither empty nor an opaque
// square), or it is refused with a message that names the file and says
// there are no 3D cells.
#include <cmath>
#include <filesystem>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace tetcast {
namespace {

struct Sample {
  const char* file;
  const char* q_file;  // PLOT3D solution, or null
  bool renders;        // else: refused, no 3D cells
};

constexpr Sample kSamples[] = {
    {"Hexahedron.vtu", nullptr, true},
    {"TriQuadraticHexahedron.vtu", nullptr, true},
    {"QuadraticTetra.vtu", nullptr, true},
    {"QuadraticWedge.vtu", nullptr, true},
    {"QuadraticPyramid.vtu", nullptr, true},
    {"Wedge.vtu", nullptr, true},
    {"CylinderQuadratic.vtk", nullptr, true},
    {"StructuredGrid.vts", nullptr, true},
    {"cth.vtr", nullptr, true},
    {"hydrogen.vti", nullptr, true},
    {"ironProt.vtk", nullptr, true},
    {"box-noglom.ex2", nullptr, true},
    {"biplane_rms_pressure_bs.exo", nullptr, true},
    {"multi-bin.xyz", "multi-bin.q", true},
    {"coarseGrid.e", nullptr, false},
    {"ex-blow_5.vtm", nullptr, false},
};

void PrintTo(const Sample& s, std::ostream* os) { *os << s.file; }

// Mean opacity over the pixels the volume covers, and how many it covers.
struct Coverage {
  double mean_alpha = 0;
  size_t covered = 0, pixels = 0;
  double colour_spread = 0;  // largest channel range over covered pixels
};

Coverage read_coverage(const std::string& png) {
  auto in = OIIO::ImageInput::open(png);
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  std::vector<float> px(size_t(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, -1, OIIO::TypeDesc::FLOAT, px.data());
  Coverage c;
  c.pixels = size_t(spec.width) * spec.height;
  double lo[3] = {1, 1, 1}, hi[3] = {0, 0, 0};
  for (size_t p = 0; p < c.pixels; ++p) {
    const float* v = &px[p * spec.nchannels];
    const float a = spec.nchannels == 4 ? v[3] : 1;
    if (a <= 0.004f) continue;
    ++c.covered;
    c.mean_alpha += a;
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], double(v[k])), hi[k] = std::max(hi[k], double(v[k]));
  }
  if (c.covered) c.mean_alpha /= double(c.covered);
  for (int k = 0; k < 3; ++k) c.colour_spread = std::max(c.colour_spread, hi[k] - lo[k]);
  return c;
}

class Samples : public testing::TestWithParam<Sample> {};

TEST_P(Samples, DoWhatTheirReadmeRowSays) {
  const Sample& s = GetParam();
  const std::string rel = std::string("samples/") + s.file;
  TETCAST_REQUIRE_DATA(rel);
  const std::string path = (test::data_dir() / rel).string();
  const auto dir = test::temp_dir("samples");
  const std::string png = (dir / (std::string(s.file) + ".png")).string();
  std::string args = "render '" + path + "' -o '" + png + "' --size 96";
  if (s.q_file) args += " --q '" + (test::data_dir() / "samples" / s.q_file).string() + "'";
  const test::CommandResult r = test::run_cli(args);
  if (!s.renders) {
    EXPECT_NE(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(s.file), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("no 3D cells"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(png));
    return;
  }
  ASSERT_EQ(r.status, 0) << r.output;
  const Coverage c = read_coverage(png);
  std::cout << "[samples] " << s.file << ": covers " << c.covered << " of " << c.pixels << " pixels, mean alpha "
            << c.mean_alpha << ", colour spread " << c.colour_spread << "\n";
  EXPECT_GT(c.covered, c.pixels / 50) << "the volume hardly shows";
  EXPECT_GT(c.mean_alpha, 0.03) << "invisible";
  EXPECT_LT(c.mean_alpha, 0.97) << "an opaque block";
  EXPECT_GT(c.colour_spread, 0.05) << "one colour";
  const test::CommandResult info = test::run_cli("info '" + path + "'" + (s.q_file ? " --q '" + (test::data_dir() / "samples" / s.q_file).string() + "'" : std::string()));
  EXPECT_EQ(info.status, 0) << info.output;
}

INSTANTIATE_TEST_SUITE_P(All, Samples, testing::ValuesIn(kSamples), [](const auto& info) {
  std::string name = info.param.file;
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
});

}  // namespace
}  // namespace tetcast
