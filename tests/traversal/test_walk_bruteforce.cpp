// render() against the brute-force reference (every ray clipped against
// every tet), for random and pixel-aligned views, both integrators, with
// and without early termination, and every other blend mode: every pixel must agree within 1e-5 per
// channel, and no pixel the reference sees as covered may be inactive.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "reference/brute_force.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/render.hpp"
#include "tetcast/transfer_function.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast::test {
namespace {

constexpr double kChannelTolerance = 1e-5;

struct Setting {
  std::string name;
  Integrator integrator;
  bool dense;        // the default transfer function and 30x shorter unit distance
  double max_alpha;
  glm::dvec4 background;
  BlendMode blend = BlendMode::composite;
  std::vector<double> iso;  // isosurfaces, as fractions of the data range
};

const std::vector<Setting>& settings() {
  static const std::vector<Setting> all = {
      {"exact", Integrator::exact, false, 0.995, {0, 0, 0, 0}},
      {"paper", Integrator::paper, false, 0.995, {0.2, 0.3, 0.4, 0.5}},
      {"exact max_alpha=1", Integrator::exact, false, 1.0, {0.1, 0.2, 0.3, 1}},
      {"exact dense max_alpha=1", Integrator::exact, true, 1.0, {0, 0, 0, 0}},
      {"paper dense max_alpha=1", Integrator::paper, true, 1.0, {0, 0, 0, 0}},
      {"exact dense max_alpha=0.9", Integrator::exact, true, 0.9, {1, 1, 1, 1}},
      {"maximum", Integrator::exact, false, 0.995, {0, 0, 0, 0}, BlendMode::maximum},
      {"minimum", Integrator::exact, true, 0.995, {0.2, 0.3, 0.4, 0.5}, BlendMode::minimum},
      {"average", Integrator::exact, false, 0.995, {0, 0, 0, 0}, BlendMode::average},
      {"additive", Integrator::exact, false, 0.995, {0, 0, 0, 0}, BlendMode::additive},
      {"additive dense", Integrator::exact, true, 0.995, {0.1, 0.2, 0.3, 1}, BlendMode::additive},
      {"exact + 3 isosurfaces", Integrator::exact, false, 0.995, {0, 0, 0, 0}, BlendMode::composite,
       {0.3, 0.5, 0.7}},
      {"paper + isosurface", Integrator::paper, false, 0.995, {0, 0, 0, 0}, BlendMode::composite, {0.45}},
      {"isosurfaces alone", Integrator::exact, false, 0.995, {0.2, 0.2, 0.2, 1}, BlendMode::isosurface,
       {0.35, 0.6}},
  };
  return all;
}

// Settings whose result does not depend on where the ray is split into
// segments: the exact integrator splits at the transfer function's control
// points itself, and max_alpha = 1 never stops it early in practice. The
// paper's model evaluates the transfer function only at segment ends, and
// early termination stops after a whole segment.
// The other blend modes are exact and never stop early (isosurfaces
// stop at an opaque one, which the crossing itself decides).
bool split_invariant(const Setting& s) {
  if (!s.iso.empty()) return s.blend == BlendMode::isosurface;
  return s.blend != BlendMode::composite || (s.integrator == Integrator::exact && s.max_alpha == 1);
}

double diagonal(const Bounds& b) {
  return std::hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]);
}

RenderOptions options_for(const Setting& s, const Camera& camera, const PreparedMesh& pm) {
  RenderOptions o;
  o.camera = camera;
  o.integrator = s.integrator;
  o.blend = s.blend;
  for (double f : s.iso) o.iso_values.push_back(pm.scalar_min + f * (pm.scalar_max - pm.scalar_min));
  o.iso_opacity = s.blend == BlendMode::isosurface ? 1 : 0.6;
  o.transfer = s.dense ? TransferFunction::default_function() : modest_transfer();
  o.unit_distance = diagonal(pm.bounds) / (s.dense ? 30 : 1);
  o.max_alpha = s.max_alpha;
  o.background = s.background;
  o.isa = Isa::scalar;  // the double-precision reference path (test_packets.cpp: the kernels)
  return o;
}

