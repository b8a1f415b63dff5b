// Visibility (Prep.II + build_pixel_lists) against Embree: for every pixel
// the list of boundary triangles where its ray enters the mesh must be the
// front-facing hits Embree finds along the same ray, in the same order, at
// the same depths. On pixel-aligned axis views it is checked against an
// analytic count instead (Embree's float tests are not exact there).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

#include "reference/embree_scene.hpp"
#include "verify/verify.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast::test {
namespace {


struct ScreenLists {
  ViewFrame frame;
  ScreenPoints screen;
  PixelLists lists;
};

ScreenLists make_frame(const PreparedMesh& pm, const Camera& camera) {
  ScreenLists d;
  d.frame = make_view_frame(camera, pm.bounds);
  transform_points(pm.mesh, d.frame, pm.scalar_min, pm.scalar_max, d.screen);
  build_pixel_lists(pm, d.screen, d.frame.width, d.frame.height, d.lists);
  return d;
}

// z of the outward normal (v1 - v0) x (v2 - v0), in double.
double normal_z(const ScreenPoints& sp, const uint32_t* v) {
  return (sp.x[v[1]] - sp.x[v[0]]) * (sp.y[v[2]] - sp.y[v[0]]) -
         (sp.y[v[1]] - sp.y[v[0]]) * (sp.x[v[2]] - sp.x[v[0]]);
}

// The comparison of `tetcast verify` (src/verify/verify.cpp).
using Tally = verify::VisibilityTally;
Tally compare_view(const PreparedMesh& pm, const Camera& camera) { return verify::compare_visibility(pm, camera); }

// 20 random views of a mesh; every unambiguous pixel must match, and
// ambiguous pixels must be rare.
void check_random_views(const std::string& name, TetMesh mesh, uint64_t seed) {
  auto pm = prepare(std::move(mesh));
  Tally total;
  for (int v = 0; v < 20; ++v) {
    Camera camera = random_camera(seed + v, 64, 128, 64, 96);
    Tally t = compare_view(*pm, camera);
    for (const std::string& e : t.examples)
      ADD_FAILURE() << name << " view " << v << " dir (" << camera.view_dir.x << ", " << camera.view_dir.y
                    << ", " << camera.view_dir.z << "): " << e;
    total.pixels += t.pixels;
    total.active += t.active;
    total.ambiguous += t.ambiguous;
    total.entries += t.entries;
    total.mismatches += t.mismatches;
    total.max_depth_error = std::max(total.max_depth_error, t.max_depth_error);
  }
  std::cout << "[embree] " << name << ": " << total.pixels << " pixels, " << total.active << " active, "
            << total.entries << " entries compared, " << total.ambiguous << " ambiguous (skipped), "
            << total.mismatches << " mismatches, max depth error " << total.max_depth_error << "\n";
  EXPECT_EQ(total.mismatches, 0u) << name;
  EXPECT_GT(total.active, total.pixels / 20) << name << ": the views should mostly see the mesh";
  EXPECT_LE(total.ambiguous, total.pixels / 200) << name << ": too many ambiguous pixels";
}

TEST(EmbreeVisibility, ConvexCube) { check_random_views("cube", unit_cube_grid(6), 1000); }
TEST(EmbreeVisibility, NonConvexU) { check_random_views("U shape", u_shaped_grid(), 2000); }
TEST(EmbreeVisibility, Disconnected) { check_random_views("two cubes", two_cubes(), 3000); }
TEST(EmbreeVisibility, Cavity) { check_random_views("cavity", cavity_grid(), 4000); }
TEST(EmbreeVisibility, Jittered) { check_random_views("jittered", jittered_grid(), 5000); }
TEST(EmbreeVisibility, DroppedFlatTet) { check_random_views("flat tet", octahedron_with_flat_tet(), 6500); }
TEST(EmbreeVisibility, Demo) { check_random_views("demo", demo_mesh(), 6000); }

TEST(EmbreeVisibility, Spx) {
  TETCAST_REQUIRE_DATA("spx/spx.vtk");
  check_random_views("spx", *spx_mesh(), 7000);
}

TEST(EmbreeVisibility, BluntFin) {
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinxyz.bin");
  TETCAST_REQUIRE_DATA("bluntfin/bluntfinq.bin");
  check_random_views("blunt fin", *bluntfin_mesh(), 8000);
}

// Embree's geometric normal is Ng = (v1-v0) x (v2-v0): checked on one tet
// given directly in screen space, whose face z = 0 the ray enters.
TEST(EmbreeVisibility, NormalConvention) {
  TetMesh m;
  m.x = {10, 20, 10, 10};
  m.y = {10, 10, 20, 10};
  m.z = {0, 0, 0, 1};
  m.scalar = {0, 0, 0, 0};
  m.tets = {0, 1, 2, 3};
  auto pm = prepare(m);
  ScreenPoints sp{m.x, m.y, m.z, m.scalar};
  EmbreeScene scene(*pm, sp);
  std::vector<EmbreeHit> hits = scene.hits(12.5, 12.5);
  ASSERT_EQ(hits.size(), 2u);
  for (const EmbreeHit& h : hits) EXPECT_EQ(h.front, normal_z(sp, scene.vertices(h.prim)) < 0);
  EXPECT_TRUE(hits.front().front) << "the ray must enter the tet first";
  EXPECT_FALSE(hits.back().front);
  EXPECT_NEAR(hits.front().depth, 0, 1e-6);
}

// ---- Pixel-aligned views, checked analytically ----

struct Point2 {
  double x, y;
};

double cross2(Point2 o, Point2 a, Point2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

// Convex hull (Andrew's monotone chain), counter-clockwise in (X, Y).
std::vector<Point2> convex_hull(std::vector<Point2> p) {
  std::sort(p.begin(), p.end(), [](Point2 a, Point2 b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  std::vector<Point2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  h.resize(k - 1);
  return h;
}

// The silhouette of the mesh's bounding box (the mesh is that box),
// projected with the frame's own axes.
std::vector<Point2> box_silhouette(const Bounds& b, const ViewFrame& f) {
  std::vector<Point2> corners;
  for (int c = 0; c < 8; ++c) {
    glm::dvec3 p(c & 1 ? b.hi[0] : b.lo[0], c & 2 ? b.hi[1] : b.lo[1], c & 4 ? b.hi[2] : b.lo[2]);
    glm::dvec3 d = p - f.centre;
    corners.push_back({glm::dot(d, f.right) / f.pixel_size + 0.5 * f.width,
                       0.5 * f.height - glm::dot(d, f.up) / f.pixel_size});
  }
  return convex_hull(corners);
}

// Signed distance to the hull boundary: positive inside.
double inside_distance(const std::vector<Point2>& hull, Point2 p) {
  double d = INFINITY;
  for (size_t k = 0; k < hull.size(); ++k) {
    Point2 a = hull[k], b = hull[(k + 1) % hull.size()];
    double len = std::hypot(b.x - a.x, b.y - a.y);
    d = std::min(d, cross2(a, b, p) / len);
  }
  return d;
}

void check_aligned_view(const TetMesh& mesh, const Camera& camera, const std::string& name) {
  auto pm = prepare(mesh);
  ScreenLists d = make_frame(*pm, camera);
  std::vector<Point2> hull = box_silhouette(pm->bounds, d.frame);
  uint64_t inside = 0, active = 0, wrong = 0;
  double closest = INFINITY;
  for (int j = 0; j < d.frame.height; ++j)
    for (int i = 0; i < d.frame.width; ++i) {
      double dist = inside_distance(hull, {i + 0.5, j + 0.5});
      closest = std::min(closest, std::abs(dist));
      size_t n = d.lists.at(i, j).size();
      inside += dist > 0;
      active += n > 0;
      if (n != (dist > 0 ? 1u : 0u) && wrong++ < 5)
        ADD_FAILURE() << name << ": pixel (" << i << "," << j << ") has " << n << " entries, expected "
                      << (dist > 0 ? 1 : 0);
    }
  std::cout << "[aligned] " << name << ": " << inside << " pixel centres inside the silhouette, " << active
            << " active pixels, closest centre " << closest << " pixel from the silhouette\n";
  // The image is chosen so that no centre is on the silhouette, where the
  // tie rule would decide.
  ASSERT_GT(closest, 1e-6) << name;
  EXPECT_EQ(wrong, 0u) << name;
  EXPECT_EQ(active, inside) << name;
  EXPECT_GT(inside, 500u) << name;
}

TEST(AlignedVisibility, AlongX) {
  check_aligned_view(axis_aligned_grid(), axis_camera({1, 0, 0}), "+x");
}

TEST(AlignedVisibility, AlongMinusY) {
  check_aligned_view(axis_aligned_grid(), axis_camera({0, -1, 0}), "-y");
}

TEST(AlignedVisibility, FaceDiagonal) {
  TetMesh m = diagonal_grid();
  check_aligned_view(m, diagonal_camera({1, 1, 0}, mesh_bounds(m)), "(1,1,0)");
}

TEST(AlignedVisibility, BodyDiagonal) {
  TetMesh m = diagonal_grid();
  check_aligned_view(m, diagonal_camera({1, 1, 1}, mesh_bounds(m)), "(1,1,1)");
}

// Along +x every front entry lies on the box face x = 0, at depth -2.
TEST(AlignedVisibility, AlongXDepths) {
  auto pm = prepare(axis_aligned_grid());
  ScreenLists d = make_frame(*pm, axis_camera({1, 0, 0}));
  for (int j = 0; j < d.frame.height; ++j)
    for (int i = 0; i < d.frame.width; ++i)
      for (const PixelEntry& e : d.lists.at(i, j)) ASSERT_EQ(e.depth, -2.0) << i << "," << j;
}

}  // namespace
}  // namespace tetcast::test
