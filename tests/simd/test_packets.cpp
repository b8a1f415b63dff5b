// The packet kernels (simd/), for every instruction set this CPU has:
// the packet point-in-triangle test lane for lane against the scalar test,
// and whole images against the scalar path and the brute-force reference
// within 1/1000 per channel, no pixel lost, on the meshes and views of the
// walk tests (non-convex, disconnected, axis-aligned and snapped views).
#include <algorithm>
#include <array>
#include <fstream>
#include <limits>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "reference/brute_force.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "simd/edge_function.hpp"
#include "simd/packet_kernels.hpp"
#include "integration/integrator.hpp"
#include "render/ray_params.hpp"
#include "traversal/packet_walk.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast::test {
namespace {

constexpr double kPacketTolerance = 1e-3;

class PacketTest : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (!isa_supported(GetParam())) GTEST_SKIP() << isa_name(GetParam()) << " not on this CPU";
  }
  const simd::PacketKernels& kernels() const { return *simd::packet_kernels(GetParam()); }
};

std::string param_name(const ::testing::TestParamInfo<Isa>& info) { return isa_name(info.param); }

// ---- The point-in-triangle test -------------------------------------------

// Points on a grid of step 1/2, numbered in a shuffled order (so the
// canonical edge direction varies), and both triangles of every cell with
// front-facing (negative) orientation: the cells tile the square, so every
// query point in it belongs to exactly one triangle. All coordinates are
// small dyadic numbers, so float and double edge values are both exact and
// the packet test must agree with the scalar one bit for bit.
struct GridTriangles {
  std::vector<double> x, y;
  std::vector<float> xf, yf;
  std::vector<std::array<uint32_t, 3>> tris;
};

GridTriangles grid_triangles(int n, uint32_t seed) {
  GridTriangles g;
  std::vector<uint32_t> id((n + 1) * (n + 1));
  for (uint32_t k = 0; k < id.size(); ++k) id[k] = k;
  std::shuffle(id.begin(), id.end(), std::mt19937(seed));
  g.x.resize(id.size());
  g.y.resize(id.size());
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      g.x[id[j * (n + 1) + i]] = 1 + 0.5 * i;
      g.y[id[j * (n + 1) + i]] = 1 + 0.5 * j;
    }
  g.xf.assign(g.x.begin(), g.x.end());
  g.yf.assign(g.y.begin(), g.y.end());
  auto at = [&](int i, int j) { return id[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      // Screen Y grows downwards: (a, c, b) below has negative edge values inside.
      uint32_t a = at(i, j), b = at(i + 1, j), c = at(i, j + 1), d = at(i + 1, j + 1);
      if ((i + j) % 2) {
        g.tris.push_back({a, c, b});
        g.tris.push_back({b, c, d});
      } else {
        g.tris.push_back({a, d, b});
        g.tris.push_back({a, c, d});
      }
    }
  return g;
}

TEST_P(PacketTest, PointInTriangleAgreesLaneForLane) {
  const int n = 8;
  GridTriangles g = grid_triangles(n, 7);
  // Query points every 1/8 (vertices, edges, diagonals, interiors), and
  // random ones on a 1/64 lattice.
  std::vector<float> px, py;
  for (int j = 0; j <= 8 * n / 2; ++j)
    for (int i = 0; i <= 8 * n / 2; ++i) {
      px.push_back(1 + 0.125f * i);
      py.push_back(1 + 0.125f * j);
    }
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> lattice(0, 64 * n / 2);
  for (int k = 0; k < 4000; ++k) {
    px.push_back(1 + lattice(rng) / 64.0f);
    py.push_back(1 + lattice(rng) / 64.0f);
  }
  const std::vector<float> zeros(g.x.size(), 0.0f);
  const simd::ScreenF sp{g.xf.data(), g.yf.data(), zeros.data(), zeros.data()};
  std::vector<int> claims(px.size(), 0);
  uint64_t on_edges = 0;
  for (const auto& t : g.tris) {
    std::vector<uint8_t> inside(px.size());
    kernels().points_in_triangle(sp, t[0], t[1], t[2], px.data(), py.data(), uint32_t(px.size()), inside.data());
    for (size_t k = 0; k < px.size(); ++k) {
      simd::TriangleTest ref = simd::triangle_test(g.x.data(), g.y.data(), t[0], t[1], t[2], px[k], py[k]);
      ASSERT_EQ(inside[k] != 0, ref.side() == -1)
          << "point (" << px[k] << "," << py[k] << ") triangle " << t[0] << "," << t[1] << "," << t[2];
      claims[k] += inside[k];
      on_edges += ref.on_edge();
    }
  }
  // Inside the square [1, 1 + n/2)^2 every point has exactly one owner (the
  // far sides belong to nobody: they are the edges of the tiling's outside).
  const float hi = 1 + 0.5f * n;
  for (size_t k = 0; k < px.size(); ++k)
    if (px[k] < hi && py[k] < hi) ASSERT_EQ(claims[k], 1) << "point (" << px[k] << "," << py[k] << ")";
  EXPECT_GT(on_edges, 1000u);  // the test really exercised the tie rule
}