// Which pixels the walk starts at: the visibility lists of the same frame.
std::vector<bool> walk_active(const PreparedMesh& pm, const Camera& camera) {
  ViewFrame f = make_view_frame(camera, pm.bounds);
  ScreenPoints sp;
  transform_points(pm.mesh, f, pm.scalar_min, pm.scalar_max, sp);
  PixelLists lists;
  build_pixel_lists(pm, sp, f.width, f.height, lists);
  std::vector<bool> active(size_t(f.width) * f.height);
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) active[size_t(j) * f.width + i] = !lists.at(i, j).empty();
  return active;
}

struct ViewResult {
  uint64_t covered = 0, lost = 0, bad = 0;
  double max_diff = 0;
  RenderStats stats;
};

double max_channel_diff(const Image& a, const Image& b, size_t p) {
  double d = 0;
  for (int k = 0; k < 4; ++k) d = std::max(d, double(std::abs(a.rgba[4 * p + k] - b.rgba[4 * p + k])));
  return d;
}

// Renders one view with 1 and 2 threads and compares both with the
// reference; failures name the view, the setting and the first pixels.
ViewResult compare_view(const PreparedMesh& pm, const Camera& camera, const Setting& s, const std::string& label) {
  RenderOptions o = options_for(s, camera, pm);
  ReferenceImage ref = reference_render(pm, o);
  o.threads = 1;
  RenderResult one = render(pm, o);
  o.threads = 2;
  RenderResult two = render(pm, o);
  EXPECT_EQ(one.image.rgba, two.image.rgba) << label << ": the image depends on the thread count";
  EXPECT_EQ(one.stats.fallback_pixels, two.stats.fallback_pixels) << label;
  EXPECT_EQ(one.stats.samples, two.stats.samples) << label;

  std::vector<bool> active = walk_active(pm, camera);
  const double coverage_tol = 1e-7 * diagonal(pm.bounds);
  ViewResult r;
  r.stats = one.stats;
  EXPECT_EQ(uint64_t(std::count(active.begin(), active.end(), true)), one.stats.active_pixels) << label;
  const int w = one.image.width;
  for (size_t p = 0; p < active.size(); ++p) {
    double diff = max_channel_diff(one.image, ref.image, p);
    r.max_diff = std::max(r.max_diff, diff);
    bool covered = ref.coverage[p] > coverage_tol;
    r.covered += covered;
    bool lost = covered && !active[p];
    r.lost += lost;
    if ((diff > kChannelTolerance || lost) && r.bad++ < 4)
      ADD_FAILURE() << label << ": pixel (" << p % w << "," << p / w << ") walk "
                    << one.image.rgba[4 * p] << " " << one.image.rgba[4 * p + 1] << " "
                    << one.image.rgba[4 * p + 2] << " " << one.image.rgba[4 * p + 3] << " reference "
                    << ref.image.rgba[4 * p] << " " << ref.image.rgba[4 * p + 1] << " "
                    << ref.image.rgba[4 * p + 2] << " " << ref.image.rgba[4 * p + 3] << " coverage "
                    << ref.coverage[p] << (active[p] ? " active" : " inactive");
  }
  EXPECT_EQ(r.bad, 0u) << label << " (max difference " << r.max_diff << ", lost " << r.lost << ")";
  EXPECT_GE(one.stats.active_pixels, r.covered) << label;
  return r;
}

std::string view_label(const std::string& mesh, const Camera& c, const Setting& s) {
  std::ostringstream out;
  out << mesh << " dir (" << c.view_dir.x << "," << c.view_dir.y << "," << c.view_dir.z << ") " << c.width
      << "x" << c.height << " zoom " << c.zoom << " [" << s.name << "]";
  return out.str();
}

