// Shading (tetcast/shading.hpp) against independent references: the flat
// normals of a linear field are its gradient (closed form), shaded renders
// equal the brute-force reference's own shading (orthographic and
// perspective, both integrators, flat and smooth normals, a light off the
// view, gradient opacity), shading off leaves the image as it was, and the
// shaded isosurface of the distance field |x| is lit as the sphere's
// analytic normal says.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "integration/shading.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "verify/brute_force.hpp"
#include "view/view_transform.hpp"

namespace tetcast::test {
namespace {

using verify::reference_render;
using verify::ReferenceImage;

// A grid with every interior point moved at random by up to `jitter` of a
// cell, so that no two tets have the same shape.
TetMesh random_mesh(uint64_t seed, int n, double jitter) {
  const double h = 1.0 / (n - 1);
  TetMesh m = rectilinear_mesh(linspace(0, 1, n), linspace(0, 1.3, n), linspace(0, 0.8, n), {}, "random mesh");
  for (int k = 1; k + 1 < n; ++k)
    for (int j = 1; j + 1 < n; ++j)
      for (int i = 1; i + 1 < n; ++i) {
        const size_t p = size_t(i + n * (j + n * k));
        m.x[p] += jitter * h * hash_unit(seed * 7 + 3 * p);
        m.y[p] += jitter * h * hash_unit(seed * 7 + 3 * p + 1);
        m.z[p] += jitter * h * hash_unit(seed * 7 + 3 * p + 2);
      }
  set_smooth_scalar(m);
  return m;
}

TEST(ShadingNormals, FlatNormalsOfALinearFieldAreItsGradient) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    TetMesh m = random_mesh(seed, 6, 0.2);
    const glm::dvec3 a(hash_unit(seed * 11), 3 * hash_unit(seed * 13), 0.5 + hash_unit(seed * 17));
    for (size_t p = 0; p < m.point_count(); ++p) m.scalar[p] = 2.5 + a.x * m.x[p] + a.y * m.y[p] + a.z * m.z[p];
    auto pm = prepare(std::move(m));
    ASSERT_EQ(mesh_info(*pm).folded_faces, 0u);
    for (Normals normals : {Normals::flat, Normals::smooth}) {
      Shading s;
      s.shade = true;
      s.normals = normals;
      const ShadingFrame frame(pm->mesh, pm->point_scalars(), s);
      double worst = 0;
      for (uint32_t t = 0; t < pm->mesh.tet_count(); ++t) {
        // Anywhere in the tet: its centroid.
        glm::dvec3 c(0);
        for (int k = 0; k < 4; ++k) {
          const uint32_t v = pm->mesh.tets[4 * t + k];
          c += 0.25 * glm::dvec3(pm->mesh.x[v], pm->mesh.y[v], pm->mesh.z[v]);
        }
        worst = std::max(worst, glm::length(frame.gradient(t, c) - a) / glm::length(a));
      }
      EXPECT_LT(worst, 1e-10) << "seed " << seed << " " << normals_name(normals);
    }
  }
}

struct ShadeCase {
  std::string name;
  Integrator integrator;
  Normals normals;
  double ambient, diffuse, specular, power;
  std::optional<glm::dvec3> light;
  bool gradient_opacity;
  BlendMode blend = BlendMode::composite;
  bool surfaces = false;  // isosurfaces at two values (lit at their crossings)
};

std::vector<ShadeCase> shade_cases() {
  return {{"exact flat headlight", Integrator::exact, Normals::flat, 0.1, 0.9, 0, 10, {}, false},
          {"exact smooth specular", Integrator::exact, Normals::smooth, 0.2, 0.7, 0.5, 20, {}, false},
          {"paper flat light", Integrator::paper, Normals::flat, 0.1, 0.8, 0.3, 8, glm::dvec3(1, 2, -0.5), false},
          {"paper smooth", Integrator::paper, Normals::smooth, 0, 1, 0, 10, {}, false},
          {"exact smooth light, gradient opacity", Integrator::exact, Normals::smooth, 0.05, 0.8, 0.4, 30,
           glm::dvec3(-1, 0.3, 0.2), true},
          {"exact smooth with isosurfaces", Integrator::exact, Normals::smooth, 0.1, 0.8, 0.3, 10, {}, false,
           BlendMode::composite, true},
          {"isosurfaces alone, flat", Integrator::exact, Normals::flat, 0.1, 0.9, 0.2, 10, glm::dvec3(0, 1, 1), false,
           BlendMode::isosurface, true}};
}