// Random float triangles and points: where the double edge values are
// not within rounding of zero, the float and double tests must agree.
TEST_P(PacketTest, PointInTriangleAgreesAwayFromEdges) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> coord(0, 64);
  std::vector<float> xf(3), yf(3);
  std::vector<float> px(200), py(200), zeros(3, 0.0f);
  uint64_t compared = 0;
  for (int t = 0; t < 300; ++t) {
    for (int k = 0; k < 3; ++k) xf[k] = coord(rng), yf[k] = coord(rng);
    for (size_t k = 0; k < px.size(); ++k) px[k] = coord(rng), py[k] = coord(rng);
    std::vector<double> x(xf.begin(), xf.end()), y(yf.begin(), yf.end());
    std::vector<uint8_t> inside(px.size());
    const simd::ScreenF sp{xf.data(), yf.data(), zeros.data(), zeros.data()};
    kernels().points_in_triangle(sp, 0, 1, 2, px.data(), py.data(), uint32_t(px.size()), inside.data());
    for (size_t k = 0; k < px.size(); ++k) {
      simd::TriangleTest ref = simd::triangle_test(x.data(), y.data(), 0, 1, 2, px[k], py[k]);
      bool clear = true;
      for (const auto& e : ref.e) clear &= std::abs(e.value) > 1e-3;
      if (!clear) continue;
      ++compared;
      ASSERT_EQ(inside[k] != 0, ref.side() == -1) << "triangle " << t << " point " << k;
    }
  }
  EXPECT_GT(compared, 50000u);
}

// ---- Whole images -----------------------------------------------------------

struct PacketSetting {
  const char* name;
  Integrator integrator;
  double max_alpha;
  bool dense;  // the default transfer function, 30x shorter unit distance
  BlendMode blend = BlendMode::composite;
  int iso_values = 0;  // isosurfaces at (k + 1) / (n + 1) of the data range, k < n
};
const PacketSetting kSettings[] = {{"exact", Integrator::exact, 0.995, false},
                                   {"paper", Integrator::paper, 0.995, false},
                                   {"exact max_alpha=1", Integrator::exact, 1.0, false},
                                   {"exact dense max_alpha=1", Integrator::exact, 1.0, true},
                                   {"maximum", Integrator::exact, 0.995, false, BlendMode::maximum},
                                   {"minimum dense", Integrator::exact, 0.995, true, BlendMode::minimum},
                                   {"average", Integrator::exact, 0.995, false, BlendMode::average},
                                   {"exact, 3 isosurfaces", Integrator::exact, 0.995, false, BlendMode::composite, 3},
                                   {"paper dense, 2 isosurfaces", Integrator::paper, 0.995, true, BlendMode::composite, 2},
                                   {"isosurfaces alone", Integrator::exact, 0.995, false, BlendMode::isosurface, 3}};

RenderOptions options(const Camera& camera, const PreparedMesh& pm, const PacketSetting& s, Isa isa) {
  RenderOptions o;
  o.camera = camera;
  o.integrator = s.integrator;
  o.blend = s.blend;
  o.max_alpha = s.max_alpha;
  o.transfer = TransferFunction({{0, 0.1, 0.2, 0.9, 0.2},
                                 {70, 0.1, 0.9, 0.7, 0.8},
                                 {128, 0.9, 0.9, 0.1, 0.1},
                                 {190, 0.9, 0.3, 0.1, 1.2},
                                 {255, 1.0, 1.0, 1.0, 0.4}});
  const Bounds& b = pm.bounds;
  o.unit_distance = std::hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]);
  if (s.dense) {
    o.transfer = TransferFunction::default_function();
    o.unit_distance /= 30;
  }
  for (int k = 0; k < s.iso_values; ++k)
    o.iso_values.push_back(pm.scalar_min + (pm.scalar_max - pm.scalar_min) * (k + 1) / (s.iso_values + 1));
  o.iso_opacity = s.blend == BlendMode::isosurface ? 1.0 : 0.5;
  o.isa = isa;
  o.threads = 2;
  return o;
}

double max_difference(const Image& a, const Image& b) {
  double d = 0;
  for (size_t k = 0; k < a.rgba.size(); ++k) d = std::max(d, double(std::abs(a.rgba[k] - b.rgba[k])));
  return d;
}