void check_random_views(const std::string& name, TetMesh mesh, uint64_t seed, int views, int w0, int w1,
                        int h0, int h1) {
  auto pm = prepare(std::move(mesh));
  double max_diff = 0;
  uint64_t covered = 0, fallback = 0;
  for (int v = 0; v < views; ++v) {
    Camera camera = random_camera(seed + v, w0, w1, h0, h1);
    for (const Setting& s : settings()) {
      ViewResult r = compare_view(*pm, camera, s, view_label(name, camera, s));
      max_diff = std::max(max_diff, r.max_diff);
      covered += r.covered;
      fallback += r.stats.fallback_pixels;
    }
  }
  std::cout << "[walk] " << name << ": " << views << " views x " << settings().size() << " settings, "
            << covered << " covered pixels, max channel difference " << max_diff << ", fallback pixels "
            << fallback << "\n";
}

TEST(WalkBruteForce, ConvexCube) { check_random_views("cube", unit_cube_grid(6), 100, 4, 48, 96, 40, 96); }
TEST(WalkBruteForce, NonConvexU) { check_random_views("U shape", u_shaped_grid(), 200, 4, 48, 96, 40, 96); }
TEST(WalkBruteForce, Disconnected) { check_random_views("two cubes", two_cubes(), 300, 4, 48, 96, 40, 96); }
TEST(WalkBruteForce, Cavity) { check_random_views("cavity", cavity_grid(), 400, 4, 48, 96, 40, 96); }
TEST(WalkBruteForce, Jittered) { check_random_views("jittered", jittered_grid(), 500, 4, 48, 96, 40, 96); }

TEST(WalkBruteForce, DroppedFlatTet) {
  ASSERT_EQ(mesh_info(*prepare(octahedron_with_flat_tet())).dropped_degenerate, 1u);
  check_random_views("flat tet", octahedron_with_flat_tet(), 650, 4, 48, 96, 40, 96);
}

TEST(WalkBruteForce, Spx) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  check_random_views("spx", *spx_mesh(), 600, 2, 48, 48, 40, 40);
}

// Pixel-aligned views: rays run exactly (or within rounding) through
// vertices, along edges and inside faces. The tie rule must keep every
// exit choice consistent, so no ray may need the fallback search.
void check_aligned_view(const TetMesh& mesh, const Camera& camera, const std::string& name,
                        bool split_invariant_only = false) {
  auto pm = prepare(mesh);
  double max_diff = 0;
  bool first = true;
  for (const Setting& s : settings()) {
    if (split_invariant_only && !split_invariant(s)) continue;
    ViewResult r = compare_view(*pm, camera, s, view_label(name, camera, s));
    max_diff = std::max(max_diff, r.max_diff);
    if (std::exchange(first, false))
      std::cout << "[aligned walk] " << name << ": " << r.stats.active_pixels << " active, " << r.covered
                << " covered, degenerate_pixels " << r.stats.degenerate_pixels << ", fallback_pixels "
                << r.stats.fallback_pixels << ", samples " << r.stats.samples << "\n";
    EXPECT_EQ(r.stats.fallback_pixels, 0u) << name << " [" << s.name << "]";
  }
  std::cout << "[aligned walk] " << name << ": max channel difference " << max_diff << "\n";
}

TEST(WalkAligned, AlongX) { check_aligned_view(axis_aligned_grid(), axis_camera({1, 0, 0}), "+x"); }
TEST(WalkAligned, AlongMinusY) { check_aligned_view(axis_aligned_grid(), axis_camera({0, -1, 0}), "-y"); }
TEST(WalkAligned, AlongZ) { check_aligned_view(axis_aligned_grid(), axis_camera({0, 0, 1}), "+z"); }
TEST(WalkAligned, AlongXUpY) {
  check_aligned_view(axis_aligned_grid(), axis_camera({1, 0, 0}, glm::dvec3(0, 1, 0)), "(1,0,0) up +y");
}
TEST(WalkAligned, FaceDiagonal) {
  TetMesh m = diagonal_grid();
  check_aligned_view(m, diagonal_camera({1, 1, 0}, mesh_bounds(m)), "(1,1,0)");
}
TEST(WalkAligned, BodyDiagonal) {
  TetMesh m = diagonal_grid();
  check_aligned_view(m, diagonal_camera({1, 1, 1}, mesh_bounds(m)), "(1,1,1)");
}

