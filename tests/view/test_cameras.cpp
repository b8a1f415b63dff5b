// Cameras placed in the scene: perspective and orthographic scene cameras
// and explicit matrices, from outside the mesh, inside it and inside a
// cavity; the depth limit and the output depth. Images are compared with
// the brute-force reference, which clips every pixel's world-space ray
// against every tet; the camera's own arithmetic is checked against
// OpenGL's formulas written out here.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "reference/brute_force.hpp"
#include "reference/meshes.hpp"
#include "test_util.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"

namespace tetcast::test {
namespace {

constexpr double kPi = 3.14159265358979323846;

double diagonal(const Bounds& b) { return std::hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]); }

glm::dvec3 centre(const Bounds& b) {
  return {0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), 0.5 * (b.lo[2] + b.hi[2])};
}

double unit(uint64_t seed) { return 0.5 * (hash_unit(seed) + 1); }  // [0, 1]

// ---- The camera's arithmetic ----

TEST(CameraMath, SceneCameraProjectsAsOpenGl) {
  Camera c;
  c.width = 200;
  c.height = 100;
  SceneCamera s;
  s.position = {0, 0, 5};
  s.focal_point = {0, 0, 0};
  s.view_up = {0, 1, 0};
  s.view_angle = 30;
  s.clipping_range = std::make_pair(1.0, 10.0);
  c.scene = s;
  const ViewFrame f = make_view_frame(c, Bounds{});
  ASSERT_TRUE(f.perspective);
  const double half = std::tan(15 * kPi / 180);
  auto expect_screen = [&](glm::dvec3 p, double x, double y) {
    const glm::dvec3 q = f.project(p);
    EXPECT_NEAR(q.x, x, 1e-9) << p.x << " " << p.y << " " << p.z;
    EXPECT_NEAR(q.y, y, 1e-9) << p.x << " " << p.y << " " << p.z;
  };
  expect_screen({0, 0, 0}, 100, 50);                  // the focal point: the centre
  expect_screen({0, 3 * half, 2}, 100, 0);            // the top edge, 3 in front of the eye
  expect_screen({2 * 3 * half, 0, 2}, 200, 50);       // the right edge (aspect 2)
  expect_screen({-2 * 3 * half, -3 * half, 2}, 0, 100);
  // Window depth: OpenGL's (f + n) / (f - n) - 2 f n / ((f - n) d), mapped to [0, 1].
  for (double d : {1.0, 2.0, 5.0, 10.0}) {
    const glm::dvec3 q = f.project({0.3, -0.2, 5 - d});
    const double ndc = 11.0 / 9 - 20.0 / (9 * d);
    EXPECT_NEAR(f.window_depth(q.x, q.y, q.z), 0.5 * (ndc + 1), 1e-12) << d;
    EXPECT_NEAR(f.z_of_window_depth(q.x, q.y, 0.5 * (ndc + 1)), q.z, 1e-12) << d;
  }
  // A pixel's ray passes through the points that project to it, and its
  // depth t is the distance from the eye.
  const glm::dvec3 p(0.4, 0.7, -1.5);
  const glm::dvec3 q = f.project(p);
  const WorldRay ray = f.ray(q.x, q.y);
  const double t = f.ray_t(q.x, q.y, q.z);
  EXPECT_NEAR(glm::length(ray.origin - s.position), 0, 1e-12);
  EXPECT_NEAR(glm::length(ray.origin + t * ray.direction - p), 0, 1e-12);
  EXPECT_NEAR(t, glm::length(p - s.position), 1e-12);
}