// The packet image against the scalar path and, when `reference` is set,
// against the brute-force renderer; no pixel may be lost.
void check_view(Isa isa, const PreparedMesh& pm, const Camera& camera, const std::string& label,
                bool reference = true) {
  for (const PacketSetting& s : kSettings) {
    const RenderOptions packet = options(camera, pm, s, isa);
    const RenderResult p = render(pm, packet);
    const RenderResult q = render(pm, options(camera, pm, s, Isa::scalar));
    ASSERT_EQ(p.stats.isa, isa_name(isa));
    const double vs_scalar = max_difference(p.image, q.image);
    EXPECT_LE(vs_scalar, kPacketTolerance) << label << " [" << s.name << "] against the scalar path";
    EXPECT_EQ(p.stats.lost_pixels, 0u) << label << " [" << s.name << "]";
    EXPECT_EQ(p.stats.fallback_pixels, 0u) << label << " [" << s.name << "]";
    EXPECT_EQ(p.stats.redone_pixels, 0u) << label << " [" << s.name << "]";
    // The pixels counted from the kernels' flags, as the scalar path counts
    // them (in these views no silhouette pixel is decided differently by
    // the float and the double lists).
    EXPECT_EQ(p.stats.active_pixels, q.stats.active_pixels) << label << " [" << s.name << "]";
    EXPECT_EQ(p.stats.overlapping_pixels, q.stats.overlapping_pixels) << label << " [" << s.name << "]";
    double vs_reference = 0;
    if (reference) {
      ReferenceImage ref = reference_render(pm, packet);
      vs_reference = max_difference(p.image, ref.image);
      EXPECT_LE(vs_reference, kPacketTolerance) << label << " [" << s.name << "] against brute force";
    }
    if (s.integrator == Integrator::exact && s.max_alpha < 1)
      std::cout << "[packets " << isa_name(isa) << "] " << label << ": " << p.stats.active_pixels
                << " active, degenerate " << p.stats.degenerate_pixels << ", redone "
                << p.stats.redone_pixels << ", max difference vs scalar " << vs_scalar;
    if (s.integrator == Integrator::exact && s.max_alpha < 1 && reference)
      std::cout << ", vs brute force " << vs_reference;
    if (s.integrator == Integrator::exact && s.max_alpha < 1) std::cout << "\n";
  }
}

void check_random_views(Isa isa, const std::string& name, TetMesh mesh, uint64_t seed, int views) {
  auto pm = prepare(std::move(mesh));
  for (int v = 0; v < views; ++v)
    check_view(isa, *pm, random_camera(seed + v, 48, 96, 40, 96), name + " view " + std::to_string(v));
}

TEST_P(PacketTest, ConvexCube) { check_random_views(GetParam(), "cube", unit_cube_grid(6), 100, 3); }
TEST_P(PacketTest, NonConvexU) { check_random_views(GetParam(), "U shape", u_shaped_grid(), 200, 3); }
TEST_P(PacketTest, Disconnected) { check_random_views(GetParam(), "two cubes", two_cubes(), 300, 3); }
TEST_P(PacketTest, Cavity) { check_random_views(GetParam(), "cavity", cavity_grid(), 400, 3); }
TEST_P(PacketTest, Jittered) { check_random_views(GetParam(), "jittered", jittered_grid(), 500, 3); }
TEST_P(PacketTest, DroppedFlatTet) {
  check_random_views(GetParam(), "flat tet", octahedron_with_flat_tet(), 650, 3);
}

TEST_P(PacketTest, AxisAlignedViews) {
  auto grid = prepare(axis_aligned_grid());
  check_view(GetParam(), *grid, axis_camera({1, 0, 0}), "+x");
  check_view(GetParam(), *grid, axis_camera({0, -1, 0}), "-y");
  check_view(GetParam(), *grid, axis_camera({0, 0, 1}), "+z");
  check_view(GetParam(), *grid, axis_camera({1, 0, 0}, glm::dvec3(0, 1, 0)), "(1,0,0) up +y");
  TetMesh d = diagonal_grid();
  auto diag = prepare(d);
  check_view(GetParam(), *diag, diagonal_camera({1, 1, 0}, mesh_bounds(d)), "(1,1,0)");
  check_view(GetParam(), *diag, diagonal_camera({1, 1, 1}, mesh_bounds(d)), "(1,1,1)");
}

// As WalkAligned.AnyPointNumbering: renumbered points round differently;
// exact signs must leave no ray to redo.
TEST_P(PacketTest, AxisAlignedViewsAnyPointNumbering) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const std::string tag = " points shuffled " + std::to_string(seed);
    TetMesh d = shuffled_points(diagonal_grid(), seed);
    auto diag = prepare(d);
    check_view(GetParam(), *diag, diagonal_camera({1, 1, 0}, mesh_bounds(d)), "(1,1,0)" + tag);
    check_view(GetParam(), *diag, diagonal_camera({1, 1, 1}, mesh_bounds(d)), "(1,1,1)" + tag);
    auto grid = prepare(shuffled_points(axis_aligned_grid(), seed));
    check_view(GetParam(), *grid, axis_camera({0, 0, 1}), "+z" + tag);
  }
}

TEST_P(PacketTest, DemoMesh) {
  auto pm = prepare(demo_mesh());
  Camera c;
  c.width = c.height = 128;
  check_view(GetParam(), *pm, c, "demo 128^2", false);
  c.view_dir = {0, 0, 1};
  check_view(GetParam(), *pm, c, "demo 128^2 along +z", false);
}