RenderOptions shaded_options(const ShadeCase& c, const Camera& camera) {
  RenderOptions o;
  o.camera = camera;
  o.transfer = modest_transfer();
  o.integrator = c.integrator;
  o.unit_distance = 0.3;
  o.shading.shade = true;
  o.shading.normals = c.normals;
  o.shading.ambient = c.ambient;
  o.shading.diffuse = c.diffuse;
  o.shading.specular = c.specular;
  o.shading.specular_power = c.power;
  o.shading.light_dir = c.light;
  if (c.gradient_opacity) o.shading.gradient_opacity = {{0.5, 1}, {2, 0.2}};
  o.blend = c.blend;
  if (c.surfaces) {
    o.iso_values = {0.2, 1.1};  // of smooth_scalar, which spans about [-1.6, 2.3] here
    o.iso_opacity = 0.6;
  }
  return o;
}

double max_channel_diff(const Image& a, const Image& b) {
  double d = 0;
  for (size_t k = 0; k < a.rgba.size(); ++k) d = std::max(d, double(std::abs(a.rgba[k] - b.rgba[k])));
  return d;
}

double max_channel(const Image& a) { return *std::max_element(a.rgba.begin(), a.rgba.end()); }

// Shaded renders on the scalar path (the packets: ShadingPackets)
// against the reference, which differs from the unshaded image by far
// more than the tolerance.
void check_against_reference(const PreparedMesh& pm, const Camera& camera, const std::string& view) {
  for (const ShadeCase& c : shade_cases()) {
    RenderOptions o = shaded_options(c, camera);
    o.isa = Isa::scalar;  // (the packets: ShadingPackets)
    const RenderResult got = render(pm, o);
    const ReferenceImage ref = reference_render(pm, o);
    const double diff = max_channel_diff(got.image, ref.image);

    RenderOptions plain = o;
    plain.shading = {};
    const double shading_effect = max_channel_diff(render(pm, plain).image, ref.image);
    EXPECT_LT(diff, 1e-4) << view << " [" << c.name << "]";
    EXPECT_GT(shading_effect, 0.02) << view << " [" << c.name << "]: shading changes nothing";
    std::cout << "[shading] " << view << " [" << c.name << "]: max channel difference from the reference " << diff
              << " (shading changes it by up to " << shading_effect << ")\n";
  }
}

// Jittered by a fifth of a cell at most, so that no tet folds over
// another (folded tets overlap, and which of them a stretch of the ray
// belongs to, and so its flat normal, is then a matter of choice).
TEST(ShadingReference, Orthographic) {
  auto pm = prepare(random_mesh(21, 6, 0.2));
  ASSERT_EQ(mesh_info(*pm).folded_faces, 0u);
  for (uint64_t v = 0; v < 3; ++v) check_against_reference(*pm, random_camera(700 + v, 40, 56, 40, 56), "orthographic " + std::to_string(v));
}

TEST(ShadingReference, Perspective) {
  auto pm = prepare(random_mesh(22, 6, 0.2));
  Camera camera;
  camera.width = 48;
  camera.height = 40;
  SceneCamera s;
  s.position = {2.2, -1.6, 1.9};
  s.focal_point = {0.5, 0.6, 0.4};
  s.view_up = glm::dvec3(0, 0, 1);
  s.view_angle = 40;
  camera.scene = s;
  check_against_reference(*pm, camera, "perspective outside");
  s.position = {0.45, 0.5, 0.35};  // inside the mesh: the near zone's world walk
  s.focal_point = {1, 1.3, 0.8};
  s.view_angle = 70;
  camera.scene = s;
  check_against_reference(*pm, camera, "perspective inside");
}