TEST(CameraMath, MatricesEqualTheSceneCamera) {
  Camera a;
  a.width = 64;
  a.height = 48;
  SceneCamera s;
  s.position = {3, -2, 1};
  s.focal_point = {0.5, 0.4, 0.3};
  s.view_up = {0, 0, 1};
  s.view_angle = 40;
  s.clipping_range = std::make_pair(0.5, 20.0);
  a.scene = s;
  Camera b = a;
  b.scene.reset();
  b.matrices = CameraMatrices{glm::lookAt(s.position, s.focal_point, s.view_up),
                              glm::perspective(40 * kPi / 180, 64.0 / 48, 0.5, 20.0)};
  const ViewFrame fa = make_view_frame(a, Bounds{}), fb = make_view_frame(b, Bounds{});
  for (glm::dvec3 p : {glm::dvec3(0, 0, 0), glm::dvec3(1, 1, 1), glm::dvec3(-0.5, 2, 0.1)}) {
    const glm::dvec3 qa = fa.project(p), qb = fb.project(p);
    EXPECT_NEAR(glm::length(qa - qb), 0, 1e-9);
  }
}

TEST(CameraMath, BadCamerasAreRefused) {
  Camera c;
  SceneCamera s;
  s.position = s.focal_point = {1, 1, 1};
  c.scene = s;
  EXPECT_THROW(make_view_frame(c, Bounds{}), Error);
  s.focal_point = {0, 0, 0};
  s.view_up = {1, 1, 1};  // parallel to the view
  c.scene = s;
  EXPECT_THROW(make_view_frame(c, Bounds{}), Error);
  s.view_up = {0, 0, 1};
  s.clipping_range = std::make_pair(-1.0, 5.0);  // a perspective near plane behind the eye
  c.scene = s;
  EXPECT_THROW(make_view_frame(c, Bounds{}), Error);
  Camera m;
  m.matrices = CameraMatrices{glm::dmat4(1.0), glm::dmat4(0.0)};
  EXPECT_THROW(make_view_frame(m, Bounds{}), Error);
  // Mirrored: x flipped.
  glm::dmat4 mirror(1.0);
  mirror[0][0] = -1;
  m.matrices = CameraMatrices{mirror * glm::lookAt(glm::dvec3(0, 0, 5), glm::dvec3(0), glm::dvec3(0, 1, 0)),
                              glm::perspective(0.5, 1.0, 1.0, 10.0)};
  EXPECT_THROW(make_view_frame(m, Bounds{}), Error);
}

// ---- Images against the brute force ----

struct Comparison {
  double max_diff = 0;
  uint64_t covered = 0, near_zone = 0;
};

double channel_diff(const Image& a, const Image& b, size_t p) {
  double d = 0;
  for (int k = 0; k < 4; ++k) d = std::max(d, double(std::abs(a.rgba[4 * p + k] - b.rgba[4 * p + k])));
  return d;
}

// Renders with every ISA and compares each with the reference: the scalar
// path within 1e-5 per channel, the packet kernels within 1e-3.
Comparison compare(const PreparedMesh& pm, RenderOptions o, const std::string& label) {
  const verify::ReferenceImage ref = verify::reference_render(pm, o);
  Comparison c;
  std::vector<Isa> isas = packet_isas();
  isas.insert(isas.begin(), Isa::scalar);
  for (Isa isa : isas) {
    if (!isa_supported(isa)) continue;
    o.isa = isa;
    const RenderResult r = render(pm, o);
    const double tolerance = isa == Isa::scalar ? 1e-5 : 1e-3;
    EXPECT_EQ(r.stats.lost_pixels, 0u) << label << " " << isa_name(isa);
    int bad = 0;
    for (size_t p = 0; p < ref.coverage.size(); ++p) {
      const double d = channel_diff(r.image, ref.image, p);
      c.max_diff = std::max(c.max_diff, d);
      if (d > tolerance && bad++ < 3)
        ADD_FAILURE() << label << " " << isa_name(isa) << ": pixel (" << p % r.image.width << ","
                      << p / r.image.width << ") alpha " << r.image.rgba[4 * p + 3] << ", reference "
                      << ref.image.rgba[4 * p + 3] << ", coverage " << ref.coverage[p];
      if (isa == Isa::scalar) c.covered += ref.coverage[p] > 0;
    }
    c.near_zone = std::max(c.near_zone, r.stats.near_zone_pixels);
    if (!o.depth_opacity) continue;
    int bad_depth = 0;
    for (size_t p = 0; p < ref.depth.size(); ++p) {
      // Within a hair where the opacity reaches the threshold right at a
      // segment's end (rounding picks either segment).
      const double d = std::abs(double(r.depth[p]) - ref.depth[p]);
      if (d > 2e-3 && bad_depth++ < 3)
        ADD_FAILURE() << label << " " << isa_name(isa) << ": depth at (" << p % r.image.width << ","
                      << p / r.image.width << ") " << r.depth[p] << ", reference " << ref.depth[p];
    }
  }
  return c;
}