TEST_P(PacketTest, BluntFin) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinq.bin");
  auto pm = prepare(*bluntfin_mesh());
  Camera c;
  c.width = c.height = 256;
  check_view(GetParam(), *pm, c, "Blunt Fin 256^2", false);
  c.view_dir = {1, 0, 0};
  check_view(GetParam(), *pm, c, "Blunt Fin 256^2 along +x", false);
}

// The packet walk's inputs with no mesh and no frame, for the integrators
// alone (PacketKernels::integrate_segments).
struct IntegratorOnly {
  PreparedMesh none;
  ScreenPointsF screen;
  PixelLists lists;
  RayParams params;
  PacketWalk walk;
  explicit IntegratorOnly(const RenderOptions& o) : params(ray_params(o)), walk(none, screen, lists, params) {}
  const simd::WalkInputs& inputs() const { return walk.inputs(); }
};

// Segments integrated by `kernels` against the scalar exact integrator
// (double): the largest relative error of the channels that are not zero,
// each expected within `bound` (the first beyond it ends the comparison).
double exact_relative_error(const simd::PacketKernels& kernels, const RenderOptions& o,
                            const std::vector<float>& s0, const std::vector<float>& s1,
                            const std::vector<float>& len, double bound) {
  const IntegratorOnly walk(o);
  std::vector<float> rgba(4 * s0.size(), 0.0f);
  kernels.integrate_segments(walk.inputs(), s0.data(), s1.data(), len.data(), uint32_t(s0.size()), rgba.data());
  double worst = 0;
  for (size_t k = 0; k < s0.size(); ++k) {
    RayColor c;
    integrate_exact(o.transfer, s0[k], s1[k], len[k], 1, c);
    const double want[4] = {c.r, c.g, c.b, c.a};
    for (int ch = 0; ch < 4; ++ch) {
      if (want[ch] < 1e-30) continue;
      const double err = std::abs(rgba[4 * k + ch] - want[ch]) / want[ch];
      worst = std::max(worst, err);
      EXPECT_LE(err, bound) << "segment " << k << " s " << s0[k] << " -> " << s1[k] << " length " << len[k]
                            << " channel " << ch << ": " << rgba[4 * k + ch] << " vs " << want[ch];
      if (err > bound) return worst;
    }
  }
  return worst;
}

// Thin pieces (optical depths 1e-9 to 1e-3, the most common in fine
// meshes): opacity and colour must keep their relative precision, not
// only be small.
TEST_P(PacketTest, ThinPiecesKeepRelativePrecision) {
  RenderOptions o;
  o.integrator = Integrator::exact;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> scalar(0, 255), unit(0, 1);
  const size_t n = 2000;
  std::vector<float> s0(n), s1(n), len(n);
  for (size_t k = 0; k < n; ++k) {
    s0[k] = float(100 + 155 * unit(rng));  // attenuation 0.3 to 1 there
    s1[k] = k % 2 ? s0[k] : float(scalar(rng));
    len[k] = float(std::pow(10.0, -9 + 6 * unit(rng)));
  }
  exact_relative_error(kernels(), o, s0, s1, len, 1e-4);
}

// Pieces of optical depth 0.01 to 0.6 within one segment of the transfer
// function, attenuation rising and falling: across the series' small
// region (to 0.1), its large one (to 0.5) and the closed form beyond,
// opacity and colour keep their relative precision. (Float arithmetic
// leaves about 2e-6; the small series used up to 0.5, a mutation for the
// check only, left 1.1e-5.)
TEST_P(PacketTest, MidDepthPiecesKeepRelativePrecision) {
  RenderOptions o;
  o.integrator = Integrator::exact;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  const size_t n = 4000;
  std::vector<float> s0(n), s1(n), len(n);
  for (size_t k = 0; k < n; ++k) {
    // Inside the default function's segment 127.5 .. 191.25 (attenuation
    // 0.3 .. 0.6 per unit), so the piece is the segment.
    s0[k] = float(130 + 59 * unit(rng));
    s1[k] = float(130 + 59 * unit(rng));
    const double attenuation = o.transfer.at(s0[k]).a;
    len[k] = float(std::pow(10.0, -2 + 1.78 * unit(rng)) / attenuation);  // a = 0.01 .. 0.6
  }
  const double worst = exact_relative_error(kernels(), o, s0, s1, len, 5e-6);
  std::cout << "[packets " << isa_name(GetParam()) << "] mid-depth pieces: worst relative error " << worst << "\n";
}

