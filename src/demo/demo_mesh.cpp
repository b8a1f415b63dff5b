// The built-in demo mesh: two linked but disjoint hollow tubes, built as
// curvilinear grids and split into tets. Both parts are non-convex and the
// gaps between them exercise rays that leave the mesh and enter it again.
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "tetrahedralize/structured_grid.hpp"
#include "tetcast/io.hpp"

namespace tetcast {

namespace {

// A tube with an annular cross-section around a circular arc. The arc lies
// in the plane of the orthonormal u and v around `center`.
struct TubeSpec {
  glm::dvec3 center, u, v;
  double major_radius;
  double inner_radius, outer_radius;  // of the annulus
  double phi0, phi1;                  // arc angles (phi1 > phi0); ignored if closed
  int around;                         // points around the tube (even: it is periodic)
  int across;                         // points from the inner to the outer wall
  int along;                          // points along the arc
  bool closed;                        // full circle: the last layer joins the first
};

// Grid point (i around, j across, k along). With i, j, k as the grid's
// axes the map is right-handed, so split_structured_grid's tets are positive.
glm::dvec3 tube_point(const TubeSpec& t, int i, int j, int k) {
  const double two_pi = 2 * std::numbers::pi;
  const double phi = t.closed ? two_pi * k / t.along : t.phi0 + (t.phi1 - t.phi0) * k / (t.along - 1);
  const double theta = two_pi * i / t.around;
  const double r = t.inner_radius + (t.outer_radius - t.inner_radius) * j / (t.across - 1);
  const glm::dvec3 radial = std::cos(phi) * t.u + std::sin(phi) * t.v;
  const glm::dvec3 normal = glm::cross(t.u, t.v);
  return t.center + t.major_radius * radial + r * (std::cos(theta) * radial + std::sin(theta) * normal);
}

void add_tube(const TubeSpec& t, TetMesh& mesh) {
  const uint32_t base = static_cast<uint32_t>(mesh.point_count());
  for (int k = 0; k < t.along; ++k)
    for (int j = 0; j < t.across; ++j)
      for (int i = 0; i < t.around; ++i) {
        const glm::dvec3 p = tube_point(t, i, j, k);
        mesh.x.push_back(p.x);
        mesh.y.push_back(p.y);
        mesh.z.push_back(p.z);
      }
  // split_structured_grid is periodic in i only; a closed arc is built with
  // one extra k layer whose indices are then folded onto the first layer
  // (an even count of k cells keeps the checkerboard consistent there).
  const uint32_t layer_points = uint32_t(t.around) * uint32_t(t.across) * uint32_t(t.along);
  const std::vector<uint32_t> tets =
      split_structured_grid(t.around, t.across, t.closed ? t.along + 1 : t.along, true);
  for (uint32_t index : tets) mesh.tets.push_back(base + (index >= layer_points ? index - layer_points : index));
}

// A smooth field with some structure: two Gaussian blobs on a gentle wave.
double demo_scalar(const glm::dvec3& p) {
  const glm::dvec3 blob_a{0.0, 3.0, 0.5}, blob_b{-3.0, 0.0, 3.0};
  const double a = glm::dot(p - blob_a, p - blob_a);
  const double b = glm::dot(p - blob_b, p - blob_b);
  return 1.2 * std::exp(-a / 1.5) + 0.9 * std::exp(-b / 2.0) +
         0.4 * std::sin(1.1 * p.x + 0.6 * p.z) * std::cos(0.8 * p.y) + 0.5;
}

}  // namespace

TetMesh make_demo_mesh() {
  const double deg = std::numbers::pi / 180;
  // (1) three quarters of a torus in the xy plane, open towards +x.
  const TubeSpec ring{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 3.0, 0.45, 1.0, 45 * deg, 315 * deg, 48, 5, 121, false};
  // (2) a closed torus in the xz plane, centred on the first one's centre
  // line: its centre line keeps a distance of exactly 3 from the first
  // one's, more than the two tube radii (1.0 + 0.8), so they never touch.
  const TubeSpec link{{-3, 0, 0}, {1, 0, 0}, {0, 0, 1}, 3.0, 0.35, 0.8, 0, 0, 40, 4, 160, true};
  TetMesh mesh;
  mesh.source = "demo";
  mesh.scalar_name = "demo";
  add_tube(ring, mesh);
  add_tube(link, mesh);
  mesh.scalar.resize(mesh.point_count());
  for (size_t i = 0; i < mesh.point_count(); ++i) mesh.scalar[i] = demo_scalar({mesh.x[i], mesh.y[i], mesh.z[i]});
  validate_mesh(mesh);
  return mesh;
}

}  // namespace tetcast