RenderOptions base_options(const PreparedMesh& pm, int width, int height, Integrator integrator) {
  RenderOptions o;
  o.camera.width = width;
  o.camera.height = height;
  o.transfer = modest_transfer();
  o.unit_distance = diagonal(pm.bounds);
  o.integrator = integrator;
  o.max_alpha = 1;
  return o;
}

// A perspective camera at `position` looking at `focal`, up picked at random.
SceneCamera scene_camera(glm::dvec3 position, glm::dvec3 focal, uint64_t seed) {
  SceneCamera s;
  s.position = position;
  s.focal_point = focal;
  glm::dvec3 up = random_direction(seed);
  if (glm::length(glm::cross(up, focal - position)) < 1e-3 * glm::length(focal - position)) up = {0, 0, 1};
  s.view_up = up;
  s.view_angle = 20 + 40 * unit(seed * 31 + 1);
  return s;
}

struct NamedMesh {
  std::string name;
  TetMesh mesh;
};

std::vector<NamedMesh> meshes() {
  std::vector<NamedMesh> all;
  all.push_back({"cube", unit_cube_grid(6)});
  all.push_back({"U shape", u_shaped_grid()});
  all.push_back({"two cubes", two_cubes()});
  all.push_back({"cavity", cavity_grid()});
  all.push_back({"jittered", jittered_grid()});
  return all;
}

TEST(Perspective, FromOutsideMatchesBruteForce) {
  for (NamedMesh& nm : meshes()) {
    auto pm = prepare(std::move(nm.mesh));
    const glm::dvec3 c = centre(pm->bounds);
    const double r = diagonal(pm->bounds);
    double worst = 0;
    for (uint64_t v = 0; v < 6; ++v) {
      const uint64_t seed = 1000 + 17 * v;
      const glm::dvec3 eye = c + (0.8 + 1.5 * unit(seed)) * r * random_direction(seed + 3);
      const glm::dvec3 focal = c + 0.1 * r * random_direction(seed + 5);
      RenderOptions o = base_options(*pm, 40 + int(30 * unit(seed + 7)), 36 + int(30 * unit(seed + 9)),
                                     v % 2 ? Integrator::paper : Integrator::exact);
      o.camera.scene = scene_camera(eye, focal, seed);
      std::ostringstream label;
      label << nm.name << " view " << v;
      const Comparison cmp = compare(*pm, o, label.str());
      EXPECT_GT(cmp.covered, 50u) << label.str();
      worst = std::max(worst, cmp.max_diff);
    }
    std::cout << "[cameras] perspective " << nm.name << ": 6 views, max channel difference " << worst << "\n";
  }
}

TEST(Perspective, CameraInsideTheMeshStartsAtTheNearPlane) {
  auto pm = prepare(unit_cube_grid(6));
  for (uint64_t v = 0; v < 6; ++v) {
    const uint64_t seed = 2000 + 13 * v;
    const glm::dvec3 eye(0.15 + 0.7 * unit(seed), 0.15 + 0.7 * unit(seed + 1), 0.15 + 0.7 * unit(seed + 2));
    const glm::dvec3 focal = eye + random_direction(seed + 4);
    RenderOptions o = base_options(*pm, 48, 40, Integrator::exact);
    o.camera.scene = scene_camera(eye, focal, seed);
    o.camera.scene->view_angle = 50;
    // Near planes from far inside a cell to beyond a whole cell (0.2).
    const double near = v % 3 == 0 ? 0.0 : v % 3 == 1 ? 0.03 : 0.25;
    if (near > 0) o.camera.scene->clipping_range = std::make_pair(near, 3.0);
    std::ostringstream label;
    label << "inside the cube, view " << v << ", near " << near;
    const Comparison cmp = compare(*pm, o, label.str());
    if (near < 0.1) EXPECT_EQ(cmp.covered, 48u * 40u) << label.str() << ": every ray starts inside the mesh";
    if (near < 0.1) EXPECT_EQ(cmp.near_zone, 48u * 40u) << label.str();
    std::cout << "[cameras] " << label.str() << ": max channel difference " << cmp.max_diff << "\n";
  }
}