// Moves every interior point of a grid, in the image plane of `camera`,
// onto the nearest pixel centre (the box, hence the frame, is unchanged):
// in a generic view, rays then pass within rounding of vertices. Points
// snapped to one pixel row make faces that contain a ray up to rounding;
// the walk crosses such a face at a depth set by rounding, and the
// reference keeps the whole chord in one tet: both are right, but only
// split-invariant settings can be compared there.
TetMesh snap_to_pixel_centres(TetMesh m, const Camera& camera) {
  const Bounds b = mesh_bounds(m);
  const ViewFrame f = make_view_frame(camera, b);
  for (size_t p = 0; p < m.point_count(); ++p) {
    glm::dvec3 q(m.x[p], m.y[p], m.z[p]);
    bool interior = true;
    for (int k = 0; k < 3; ++k) interior &= q[k] > b.lo[k] && q[k] < b.hi[k];
    if (!interior) continue;
    glm::dvec3 d = q - f.centre;
    double x = glm::dot(d, f.right) / f.pixel_size + 0.5 * f.width;
    double y = 0.5 * f.height - glm::dot(d, f.up) / f.pixel_size;
    q += (std::floor(x) + 0.5 - x) * f.pixel_size * f.right - (std::floor(y) + 0.5 - y) * f.pixel_size * f.up;
    m.x[p] = q.x, m.y[p] = q.y, m.z[p] = q.z;
  }
  set_smooth_scalar(m);
  return m;
}

TEST(WalkAligned, VerticesOnPixelCentres) {
  for (int v = 0; v < 4; ++v) {
    Camera camera = random_camera(1100 + v, 96, 96, 96, 96);
    camera.zoom = 1;
    check_aligned_view(snap_to_pixel_centres(unit_cube_grid(6), camera), camera,
                       "snapped cube, view " + std::to_string(v), true);
  }
}

// Views of the snapped grid in which a ray runs, up to rounding, inside a
// face that the walk then exits through: walk_impl.hpp interpolates z and
// s on that edge-on face with barycentric weights made of rounding noise,
// so s_back belongs to a point of the face that is not on the ray (errors
// up to 7e-4 per channel with the exact integrator). Disabled until the
// walk handles edge-on exit faces; run with --gtest_also_run_disabled_tests.
TEST(WalkAligned, VerticesOnPixelCentresEdgeOnExit) {
  for (int v : {16, 26, 27}) {
    Camera camera = random_camera(1100 + v, 96, 96, 96, 96);
    camera.zoom = 1;
    check_aligned_view(snap_to_pixel_centres(unit_cube_grid(6), camera), camera,
                       "snapped cube, view " + std::to_string(v), true);
  }
}

// The canonical direction of every edge test follows the point numbers,
// so the same grid with its points renumbered rounds differently. With
// signs taken from the rounded expression, the (1,1,0) view needed the
// fallback (and erred by up to 0.11) for almost every random numbering;
// exact signs must leave no fallback for any.
TEST(WalkAligned, AnyPointNumbering) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const std::string tag = " points shuffled " + std::to_string(seed);
    TetMesh d = shuffled_points(diagonal_grid(), seed);
    check_aligned_view(d, diagonal_camera({1, 1, 0}, mesh_bounds(d)), "(1,1,0)" + tag);
    check_aligned_view(d, diagonal_camera({1, 1, 1}, mesh_bounds(d)), "(1,1,1)" + tag);
    check_aligned_view(shuffled_points(axis_aligned_grid(), seed), axis_camera({1, 0, 0}), "+x" + tag);
  }
}

// ---- The reference itself: its coverage is the analytic chord length ----

Bounds box(double x0, double y0, double z0, double x1, double y1, double z1) {
  Bounds b;
  b.lo[0] = x0, b.lo[1] = y0, b.lo[2] = z0;
  b.hi[0] = x1, b.hi[1] = y1, b.hi[2] = z1;
  return b;
}