// Non-finite scalars must end the piece loop (a hang here would be the
// failure) and must not touch the other lanes of their packet: finite
// segments interleaved with them give the scalar integrator's colour.
TEST_P(PacketTest, NonFiniteScalarsEndTheIntegration) {
  RenderOptions o;
  const IntegratorOnly walk(o);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float bad[6][2] = {{nan, 10}, {10, nan}, {inf, 10}, {-inf, 10}, {10, -inf}, {nan, nan}};
  std::vector<float> s0, s1, len;
  for (int k = 0; k < 24; ++k) {
    const bool finite = k % 2 == 1;
    s0.push_back(finite ? 20.0f + 9 * k : bad[k / 2 % 6][0]);
    s1.push_back(finite ? 200.0f - 7 * k : bad[k / 2 % 6][1]);
    len.push_back(finite ? 0.05f * k : 1.0f);
  }
  std::vector<float> rgba(4 * s0.size(), 0.0f);
  kernels().integrate_segments(walk.inputs(), s0.data(), s1.data(), len.data(), uint32_t(s0.size()), rgba.data());
  for (size_t k = 1; k < s0.size(); k += 2) {
    RayColor c;
    integrate_exact(o.transfer, s0[k], s1[k], len[k], 1, c);
    const double want[4] = {c.r, c.g, c.b, c.a};
    for (int ch = 0; ch < 4; ++ch)
      EXPECT_NEAR(rgba[4 * k + ch], want[ch], 1e-5) << "finite segment " << k << " channel " << ch;
  }
}

// A scalar far outside --scalar-range (a fill value) stays finite in the
// float screen points (clamped at 1e30 after normalising): the frame ends,
// with no NaN and no lost pixel. (Not compared with the double path: where
// 1e37 meets 0 inside a tet, the interpolated scalar at a point depends on
// where the clamp sits, and neither image means much.)
TEST_P(PacketTest, FarScalarsStayFinite) {
  TetMesh m = unit_cube_grid(4);
  for (size_t p = 0; p < m.scalar.size(); p += 7) m.scalar[p] = 9.97e36;
  auto pm = prepare(std::move(m));
  Camera c;
  c.width = c.height = 48;
  c.view_dir = {1, 0, 0};  // axis-aligned: zero edge weights meet the huge values
  for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
    RenderOptions o;
    o.camera = c;
    o.integrator = integrator;
    o.scalar_range = std::make_pair(0.0, 1.0);
    o.isa = GetParam();
    const RenderResult p = render(*pm, o);
    for (float v : p.image.rgba) ASSERT_TRUE(std::isfinite(v) && v >= 0 && v <= 1);
    EXPECT_EQ(p.stats.lost_pixels, 0u);
    EXPECT_GT(p.stats.samples, 0u);
  }
}

TEST_P(PacketTest, SameImageForAnyThreadCount) {
  auto pm = prepare(demo_mesh());
  Camera c;
  c.width = 160, c.height = 120;
  RenderOptions o = options(c, *pm, kSettings[0], GetParam());
  o.threads = 1;
  const RenderResult one = render(*pm, o);
  for (int threads : {2, 7}) {
    o.threads = threads;
    const RenderResult r = render(*pm, o);
    EXPECT_EQ(r.image.rgba, one.image.rgba) << threads << " threads";
    EXPECT_EQ(r.stats.samples, one.stats.samples) << threads << " threads";
  }
}

// The walk's prefetches are hints: walking with them (as on meshes whose
// rows exceed the cache, WalkInputs::prefetch) gives the same tiles, bit
// for bit, as without (the test meshes are far below the threshold).
TEST_P(PacketTest, PrefetchingWalkGivesTheSameTiles) {
  auto pm = prepare(demo_mesh());
  Camera c;
  c.width = 100, c.height = 70;  // part tiles on both edges
  const RenderOptions o = options(c, *pm, kSettings[0], GetParam());
  const ViewFrame f = make_view_frame(c, pm->bounds);
  ScreenPointsF screen;
  transform_points(pm->mesh, f, pm->scalar_min, pm->scalar_max, screen);
  PixelLists lists;
  build_pixel_lists(*pm, screen, kernels(), c.width, c.height, lists);
  const RayParams params = ray_params(o);
  const PacketWalk walk(*pm, screen, lists, params);
  ASSERT_FALSE(walk.inputs().prefetch);
  simd::WalkInputs prefetching = walk.inputs();
  prefetching.prefetch = true;
  uint32_t active = 0;
  for (int y = 0; y < c.height; y += simd::kTileSize)
    for (int x = 0; x < c.width; x += simd::kTileSize) {
      const simd::TileRect r = simd::tile_rect(x / simd::kTileSize, y / simd::kTileSize, c.width, c.height);
      std::vector<float> rgba[2];
      std::vector<uint8_t> flags[2];
      uint64_t samples[2];
      for (int k = 0; k < 2; ++k) {
        rgba[k].assign(4 * simd::kTilePixels, -1.0f);
        flags[k].assign(simd::kTilePixels, 0xFF);
        simd::WalkTileOutput out{rgba[k].data(), flags[k].data(), 0, 0};
        kernels().walk_tile(k ? prefetching : walk.inputs(), r, out);
        samples[k] = out.samples;
      }
      EXPECT_EQ(rgba[0], rgba[1]) << "tile at " << x << ", " << y;
      EXPECT_EQ(flags[0], flags[1]) << "tile at " << x << ", " << y;
      EXPECT_EQ(samples[0], samples[1]) << "tile at " << x << ", " << y;
      for (uint8_t fl : flags[0]) active += (fl & simd::kPixelActive) != 0;
    }
  EXPECT_GT(active, 1000u);
}