// Every shaded frame of point data runs on the packet kernels: flat
// normals from each tet's light along the view (orthographic) or per lane
// from the tet's normal (perspective), smooth ones per lane from the
// points' gradients carried along the walk, with gradient opacity and lit
// isosurfaces: the same image as the scalar path's on every instruction
// set, within the float walk's tolerance.
Camera perspective_camera(uint64_t v) {
  Camera camera;
  camera.width = 56;
  camera.height = 48;
  SceneCamera s;
  const double a = 0.9 + 1.3 * double(v);
  s.position = {0.5 + 2.4 * std::cos(a), 0.65 + 2.4 * std::sin(a), 1.6 - 0.5 * double(v)};
  s.focal_point = {0.5, 0.65, 0.4};
  s.view_up = glm::dvec3(0, 0, 1);
  s.view_angle = 35 + 10 * double(v);
  camera.scene = s;
  return camera;
}

TEST(ShadingPackets, EqualTheScalarPath) {
  auto pm = prepare(random_mesh(51, 7, 0.2));
  std::vector<ShadeCase> cases;
  for (const ShadeCase& c : shade_cases()) {
    cases.push_back(c);
    ShadeCase with_opacity = c;  // gradient opacity on every flat case
    with_opacity.name += ", gradient opacity";
    with_opacity.gradient_opacity = true;
    cases.push_back(with_opacity);
  }
  ShadeCase surfaces = shade_cases()[2];  // a light off the view, specular
  surfaces.name += ", with isosurfaces";
  surfaces.surfaces = true;
  cases.push_back(surfaces);
  // A narrow highlight (the kernels' power series on the specular term).
  cases.push_back({"exact flat sharp highlight", Integrator::exact, Normals::flat, 0.05, 0.5, 0.9, 60, {}, false});
  ShadeCase opacity_alone = shade_cases()[0];
  opacity_alone.name = "gradient opacity alone";
  opacity_alone.gradient_opacity = true;
  cases.push_back(opacity_alone);
  for (const ShadeCase& c : cases) {
    for (uint64_t v = 0; v < 4; ++v) {
      const bool perspective = v >= 2;
      const Camera camera = perspective ? perspective_camera(v - 2) : random_camera(800 + v, 48, 64, 48, 64);
      RenderOptions o = shaded_options(c, camera);
      if (c.name == "gradient opacity alone") o.shading.shade = false;
      o.isa = Isa::scalar;
      const RenderResult scalar = render(*pm, o);
      RenderOptions plain = o;
      plain.shading = {};
      const double effect = max_channel_diff(scalar.image, render(*pm, plain).image);
      EXPECT_GT(effect, 0.02) << c.name;
      for (Isa isa : packet_isas()) {
        if (!isa_supported(isa)) continue;
        o.isa = isa;
        const RenderResult packets = render(*pm, o);
        EXPECT_EQ(packets.stats.isa, isa_name(isa)) << c.name;
        const double diff = max_channel_diff(packets.image, scalar.image);
        EXPECT_LT(diff, 1e-3) << c.name << " " << isa_name(isa) << " view " << v;
        std::cout << "[shading] packets " << isa_name(isa) << " [" << c.name << "] "
                  << (perspective ? "perspective" : "orthographic") << " view " << v
                  << ": max channel difference from the scalar path " << diff << " (shading changes it by up to "
                  << effect << ")\n";
      }
    }
  }
}