// Every blend mode from outside (perspective) and from inside the mesh
// (the near zone's walk, which casts such rays whole), with the depth
// output, against the reference's own version of each mode.
TEST(Perspective, BlendModesMatchBruteForce) {
  auto pm = prepare(u_shaped_grid());
  auto cube = prepare(unit_cube_grid(6));
  const glm::dvec3 c = centre(pm->bounds);
  const double r = diagonal(pm->bounds);
  for (BlendMode mode : {BlendMode::maximum, BlendMode::minimum, BlendMode::average, BlendMode::additive}) {
    double worst = 0;
    for (uint64_t v = 0; v < 2; ++v) {
      const uint64_t seed = 3000 + 11 * v;
      RenderOptions o = base_options(*pm, 44, 38, Integrator::exact);
      o.blend = mode;
      o.depth_opacity = 0.05;
      o.camera.scene = scene_camera(c + (1 + unit(seed)) * r * random_direction(seed + 3), c, seed);
      const Comparison out = compare(*pm, o, std::string(blend_name(mode)) + " outside");
      EXPECT_GT(out.covered, 50u);
      const glm::dvec3 eye(0.2 + 0.6 * unit(seed), 0.2 + 0.6 * unit(seed + 1), 0.2 + 0.6 * unit(seed + 2));
      RenderOptions in = base_options(*cube, 40, 36, Integrator::exact);
      in.blend = mode;
      in.depth_opacity = 0.05;
      in.camera.scene = scene_camera(eye, eye + random_direction(seed + 4), seed);
      in.camera.scene->view_angle = 50;
      const Comparison inside = compare(*cube, in, std::string(blend_name(mode)) + " inside");
      EXPECT_EQ(inside.near_zone, 40u * 36u);
      worst = std::max({worst, out.max_diff, inside.max_diff});
    }
    std::cout << "[cameras] blend " << blend_name(mode) << ": max channel difference " << worst << "\n";
  }
}

// Hostile placements on the unit cube grid (points every 0.2): the eye on
// a grid point, the near plane through a layer of points, views along the
// axes from the grid's own points (rays through edges and vertices).
TEST(Perspective, EyeOnAVertexAndNearPlaneThroughPoints) {
  auto pm = prepare(unit_cube_grid(6));
  struct Placement {
    glm::dvec3 eye, focal;
    std::optional<std::pair<double, double>> clip;
    const char* what;
  };
  const Placement all[] = {
      {{0.4, 0.4, 0.4}, {0.4, 0.4, 1.4}, std::nullopt, "eye on a grid point, looking along +z"},
      {{0.4, 0.4, 0.4}, {1.4, 1.4, 1.4}, std::nullopt, "eye on a grid point, looking along the diagonal"},
      {{0.5, 0.5, -0.2}, {0.5, 0.5, 1}, std::make_pair(0.4, 3.0), "near plane through the points z = 0.2"},
      {{0.6, 0.4, -1.0}, {0.6, 0.4, 0}, std::nullopt, "outside, along z, eye above a grid line"},
      {{0.6, 0.6, 0.6}, {0.6, 0.6, -1}, std::make_pair(0.2, 3.0), "on a point, near plane through the next layer"},
  };
  for (const Placement& p : all) {
    RenderOptions o = base_options(*pm, 41, 41, Integrator::exact);
    SceneCamera s;
    s.position = p.eye;
    s.focal_point = p.focal;
    s.view_up = std::abs(p.focal.z - p.eye.z) > 0.5 && std::abs(p.focal.x - p.eye.x) < 1e-9 ? glm::dvec3(0, 1, 0)
                                                                                             : glm::dvec3(0, 0, 1);
    s.view_angle = 60;
    s.clipping_range = p.clip;
    o.camera.scene = s;
    const Comparison cmp = compare(*pm, o, p.what);
    EXPECT_GT(cmp.covered, 400u) << p.what;
    std::cout << "[cameras] " << p.what << ": max channel difference " << cmp.max_diff << ", near-zone pixels "
              << cmp.near_zone << "\n";
  }
}