// The walk takes a tet's new point and where the shared face's points are
// in it from the link that led into it (Connectivity::links), without
// reading the tet's row. A link marked as having no rotation (the tets do
// not list the face in opposite orders) only sends those rays to the
// scalar path, and the image is the one of the intact mesh.
TEST_P(PacketTest, LinksWithoutARotationAreRedone) {
  auto intact = prepare(unit_cube_grid(6));
  PreparedMesh broken = *intact;
  uint32_t changed = 0;
  for (uint32_t h = 0; h < broken.connectivity.handles(); h += 5) {
    if (broken.connectivity.neighbor(h) == kNoNeighbor) continue;
    uint32_t& second = broken.connectivity.opposite(h);
    second = link_point(second) | kNoRotation << kPointBits;
    ++changed;
  }
  ASSERT_GT(changed, 100u);
  Camera c;
  c.width = c.height = 64;
  const RenderOptions o = options(c, *intact, kSettings[0], GetParam());
  const RenderResult good = render(*intact, o), bad = render(broken, o);
  EXPECT_EQ(good.stats.redone_pixels, 0u);
  EXPECT_GT(bad.stats.redone_pixels, 0u);
  EXPECT_EQ(bad.stats.lost_pixels, 0u);
  EXPECT_EQ(bad.stats.active_pixels, good.stats.active_pixels);
  EXPECT_LE(max_difference(bad.image, good.image), kPacketTolerance);
}

// The packet kernels' pixel lists against the double-precision reference
// (itself checked against Embree), at sizes that leave part tiles on both
// edges: the same entry depths, up to float rounding, at all but the pixels
// whose centre lies within float rounding of a silhouette edge.
TEST_P(PacketTest, PixelListsMatchTheReference) {
  const std::pair<int, int> sizes[] = {{1, 1}, {17, 33}, {100, 77}, {257, 130}};
  for (auto mesh : {demo_mesh(), jittered_grid()}) {
    auto pm = prepare(std::move(mesh));
    for (auto [w, h] : sizes) {
      Camera c;
      c.width = w;
      c.height = h;
      c.view_dir = {-1, -0.6, -0.35};
      const ViewFrame f = make_view_frame(c, pm->bounds);
      ScreenPoints sd;
      ScreenPointsF sf;
      transform_points(pm->mesh, f, pm->scalar_min, pm->scalar_max, sd);
      transform_points(pm->mesh, f, pm->scalar_min, pm->scalar_max, sf);
      PixelLists ref, got;
      build_pixel_lists(*pm, sd, w, h, ref);
      build_pixel_lists(*pm, sf, kernels(), w, h, got);
      size_t active = 0, differ = 0;
      for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
          const auto a = ref.at(i, j), b = got.at(i, j);
          active += !a.empty();
          // Where a centre lies on the edge two boundary triangles share,
          // float and double may give it to either (same depth, other face).
          // (The float lists' depths are in the float frame's unit.)
          bool same = a.size() == b.size();
          for (size_t k = 0; same && k < a.size(); ++k)
            same = std::abs(b[k].depth / sf.z_scale - a[k].depth) <= 1e-4 * (1 + std::abs(a[k].depth));
          differ += !same;
        }
      if (w * h >= 100) EXPECT_GT(active, size_t(w * h) / 20) << w << "x" << h;
      EXPECT_LE(differ, size_t(w * h) / 500 + 1) << w << "x" << h;
    }
  }
}

// Attenuations beyond float's range (1e39 and 1e300 per unit distance, as
// a transfer function may give them) reach the kernels bounded, so that no
// product in either integrator overflows: no NaN, even for segments of no
// length (where 0 * inf would be one), and the colours the compositor
// keeps (clamped to [0, 1]) are those of the double integrators.
TEST_P(PacketTest, HugeAttenuationsGiveNoNaN) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> scalar(0, 255), unit(0, 1);
  for (double huge : {1e39, 1e300})
    for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
      RenderOptions o;
      o.integrator = integrator;
      o.transfer = TransferFunction({{0, 0.1, 0.2, 0.9, 0.2},
                                     {100, 0.1, 0.9, 0.7, 0.8},
                                     {150, 0.9, 0.9, 0.1, huge},
                                     {255, 1.0, 1.0, 1.0, huge}});
      const IntegratorOnly walk(o);
      const size_t n = 2000;
      std::vector<float> s0(n), s1(n), len(n), rgba(4 * n, 0.0f);
      for (size_t k = 0; k < n; ++k) {
        s0[k] = float(scalar(rng));
        s1[k] = k % 5 == 0 ? s0[k] : float(scalar(rng));
        len[k] = k % 4 == 0 ? 0.0f : float(std::pow(10.0, -9 + 9.5 * unit(rng)));
      }
      kernels().integrate_segments(walk.inputs(), s0.data(), s1.data(), len.data(), uint32_t(n), rgba.data());
      size_t differ = 0;
      for (size_t k = 0; k < n; ++k) {
        RayColor c;
        if (integrator == Integrator::exact) integrate_exact(o.transfer, s0[k], s1[k], len[k], 1, c);
        else integrate_paper(o.transfer.at(s0[k]), o.transfer.at(s1[k]), len[k], c);
        const double want[4] = {c.r, c.g, c.b, c.a};
        for (int ch = 0; ch < 4; ++ch) {
          ASSERT_FALSE(std::isnan(rgba[4 * k + ch])) << "segment " << k << " length " << len[k];
          const double got = std::clamp(double(rgba[4 * k + ch]), 0.0, 1.0);
          differ += std::abs(got - std::clamp(want[ch], 0.0, 1.0)) > 1e-3;
        }
      }
      // (Where the exact model's attenuation rises from 0.8 to 1e39 within
      // a piece, the colour's weight shifts by about 1/sqrt(bound): none.)
      EXPECT_EQ(differ, 0u) << huge << (integrator == Integrator::exact ? " exact" : " paper");
    }
}

