// The blend modes against analytic values: a linear field on a box seen
// along z, so that every ray crosses the whole box and the field's
// maximum, minimum and mean along it are known in closed form. A transfer
// function whose red is the normalised scalar and whose attenuation is
// constant makes the pixel's red over its opacity read back the value.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/integrator.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"

namespace tetcast::test {
namespace {

// s = x + 2y + 3z on [0,1]^3: data range [0, 6].
double field(double x, double y, double z) { return x + 2 * y + 3 * z; }

TetMesh linear_box() {
  TetMesh m = rectilinear_mesh(linspace(0, 1, 4), linspace(0, 1, 4), linspace(0, 1, 4));
  m.scalar.resize(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) m.scalar[i] = field(m.x[i], m.y[i], m.z[i]);
  return m;
}

constexpr double kAttenuation = 0.5;

// Red = s / 255 (the scalar over the data range), constant attenuation.
TransferFunction red_ramp() {
  return TransferFunction({{0, 0, 0.25, 0.5, kAttenuation}, {255, 1, 0.25, 0.5, kAttenuation}});
}

RenderOptions box_options(BlendMode mode, Isa isa) {
  RenderOptions o;
  o.camera = axis_camera({0, 0, 1});
  o.camera.width = o.camera.height = 40;
  o.camera.zoom = 1.2;
  o.transfer = red_ramp();
  o.blend = mode;
  o.unit_distance = 1;
  o.isa = isa;
  o.depth_opacity = 0.1;
  return o;
}

struct Expected {
  double value;    // the scalar the pixel shows (maximum, minimum, average)
  double opacity;  // its opacity
};

// Every pixel whose ray crosses the box (away from its rim by a margin)
// against `expect(x, y)`, the value along the ray through (x, y).
template <class Expect>
void check_box(BlendMode mode, Isa isa, Expect&& expect) {
  if (!isa_supported(isa)) GTEST_SKIP() << isa_name(isa) << " is not supported here";
  auto pm = prepare(linear_box());
  const RenderOptions o = box_options(mode, isa);
  const RenderResult r = render(*pm, o);
  // The packet kernels have every mode but additive.
  if (isa != Isa::scalar && mode != BlendMode::additive) EXPECT_EQ(r.stats.isa, std::string(isa_name(isa)));
  const ViewFrame f = make_view_frame(o.camera, pm->bounds);
  int checked = 0;
  double worst = 0;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      const WorldRay ray = f.ray(i + 0.5, j + 0.5);
      const glm::dvec3 p = ray.origin;
      if (p.x < 1e-3 || p.x > 1 - 1e-3 || p.y < 1e-3 || p.y > 1 - 1e-3) continue;
      const float* px = r.image.pixel(i, j);
      const Expected e = expect(p.x, p.y);
      ASSERT_NEAR(px[3], e.opacity, 2e-6) << blend_name(mode) << " pixel " << i << "," << j;
      const double shown = 6 * px[0] / px[3];  // red / opacity, back in data units
      worst = std::max(worst, std::abs(shown - e.value));
      ASSERT_NEAR(shown, e.value, 1e-4) << blend_name(mode) << " pixel " << i << "," << j;
      ++checked;
    }
  EXPECT_GT(checked, 300) << blend_name(mode);
  std::cout << "[blend] " << blend_name(mode) << " (" << isa_name(isa) << "): " << checked
            << " pixels, worst error " << worst << " (data units)\n";
}

const double kOpacity = 1 - std::exp(-kAttenuation);

class BlendBox : public ::testing::TestWithParam<Isa> {};

TEST_P(BlendBox, Maximum) {
  check_box(BlendMode::maximum, GetParam(), [](double x, double y) { return Expected{field(x, y, 1), kOpacity}; });
}

TEST_P(BlendBox, Minimum) {
  check_box(BlendMode::minimum, GetParam(), [](double x, double y) { return Expected{field(x, y, 0), kOpacity}; });
}

TEST_P(BlendBox, Average) {
  check_box(BlendMode::average, GetParam(), [](double x, double y) { return Expected{field(x, y, 0.5), kOpacity}; });
}

// Additive: emission \int (s/6) a dz = a (x + 2y + 1.5) / 6 over the unit
// depth, optical depth a: red / opacity shows the mean again.
TEST_P(BlendBox, Additive) {
  check_box(BlendMode::additive, GetParam(),
            [](double x, double y) { return Expected{field(x, y, 0.5), kAttenuation}; });
}

// Where the depth output lies: maximum at the back face (z = 1), minimum
// at the front (z = 0), against the camera's own window depth of those
// planes.
TEST_P(BlendBox, ExtremeDepth) {
  if (!isa_supported(GetParam())) GTEST_SKIP() << isa_name(GetParam()) << " is not supported here";
  auto pm = prepare(linear_box());
  for (BlendMode mode : {BlendMode::maximum, BlendMode::minimum}) {
    const RenderOptions o = box_options(mode, GetParam());
    const RenderResult r = render(*pm, o);
    const ViewFrame f = make_view_frame(o.camera, pm->bounds);
    ASSERT_EQ(r.depth.size(), size_t(f.width) * f.height);
    const int i = f.width / 2, j = f.height / 2;
    const WorldRay ray = f.ray(i + 0.5, j + 0.5);
    const double z = mode == BlendMode::maximum ? 1 : 0;
    const double t = (z - ray.origin.z) / ray.direction.z;
    const double want = f.window_depth(i + 0.5, j + 0.5, f.screen_z(i + 0.5, j + 0.5, t));
    EXPECT_NEAR(r.depth[size_t(j) * f.width + i], want, 1e-5) << blend_name(mode);
  }
}

std::string isa_label(const ::testing::TestParamInfo<Isa>& info) { return isa_name(info.param); }

INSTANTIATE_TEST_SUITE_P(Isas, BlendBox, ::testing::Values(Isa::scalar, Isa::sse4, Isa::avx2, Isa::avx512),
                         isa_label);

TEST(BlendNames, RoundTrip) {
  for (const char* name : blend_names()) {
    const auto mode = parse_blend(name);
    ASSERT_TRUE(mode) << name;
    EXPECT_STREQ(blend_name(*mode), name);
  }
  EXPECT_FALSE(parse_blend("mip"));
  EXPECT_EQ(blend_names().size(), 6u);
}

}  // namespace
}  // namespace tetcast::test