TEST(Perspective, CameraInsideACavity) {
  auto pm = prepare(cavity_grid());  // the cavity is [0.2, 0.8]^3
  for (uint64_t v = 0; v < 4; ++v) {
    const uint64_t seed = 3000 + 7 * v;
    const glm::dvec3 eye = glm::dvec3(0.5) + 0.15 * random_direction(seed);
    RenderOptions o = base_options(*pm, 44, 44, Integrator::exact);
    o.camera.scene = scene_camera(eye, eye + random_direction(seed + 2), seed);
    o.camera.scene->view_angle = 70;
    // Views 2 and 3: a near plane beyond the cavity's nearest wall.
    if (v >= 2) o.camera.scene->clipping_range = std::make_pair(0.3, 3.0);
    std::ostringstream label;
    label << "inside the cavity, view " << v;
    const Comparison cmp = compare(*pm, o, label.str());
    // Every ray leaves the cavity into the mesh around it.
    EXPECT_EQ(cmp.covered, 44u * 44u) << label.str();
    std::cout << "[cameras] " << label.str() << ": max channel difference " << cmp.max_diff
              << ", near-zone pixels " << cmp.near_zone << "\n";
  }
}

TEST(Orthographic, SceneCameraMatchesTheFittedCamera) {
  auto pm = prepare(u_shaped_grid());
  const glm::dvec3 c = centre(pm->bounds);
  const double r = 0.5 * diagonal(pm->bounds);
  RenderOptions fitted = base_options(*pm, 60, 50, Integrator::exact);
  fitted.camera.view_dir = glm::normalize(glm::dvec3(-1, -0.4, -0.7));
  fitted.camera.up = glm::dvec3(0, 0, 1);
  fitted.camera.zoom = 1.3;
  fitted.isa = Isa::scalar;
  const RenderResult a = render(*pm, fitted);
  RenderOptions scene = fitted;
  SceneCamera s;
  s.parallel = true;
  s.position = c - 3 * r * fitted.camera.view_dir;
  s.focal_point = c;
  s.view_up = {0, 0, 1};
  s.parallel_scale = r / fitted.camera.zoom;
  scene.camera.scene = s;
  const RenderResult b = render(*pm, scene);
  double worst = 0;
  for (size_t p = 0; p < a.image.rgba.size() / 4; ++p) worst = std::max(worst, channel_diff(a.image, b.image, p));
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(a.stats.active_pixels, b.stats.active_pixels);
  // And from inside: the near plane cuts the mesh.
  s.position = c + glm::dvec3(0.1, 0.05, 0.1);
  s.focal_point = s.position + fitted.camera.view_dir;
  s.clipping_range = std::make_pair(0.0, 3 * r);
  scene.camera.scene = s;
  const Comparison cmp = compare(*pm, scene, "orthographic from inside");
  EXPECT_GT(cmp.near_zone, 0u);
}

// ---- Intermixing ----

// A sphere's window depth per pixel (1 where the ray misses it): the
// z-buffer of an opaque sphere drawn before the volume.
std::vector<float> sphere_depth(const ViewFrame& f, glm::dvec3 centre, double radius) {
  std::vector<float> depth(size_t(f.width) * f.height, 1.0f);
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      const WorldRay ray = f.ray(i + 0.5, j + 0.5);
      const glm::dvec3 oc = ray.origin - centre;
      const double b = glm::dot(oc, ray.direction), c = glm::dot(oc, oc) - radius * radius;
      const double disc = b * b - c;
      if (disc < 0) continue;
      // Orthographic rays are whole lines: the sphere's front beyond the near plane.
      const double t = -b - std::sqrt(disc);
      if (t < f.ray_t(i + 0.5, j + 0.5, f.near_z)) continue;
      // The sphere point's window depth, from its own projection.
      const glm::dvec3 q = f.project(ray.origin + t * ray.direction);
      depth[size_t(j) * f.width + i] = float(f.window_depth(q.x, q.y, q.z));
    }
  return depth;
}