// Length of the line p + t d (d a unit vector) inside a box, by slabs.
double box_chord(const Bounds& b, glm::dvec3 p, glm::dvec3 d) {
  double lo = -INFINITY, hi = INFINITY;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0) {
      if (p[k] < b.lo[k] || p[k] > b.hi[k]) return 0;
      continue;
    }
    double t1 = (b.lo[k] - p[k]) / d[k], t2 = (b.hi[k] - p[k]) / d[k];
    lo = std::max(lo, std::min(t1, t2));
    hi = std::min(hi, std::max(t1, t2));
  }
  return std::max(0.0, hi - lo);
}

// A mesh that fills the boxes `solid` minus the boxes `holes` (each hole
// inside one solid box): its chord is the sum of differences.
struct BoxShape {
  std::vector<Bounds> solid, holes;
};

void check_reference_coverage(const std::string& name, TetMesh mesh, const BoxShape& shape,
                              const std::vector<Camera>& cameras) {
  auto pm = prepare(std::move(mesh));
  const double tol = 1e-6 * diagonal(pm->bounds);
  double max_err = 0;
  for (const Camera& camera : cameras) {
    RenderOptions o = options_for(settings().front(), camera, *pm);
    ReferenceImage ref = reference_render(*pm, o);
    ViewFrame f = make_view_frame(camera, pm->bounds);
    uint64_t bad = 0;
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i) {
        glm::dvec3 p = f.centre + (i + 0.5 - 0.5 * f.width) * f.pixel_size * f.right -
                       (j + 0.5 - 0.5 * f.height) * f.pixel_size * f.up;
        double expected = 0;
        for (const Bounds& b : shape.solid) expected += box_chord(b, p, f.view);
        for (const Bounds& b : shape.holes) expected -= box_chord(b, p, f.view);
        double err = std::abs(ref.coverage[size_t(j) * f.width + i] - expected);
        max_err = std::max(max_err, err);
        if (err > tol && bad++ < 4)
          ADD_FAILURE() << name << " dir (" << camera.view_dir.x << "," << camera.view_dir.y << ","
                        << camera.view_dir.z << ") pixel (" << i << "," << j << "): coverage "
                        << ref.coverage[size_t(j) * f.width + i] << ", chord " << expected;
      }
  }
  std::cout << "[reference] " << name << ": max coverage error " << max_err << "\n";
}

std::vector<Camera> random_cameras(uint64_t seed, int n) {
  std::vector<Camera> c;
  for (int v = 0; v < n; ++v) c.push_back(random_camera(seed + v, 48, 64, 40, 64));
  return c;
}

TEST(ReferenceSelfCheck, AlignedViews) {
  BoxShape axis{{box(0, 0, 0, 4, 4, 7)}, {}};
  check_reference_coverage("axis grid", axis_aligned_grid(), axis,
                           {axis_camera({1, 0, 0}), axis_camera({0, -1, 0}), axis_camera({0, 0, 1}),
                            axis_camera({1, 0, 0}, glm::dvec3(0, 1, 0))});
  TetMesh m = diagonal_grid();
  Bounds b = mesh_bounds(m);
  check_reference_coverage("diagonal grid", m, {{b}, {}},
                           {diagonal_camera({1, 1, 0}, b), diagonal_camera({1, 1, 1}, b)});
}

TEST(ReferenceSelfCheck, RandomViews) {
  check_reference_coverage("cube", unit_cube_grid(6), {{box(0, 0, 0, 1, 1, 1)}, {}}, random_cameras(700, 3));
  check_reference_coverage("cavity", cavity_grid(), {{box(0, 0, 0, 1, 1, 1)}, {box(0.2, 0.2, 0.2, 0.8, 0.8, 0.8)}},
                           random_cameras(800, 3));
  check_reference_coverage("U shape", u_shaped_grid(),
                           {{box(0, 0, 0, 1.25, 0.75, 1)}, {box(0.25, 0, 0.5, 1, 0.75, 1)}},
                           random_cameras(900, 3));
  check_reference_coverage("two cubes", two_cubes(),
                           {{box(0, 0, 0, 1, 1, 1), box(1.5, 0.2, 0, 2.5, 1.2, 1)}, {}},
                           random_cameras(1000, 3));
}

}  // namespace
}  // namespace tetcast::test