// The points' gradients of smooth normals are kept by the prepared mesh
// for its next frames: a mesh with other scalars (with_scalars) must not
// see the first one's, and frames after the first must not change.
TEST(ShadingSmooth, KeptGradientsFollowTheScalars) {
  const TetMesh m = random_mesh(61, 6, 0.2);
  auto pm = prepare(m);
  RenderOptions o = shaded_options(shade_cases()[1], random_camera(950, 48, 48, 48, 48));
  ASSERT_EQ(o.shading.normals, Normals::smooth);
  const RenderResult first = render(*pm, o);
  EXPECT_EQ(render(*pm, o).image.rgba, first.image.rgba);
  std::vector<double> other(m.scalar.size());
  for (size_t p = 0; p < other.size(); ++p) other[p] = m.x[p] * m.x[p] - 2 * m.y[p] + 0.5 * m.z[p];
  auto replaced = with_scalars(pm, other);
  TetMesh fresh = m;
  fresh.scalar = other;
  auto afresh = prepare(fresh);
  o.scalar_range = std::make_pair(-3.0, 2.0);
  const double diff = max_channel_diff(render(*replaced, o).image, render(*afresh, o).image);
  EXPECT_LT(diff, 1e-6);
  EXPECT_GT(max_channel_diff(render(*replaced, o).image, render(*pm, o).image), 0.02);
}

TEST(ShadingOff, LeavesTheImageAsItWas) {
  auto pm = prepare(random_mesh(31, 6, 0.2));
  RenderOptions plain;
  plain.camera = random_camera(42, 64, 64, 64, 64);
  plain.transfer = modest_transfer();
  RenderOptions off = plain;  // every setting but the switches
  off.shading.specular = 0.7;
  off.shading.ambient = 0.4;
  off.shading.normals = Normals::smooth;
  off.shading.light_dir = glm::dvec3(1, 0, 0);
  for (Isa isa : {Isa::scalar, Isa::automatic}) {
    plain.isa = off.isa = isa;
    const RenderResult a = render(*pm, plain), b = render(*pm, off);
    EXPECT_EQ(a.image.rgba, b.image.rgba) << isa_name(isa);
    EXPECT_EQ(a.stats.isa, b.stats.isa) << "shading off keeps the kernels";
  }
  // Lit by ambient 1 alone, a segment adds what it added unlit (D = 1,
  // S = 0): the image up to the rounding of taking the contribution out
  // and putting it back.
  RenderOptions ambient = plain;
  ambient.isa = plain.isa = Isa::scalar;
  ambient.shading.shade = true;
  ambient.shading.ambient = 1;
  ambient.shading.diffuse = 0;
  const double diff = max_channel_diff(render(*pm, plain).image, render(*pm, ambient).image);
  EXPECT_LT(diff, 1e-6);
  // ... and a gradient opacity of 1 everywhere changes nothing either.
  RenderOptions unit = plain;
  unit.shading.gradient_opacity = {{0, 1}, {10, 1}};
  EXPECT_LT(max_channel_diff(render(*pm, plain).image, render(*pm, unit).image), 1e-6);
}

TEST(ShadingErrors, AreClear) {
  auto pm = prepare(random_mesh(41, 4, 0.2));
  RenderOptions o;
  o.camera.width = o.camera.height = 16;
  o.shading.shade = true;
  auto message = [&](const RenderOptions& opt) {
    try {
      render(*pm, opt);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  RenderOptions mip = o;
  mip.blend = BlendMode::maximum;
  EXPECT_NE(message(mip).find("composite or isosurface"), std::string::npos);
  RenderOptions bad = o;
  bad.shading.specular = -1;
  EXPECT_NE(message(bad).find("specular"), std::string::npos);
  bad = o;
  bad.shading.light_dir = glm::dvec3(0);
  EXPECT_NE(message(bad).find("light direction"), std::string::npos);
  bad = o;
  bad.shading.gradient_opacity = {{1, 0.5}, {1, 0.7}};
  EXPECT_NE(message(bad).find("ascending"), std::string::npos);
  // Cell data has no gradient.
  TetMesh cells = random_mesh(41, 4, 0.2);
  cells.cell_scalar.assign(cells.tet_count(), 1.0);
  for (size_t t = 0; t < cells.tet_count(); ++t) cells.cell_scalar[t] = double(t % 7);
  auto cell_mesh = prepare(std::move(cells));
  try {
    render(*cell_mesh, o);
    ADD_FAILURE() << "cell data shaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cell data"), std::string::npos) << e.what();
  }
}

// ---- The shaded isosurface of the distance field ----

constexpr double kRadius = 0.55;