TEST(DepthLimit, AnOpaqueSphereInsideTheVolumeOccludesIt) {
  auto pm = prepare(unit_cube_grid(6));
  for (int view = 0; view < 3; ++view) {
    const bool perspective = view != 1;
    RenderOptions o = base_options(*pm, 56, 48, Integrator::exact);
    // View 2 from inside the mesh, the sphere ahead.
    SceneCamera s = view == 2 ? scene_camera({0.1, 0.15, 0.2}, {0.5, 0.5, 0.5}, 78)
                              : scene_camera({2.6, -1.7, 1.9}, {0.5, 0.5, 0.5}, 77);
    s.parallel = !perspective;
    s.parallel_scale = 0.9;
    o.camera.scene = s;
    const ViewFrame f = make_view_frame(o.camera, pm->bounds);
    const std::vector<float> depth = sphere_depth(f, {0.5, 0.5, 0.5}, 0.3);
    o.depth_limit = depth;
    o.depth_opacity = 0.3;
    const std::string label = view == 0 ? "sphere, perspective" : view == 1 ? "sphere, orthographic"
                                                                : "sphere, from inside";
    compare(*pm, o, label);
    // Where the sphere is, the volume in front of it is thinner: less
    // opacity than without the sphere, and never any beyond it.
    RenderOptions open = o;
    open.depth_limit = {};
    open.isa = o.isa = Isa::scalar;
    const RenderResult with = render(*pm, o), without = render(*pm, open);
    uint64_t occluded = 0;
    for (size_t p = 0; p < depth.size(); ++p) {
      if (depth[p] >= 1) {
        EXPECT_EQ(with.image.rgba[4 * p + 3], without.image.rgba[4 * p + 3]) << label;
        continue;
      }
      ++occluded;
      EXPECT_LT(with.image.rgba[4 * p + 3], without.image.rgba[4 * p + 3]) << label;
      if (with.depth[p] < 1) EXPECT_LE(with.depth[p], depth[p] + 1e-6) << label;
    }
    EXPECT_GT(occluded, 40u) << label;
  }
}

TEST(DepthLimit, WrongSizeIsRefused) {
  auto pm = prepare(unit_cube_grid(3));
  RenderOptions o;
  o.camera.width = o.camera.height = 8;
  std::vector<float> depth(10, 0.5f);
  o.depth_limit = depth;
  EXPECT_THROW(render(*pm, o), Error);
}

// ---- The command line ----

TEST(CameraCli, SceneCameraOptions) {
  const std::string dir = testing::TempDir();
  const std::string png = dir + "/camera_cli.png", json = dir + "/camera_cli.json";
  // The demo mesh spans [0, 1]^3: from inside, every ray starts at the near plane.
  CommandResult r = run_cli("render --demo --size 24 --position 0.5,0.5,0.5 --focal-point 1,0.7,0.6 "
                            "--view-angle 60 -o '" + png + "' --stats-json '" + json + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  CommandResult stats = run_command("cat '" + json + "'");
  EXPECT_NE(stats.output.find("\"near_zone_pixels\": 576"), std::string::npos) << stats.output;
  EXPECT_NE(stats.output.find("\"active_pixels\": 576"), std::string::npos) << stats.output;
  r = run_cli("render --demo --size 24 --focal-point 1,1,1 -o '" + png + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("need --position"), std::string::npos) << r.output;
  r = run_cli("render --demo --size 24 --position 2,2,2 --clipping-range 3,1 -o '" + png + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("clipping range"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace tetcast::test