// The float frame is in a unit of the mesh's own size (ViewFrame::unit, a
// power of two), so a mesh scaled by a power of two, with its camera and
// unit distance, gives the kernels the same numbers, and the same image
// bit for bit: from 2^-130 (about 1e-39, below float's smallest normal
// number, where the attenuation per world unit overflows float) to 2^110
// (about 1e33, where squared lengths do). Orthographic and perspective.
TEST_P(PacketTest, EveryPowerOfTwoScaleGivesTheSameImage) {
  const TetMesh base = jittered_grid();
  auto render_at = [&](int exponent, bool perspective) {
    const double scale = std::ldexp(1.0, exponent);
    TetMesh m = base;
    for (auto* c : {&m.x, &m.y, &m.z})
      for (double& v : *c) v *= scale;
    auto pm = prepare(std::move(m));
    RenderOptions o = options(Camera{}, *pm, kSettings[0], GetParam());
    o.camera.width = 56;
    o.camera.height = 48;
    o.camera.view_dir = {-1, -0.7, -0.4};
    if (perspective) {
      SceneCamera c;
      c.position = glm::dvec3(2.25, -1.5, 1.625) * scale;
      c.focal_point = glm::dvec3(0.5, 0.5, 0.5) * scale;
      c.view_up = {0, 0, 1};
      o.camera.scene = c;
    }
    return render(*pm, o);
  };
  for (bool perspective : {false, true}) {
    const RenderResult unit = render_at(0, perspective);
    EXPECT_GT(unit.stats.active_pixels, 1000u);
    for (int exponent : {-130, -66, 66, 110}) {
      const RenderResult r = render_at(exponent, perspective);
      EXPECT_EQ(r.image.rgba, unit.image.rgba) << "scale 2^" << exponent << (perspective ? ", perspective" : "");
      EXPECT_EQ(r.stats.samples, unit.stats.samples) << "scale 2^" << exponent;
      EXPECT_EQ(r.stats.redone_pixels, 0u) << "scale 2^" << exponent;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Isa, PacketTest, ::testing::ValuesIn(packet_isas()), param_name);

TEST(PacketDispatch, AutomaticIsTheWidestSupported) {
  Isa best = best_isa();
  EXPECT_TRUE(isa_supported(best));
  auto pm = prepare(unit_cube_grid(3));
  Camera c;
  c.width = c.height = 32;
  RenderOptions o;
  o.camera = c;
  EXPECT_EQ(render(*pm, o).stats.isa, isa_name(best));
  o.isa = Isa::scalar;
  EXPECT_EQ(render(*pm, o).stats.isa, std::string("scalar"));
}

TEST(PacketDispatch, CommandLineNamesTheInstructionSet) {
  CommandResult bad = run_cli("render --demo --size 16 -o /tmp/tetcast_isa_bad.png --isa avx1024");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--isa"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists("/tmp/tetcast_isa_bad.png"));
  const std::string stats = ::testing::TempDir() + "tetcast_isa_stats.json";
  CommandResult ok = run_cli("render --demo --size 32 -o " + ::testing::TempDir() +
                             "tetcast_isa.png --isa scalar --stats-json " + stats);
  ASSERT_EQ(ok.status, 0) << ok.output;
  std::ifstream in(stats);
  std::string json((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(json.find("\"isa\": \"scalar\""), std::string::npos) << json;
}

}  // namespace
}  // namespace tetcast::test

namespace tetcast::test {
namespace {

// The packet integrators segment by segment against the double-precision
// scalar ones (themselves checked against quadrature in
// test_integrators.cpp): optical depths from 1e-4 to 100, constant,
// rising and falling attenuation, segments that cross many control
// points, step transfer functions, and colour already in front.
// Many control points, as a ParaView colour map or the automatic opacity
// has: the kernels read up to 32 from registers, more from memory.
TransferFunction many_points(int n, bool with_step = true) {
  std::vector<TransferPoint> p;
  for (int k = 0; k < n; ++k) {
    const double t = double(k) / (n - 1);
    p.push_back({255 * t, 0.5 + 0.5 * std::sin(7 * t), t, 1 - t, 2 * (0.6 + 0.5 * std::cos(11 * t))});
  }
  if (with_step) p[n / 2].s = p[n / 2 + 1].s;
  return TransferFunction(std::move(p));
}

TEST_P(PacketTest, IntegratorsMatchTheScalarOnes) {
  const TransferFunction functions[] = {
      many_points(24), many_points(32), many_points(130), many_points(30, false), many_points(90, false),
      TransferFunction::default_function(),
      TransferFunction({{0, 0.1, 0.2, 0.9, 0.0}, {40, 0.1, 0.9, 0.7, 3.0}, {40, 0.9, 0.1, 0.1, 0.5},
                        {128, 0.9, 0.9, 0.1, 0.5}, {200, 0.2, 0.3, 0.1, 8.0}, {255, 1, 1, 1, 0.0}}),
      // Steps at both ends.
      TransferFunction({{10, 0.1, 0.2, 0.9, 0.0}, {10, 0.7, 0.2, 0.1, 2.0}, {128, 0.9, 0.9, 0.1, 0.5},
                        {240, 0.2, 0.3, 0.1, 4.0}, {240, 1, 1, 1, 0.2}})};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> scalar(-10, 265), unit(0, 1);
  for (const TransferFunction& tf : functions) {
    // Segments that start or end exactly on a control point, both ways
    // (those a float holds exactly, so that both sides see the same point).
    std::vector<double> on_points;
    for (const TransferPoint& p : tf.points())
      if (double(float(p.s)) == p.s) on_points.push_back(p.s);
    auto some_point = [&] {
      return float(on_points[size_t(unit(rng) * double(on_points.size())) % on_points.size()]);
    };
    for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
      RenderOptions o;
      o.transfer = tf;
      o.integrator = integrator;
      o.unit_distance = 1;
      const IntegratorOnly walk(o);
      const size_t n = 3000;
      std::vector<float> s0(n), s1(n), len(n), rgba(4 * n);
      std::vector<RayColor> expected(n);
      for (size_t k = 0; k < n; ++k) {
        s0[k] = float(scalar(rng));
        s1[k] = k % 7 == 0 ? s0[k] : float(scalar(rng));
        if (!on_points.empty() && k % 5 == 1) s0[k] = some_point();
        if (!on_points.empty() && k % 5 == 2) s1[k] = some_point();
        // Optical depths (times attenuation up to 8) to 800 for the exact
        // model, to 2 for the paper's, whose formulas only hold for thin
        // segments (beyond, colour grows without bound and cancels).
        const double top = integrator == Integrator::exact ? 2 : std::log10(0.25);
        len[k] = float(std::pow(10.0, -4 + (top + 4) * unit(rng)));
        const float a = k % 3 == 0 ? 0.0f : float(unit(rng));
        rgba[4 * k + 0] = 0.3f * a, rgba[4 * k + 1] = 0.2f * a, rgba[4 * k + 2] = 0.1f * a;
        rgba[4 * k + 3] = a;
        RayColor c{rgba[4 * k], rgba[4 * k + 1], rgba[4 * k + 2], rgba[4 * k + 3]};
        const double lo = 0, hi = 255;
        auto norm = [&](double s) { return std::clamp(s, lo - 10, hi + 10); };
        if (integrator == Integrator::exact) {
          integrate_exact(tf, norm(s0[k]), norm(s1[k]), len[k], 1, c);
        } else {
          integrate_paper(tf.at(s0[k]), tf.at(s1[k]), len[k], c);
        }
        expected[k] = c;
      }
      kernels().integrate_segments(walk.inputs(), s0.data(), s1.data(), len.data(), uint32_t(n), rgba.data());
      double worst = 0;
      for (size_t k = 0; k < n; ++k) {
        const double got[4] = {rgba[4 * k], rgba[4 * k + 1], rgba[4 * k + 2], rgba[4 * k + 3]};
        const double want[4] = {expected[k].r, expected[k].g, expected[k].b, expected[k].a};
        for (int c = 0; c < 4; ++c) {
          // Relative to the size of the result (the paper's formulas are
          // not bounded for long segments); float rounding of the transfer
          // function (about 1e-6 per unit attenuation) times lengths up to
          // 100 is the limit.
          const double err = std::abs(got[c] - want[c]) / std::max(1.0, std::abs(want[c]));
          worst = std::max(worst, err);
          ASSERT_LE(err, 1e-4) << (integrator == Integrator::exact ? "exact" : "paper") << " segment " << k
                               << " s " << s0[k] << " -> " << s1[k] << " length " << len[k] << " channel " << c
                               << ": " << got[c] << " vs " << want[c];
        }
      }
      std::cout << "[packets " << isa_name(GetParam()) << "] "
                << (integrator == Integrator::exact ? "exact" : "paper") << " integrator: worst error " << worst
                << " over " << n << " segments\n";
    }
  }
}

}  // namespace
}  // namespace tetcast::test