TetMesh distance_cube() {
  TetMesh m = rectilinear_mesh(linspace(-1, 1, 21), linspace(-1, 1, 21), linspace(-1, 1, 21));
  m.scalar.resize(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) m.scalar[i] = std::sqrt(m.x[i] * m.x[i] + m.y[i] * m.y[i] + m.z[i] * m.z[i]);
  return m;
}

struct SphereLight {
  double centre = 0, worst = 0, mean = 0;
  int checked = 0;
};

// A white opaque isosurface lit by diffuse 1 and a headlight: each pixel
// is n.v, n the sphere's normal at the ray's first hit and v towards the
// eye: 1 at the disk's centre, falling to 0 at the rim.
SphereLight check_sphere(const PreparedMesh& pm, const Camera& camera, Normals normals, double tolerance,
                         const std::string& label) {
  RenderOptions o;
  o.camera = camera;
  o.transfer = TransferFunction({{0, 1, 1, 1, 0}, {255, 1, 1, 1, 0}});
  o.blend = BlendMode::isosurface;
  o.iso_values = {kRadius};
  o.iso_color = glm::dvec3(1, 1, 1);
  o.shading.shade = true;
  o.shading.normals = normals;
  const RenderResult r = render(pm, o);
  const ViewFrame f = make_view_frame(o.camera, pm.bounds);
  SphereLight s;
  double best_centre = 1e9;
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      const WorldRay ray = f.ray(i + 0.5, j + 0.5);
      const glm::dvec3 d = glm::normalize(ray.direction);
      const double along = -glm::dot(ray.origin, d);
      const double miss = glm::length(ray.origin + along * d);
      if (miss > 0.9 * kRadius) continue;  // off the rim, where a pixel spans a range of normals
      const glm::dvec3 hit = ray.origin + (along - std::sqrt(kRadius * kRadius - miss * miss)) * d;
      const double expected = glm::dot(hit / kRadius, -d);
      const double got = r.image.pixel(i, j)[0];
      const double err = std::abs(got - expected);
      s.worst = std::max(s.worst, err);
      s.mean += err;
      ++s.checked;
      if (miss < best_centre) best_centre = miss, s.centre = got;
      if (err > tolerance && s.checked < 1000000)
        ADD_FAILURE() << label << ": pixel (" << i << "," << j << ") lit " << got << ", the sphere's n.v " << expected;
    }
  s.mean /= std::max(s.checked, 1);
  std::cout << "[shading] sphere " << label << " " << normals_name(normals) << ": centre " << s.centre
            << ", |lit - n.v| mean " << s.mean << " worst " << s.worst << " over " << s.checked << " pixels\n";
  EXPECT_GT(s.checked, 500) << label;
  EXPECT_NEAR(s.centre, 1, tolerance) << label;
  return s;
}

Camera sphere_orthographic() {
  Camera c;
  c.view_dir = {1, 0.3, 0.2};
  c.width = c.height = 96;
  return c;
}

Camera sphere_perspective() {
  Camera c;
  c.width = c.height = 64;
  SceneCamera s;
  s.position = {2.5, -1.5, 1.2};
  s.focal_point = {0, 0, 0};
  s.view_up = glm::dvec3(0, 0, 1);
  s.view_angle = 35;
  c.scene = s;
  return c;
}

TEST(ShadingIsosurface, SphereLitAsItsNormalSays) {
  auto pm = prepare(distance_cube());
  // Flat: each tet's gradient, off the sphere's normal by up to about the
  // cell size over the radius; smooth: the interpolated point gradients,
  // much closer.
  const SphereLight flat = check_sphere(*pm, sphere_orthographic(), Normals::flat, 0.12, "orthographic");
  const SphereLight smooth = check_sphere(*pm, sphere_orthographic(), Normals::smooth, 0.025, "orthographic");
  EXPECT_LT(smooth.mean, flat.mean);
  check_sphere(*pm, sphere_perspective(), Normals::flat, 0.12, "perspective");
  check_sphere(*pm, sphere_perspective(), Normals::smooth, 0.025, "perspective");
}

}  // namespace
}  // namespace tetcast::test
