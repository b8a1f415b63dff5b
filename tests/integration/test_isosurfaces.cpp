// Isosurfaces during the walk against the sphere they approximate: the
// distance field |x| on a tetrahedralised cube [-1, 1]^3, whose isosurface
// at R is (up to the linear interpolation's chordal error) the sphere of
// radius R. The covered pixels must be those whose ray passes within R of
// the centre (the disk of the projected radius, up to a pixel at the rim),
// and the depth output the ray's first intersection with the sphere, for
// orthographic and perspective cameras, outside and inside the mesh.
#include <cmath>
#include <iostream>
#include <string>

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"

namespace tetcast::test {
namespace {

constexpr double kRadius = 0.55;
constexpr int kPoints = 21;  // per axis: cells of 0.1

TetMesh distance_cube() {
  TetMesh m = rectilinear_mesh(linspace(-1, 1, kPoints), linspace(-1, 1, kPoints), linspace(-1, 1, kPoints));
  m.scalar.resize(m.x.size());
  for (size_t i = 0; i < m.x.size(); ++i) m.scalar[i] = std::sqrt(m.x[i] * m.x[i] + m.y[i] * m.y[i] + m.z[i] * m.z[i]);
  return m;
}

// The linear interpolant of |x| over a tet of diameter d lies above |x|
// by at most d^2 / (8 r) (|x|'s Hessian is at most 1/r), so the drawn
// surface lies inside the sphere by at most that: 0.03 / (8 * 0.5) here
// with d the cells' diagonal 0.1 sqrt 3.
constexpr double kChordal = 3 * 0.1 * 0.1 / (8 * (kRadius - 0.05));

struct Check {
  int covered = 0, rim = 0, wrong = 0, depth_checked = 0;
  double worst_depth = 0;
};

Check check_view(const PreparedMesh& pm, RenderOptions o, Isa isa, const std::string& label) {
  o.isa = isa;
  o.transfer = TransferFunction({{0, 1, 1, 1, 0}, {255, 1, 1, 1, 0}});
  o.blend = BlendMode::isosurface;
  o.iso_values = {kRadius};
  o.iso_opacity = 1;
  o.depth_opacity = 0.5;
  const RenderResult r = render(pm, o);
  const ViewFrame f = make_view_frame(o.camera, pm.bounds);
  Check c;
  const double pixel = 2.0 * std::sqrt(3.0) / std::max(f.width, f.height);  // generous: the cube's diameter over the image
  for (int j = 0; j < f.height; ++j)
    for (int i = 0; i < f.width; ++i) {
      const double X = i + 0.5, Y = j + 0.5;
      const WorldRay ray = f.ray(X, Y);
      const glm::dvec3 d = glm::normalize(ray.direction);
      // The ray's closest approach to the centre, beyond its start.
      const double along = -glm::dot(ray.origin, d);
      const glm::dvec3 closest = ray.origin + along * d;
      const double miss = glm::length(closest);
      const bool sphere = miss < kRadius && along + std::sqrt(kRadius * kRadius - miss * miss) > 0;
      const bool drawn = r.image.pixel(i, j)[3] > 0.5f;
      const bool near_rim = std::abs(miss - kRadius) < 1.5 * pixel * (std::abs(along) + 1);
      if (drawn != sphere) {
        if (near_rim) ++c.rim;
        else if (c.wrong++ < 4)
          ADD_FAILURE() << label << ": pixel (" << i << "," << j << ") drawn " << drawn << ", ray passes " << miss
                        << " from the centre";
      }
      c.covered += drawn;
      if (!drawn || !sphere || miss > 0.9 * kRadius) continue;
      // The first intersection beyond the ray's start (the eye may be
      // inside the mesh, never inside the sphere here).
      const double half = std::sqrt(kRadius * kRadius - miss * miss);
      const double t_world = along - half;  // along the unit direction from the origin
      const double t_got = f.ray_t(X, Y, f.z_of_window_depth(X, Y, r.depth[size_t(j) * f.width + i]));
      const double got = t_got * glm::length(ray.direction);
      // The drawn surface lies inside the sphere by up to kChordal along
      // its normal: along the ray, that much over the cosine of incidence.
      const double tolerance = kChordal / (half / kRadius) + 1e-4;
      const double err = got - t_world;
      c.worst_depth = std::max(c.worst_depth, std::abs(err));
      ++c.depth_checked;
      if ((err < -1e-4 || err > tolerance) && c.wrong++ < 4)
        ADD_FAILURE() << label << ": pixel (" << i << "," << j << ") depth " << got << ", sphere " << t_world
                      << " (tolerance " << tolerance << ")";
    }
  EXPECT_EQ(c.wrong, 0) << label;
  EXPECT_GT(c.depth_checked, 100) << label;
  std::cout << "[iso] " << label << " (" << isa_name(isa) << "): " << c.covered << " covered, " << c.rim
            << " rim pixels off by rounding, depth within " << c.worst_depth << " (chordal bound " << kChordal
            << ")\n";
  return c;
}

TEST(Isosurface, SphereOrthographic) {
  auto pm = prepare(distance_cube());
  RenderOptions o;
  o.camera.view_dir = {1, 0.3, 0.2};
  o.camera.width = 72;
  o.camera.height = 64;
  check_view(*pm, o, Isa::scalar, "orthographic");
  check_view(*pm, o, Isa::automatic, "orthographic");
}

TEST(Isosurface, SpherePerspectiveOutside) {
  auto pm = prepare(distance_cube());
  RenderOptions o;
  o.camera.width = o.camera.height = 64;
  SceneCamera s;
  s.position = {2.5, -1.5, 1.2};
  s.focal_point = {0, 0, 0};
  s.view_up = glm::dvec3(0, 0, 1);
  s.view_angle = 35;
  o.camera.scene = s;
  check_view(*pm, o, Isa::scalar, "perspective outside");
  check_view(*pm, o, Isa::automatic, "perspective outside");
}

TEST(Isosurface, SpherePerspectiveInsideTheMesh) {
  auto pm = prepare(distance_cube());
  RenderOptions o;
  o.camera.width = o.camera.height = 64;
  SceneCamera s;
  s.position = {0.3, -0.75, 0.2};  // in the cube, outside the sphere
  s.focal_point = {0, 0, 0};
  s.view_up = glm::dvec3(0, 0, 1);
  s.view_angle = 70;
  o.camera.scene = s;
  for (Isa isa : {Isa::scalar, Isa::automatic}) {
    const Check c = check_view(*pm, o, isa, "perspective inside the mesh");
    EXPECT_GT(c.covered, 1000);
  }
}

// Isosurfaces composited with the volume stay in depth order: a
// translucent surface in front of an opaque one shows both, and the depth
// is the first's.
TEST(Isosurface, InFrontOfAnother) {
  auto pm = prepare(distance_cube());
  RenderOptions o;
  o.camera.view_dir = {0, 0, 1};
  o.camera.width = o.camera.height = 32;
  o.transfer = TransferFunction({{0, 1, 0, 0, 0}, {255, 0, 0, 1, 0}});
  o.iso_values = {0.8, 0.3};  // outer (blue-ish), inner (red-ish)
  o.iso_opacity = 0.5;
  std::vector<Isa> isas = {Isa::scalar};
  for (Isa isa : packet_isas())
    if (isa_supported(isa)) isas.push_back(isa);
  for (Isa isa : isas) {
    o.isa = isa;
    const RenderResult r = render(*pm, o);
    EXPECT_EQ(r.stats.isa, std::string(isa_name(isa)));
    const float* c = r.image.pixel(16, 16);  // through the centre: crosses 0.8, 0.3, 0.3, 0.8
    // Alpha 1 - 0.5^4; the first surface (0.8) is bluer than the second.
    EXPECT_NEAR(c[3], 1 - std::pow(0.5, 4), 1e-6) << isa_name(isa);
    const double s8 = 0.8 / std::sqrt(3.0), s3 = 0.3 / std::sqrt(3.0);  // normalised over [0, sqrt 3]
    const double blue = 0.5 * s8 + 0.25 * s3 + 0.125 * s3 + 0.0625 * s8;
    EXPECT_NEAR(c[2], blue, 1e-5) << isa_name(isa);
  }
}

TEST(Isosurface, BadOptionsAreRefused) {
  auto pm = prepare(distance_cube());
  RenderOptions o;
  o.camera.width = o.camera.height = 8;
  o.blend = BlendMode::isosurface;
  EXPECT_THROW(render(*pm, o), Error);  // no values
  o.iso_values.assign(17, 0.5);
  EXPECT_THROW(render(*pm, o), Error);
  o.iso_values = {std::nan("")};
  EXPECT_THROW(render(*pm, o), Error);
  o.iso_values = {0.5};
  o.iso_opacity = 1.5;
  EXPECT_THROW(render(*pm, o), Error);
  o.iso_opacity = 1;
  o.blend = BlendMode::maximum;
  EXPECT_THROW(render(*pm, o), Error);
}

}  // namespace
}  // namespace tetcast::test
