// Hostile geometry: each case renders as the brute-force reference does on
// the same tets, or is refused with a message that says why; never a hang,
// a crash or a silent hole.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "connectivity/connectivity.hpp"
#include "reference/brute_force.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"

namespace tetcast {
namespace {

struct Outcome {
  double worst = 0;  // largest channel difference from the reference, over all views and paths
  uint64_t lost = 0, active = 0, overlapping = 0;
};

// The scalar path and every instruction set this machine has.
std::vector<Isa> every_isa() {
  std::vector<Isa> out;
  for (Isa isa : {Isa::scalar, Isa::sse4, Isa::avx2, Isa::avx512})
    if (isa_supported(isa)) out.push_back(isa);
  return out;
}

// Several views, both paths (or the given ones), against the reference.
Outcome render_against_reference(const PreparedMesh& pm, double unit_distance, double tolerance = 1e-4,
                                 const std::vector<Isa>& isas = {Isa::scalar, Isa::automatic}) {
  Outcome out;
  for (glm::dvec3 dir : {glm::dvec3(-1, -0.7, -0.4), glm::dvec3(0.2, 1, -0.5), glm::dvec3(0, 0, 1)})
    for (Isa isa : isas) {
      RenderOptions o;
      o.camera.view_dir = dir;
      o.camera.width = 64;
      o.camera.height = 56;
      o.isa = isa;
      o.unit_distance = unit_distance;
      const RenderResult r = render(pm, o);
      const test::ReferenceImage ref = test::reference_render(pm, o);
      double worst = 0;
      for (size_t k = 0; k < r.image.rgba.size(); ++k)
        worst = std::max(worst, double(std::abs(r.image.rgba[k] - ref.image.rgba[k])));
      EXPECT_LT(worst, isa == Isa::scalar ? tolerance : std::max(tolerance, 1e-3)) << isa_name(isa);
      out.worst = std::max(out.worst, worst);
      out.lost += r.stats.lost_pixels;
      out.active += r.stats.active_pixels;
      out.overlapping += r.stats.overlapping_pixels;
    }
  EXPECT_EQ(out.lost, 0u);
  EXPECT_GT(out.active, 0u);
  return out;
}

TetMesh transformed(TetMesh m, double scale, double offset) {
  for (auto* c : {&m.x, &m.y, &m.z})
    for (double& v : *c) v = v * scale + offset;
  return m;
}

// The same grid far from the origin, and scaled to 1e-20 and 1e+20: the
// camera and the unit distance follow, so the image is the same.
TEST(Hostile, FarAndTinyAndHugeCoordinates) {
  const TetMesh base = test::jittered_grid();
  auto pm0 = prepare(TetMesh(base));
  RenderOptions o;
  o.camera.width = 64;
  o.camera.height = 56;
  o.unit_distance = 0.3;
  const RenderResult expected = render(*pm0, o);
  for (auto [scale, offset] : {std::pair{1.0, 1e6}, std::pair{1e-20, 0.0}, std::pair{1e20, 0.0}, std::pair{1e-20, 3e-19}}) {
    auto pm = prepare(transformed(base, scale, offset));
    SCOPED_TRACE("scale " + std::to_string(scale) + " offset " + std::to_string(offset));
    render_against_reference(*pm, 0.3 * scale, 2e-4);
    RenderOptions t = o;
    t.unit_distance = 0.3 * scale;
    const RenderResult r = render(*pm, t);
    double worst = 0;
    for (size_t k = 0; k < r.image.rgba.size(); ++k)
      worst = std::max(worst, double(std::abs(r.image.rgba[k] - expected.image.rgba[k])));
    // Offsets of 1e6 keep about 10 of double's 16 digits for the cell size.
    EXPECT_LT(worst, 1e-3);
  }
}

// A needle (one long thin tet) and slivers (four nearly coplanar points)
// just above and just below the degeneracy threshold.
TEST(Hostile, SliversAndNeedles) {
  for (double flat : {1e-3, 1e-6, 1e-9, 1e-11, 1e-13}) {
    TetMesh m = test::rectilinear_mesh(test::linspace(0, 1, 4), test::linspace(0, 1, 4), test::linspace(0, 1, 4));
    // A sliver on top: a square's four corners lifted by `flat` at one.
    const uint32_t b = uint32_t(m.point_count());
    for (auto [x, y, z] : {std::array{0.2, 0.2, 1.0}, {0.8, 0.2, 1.0}, {0.8, 0.8, 1.0 + flat}, {0.2, 0.8, 1.0}})
      m.x.push_back(x), m.y.push_back(y), m.z.push_back(z);
    // A needle beside the box: 3 units long, 1e-4 wide.
    for (auto [x, y, z] : {std::array{1.5, 0.5, 0.0}, {1.5001, 0.5, 0.0}, {1.5, 0.5001, 0.0}, {1.5, 0.5, 3.0}})
      m.x.push_back(x), m.y.push_back(y), m.z.push_back(z);
    m.tets.insert(m.tets.end(), {b, b + 1, b + 2, b + 3, b + 4, b + 5, b + 6, b + 7});
    test::set_smooth_scalar(m);
    auto pm = prepare(std::move(m));
    SCOPED_TRACE("flatness " + std::to_string(flat));
    render_against_reference(*pm, 0.5);
  }
}

// A sliver that is not along the axes: three points in the plane
// x + y + z = 2.4 and a fourth lifted off it by `flat` of their spacing.
// Such a tet is flat against its extents along x, y and z, and dropped
// when it is flatter than 1e-12 of them; one along the axes is not (it is
// a tet stretched along an axis, kept like any other, above).
TEST(Hostile, TrueSliversAreDropped) {
  for (double flat : {1e-3, 1e-6, 1e-9, 1e-11, 1e-13, 1e-15}) {
    TetMesh m = test::rectilinear_mesh(test::linspace(0, 1, 4), test::linspace(0, 1, 4), test::linspace(0, 1, 4));
    const uint32_t b = uint32_t(m.point_count());
    const glm::dvec3 n = glm::normalize(glm::dvec3(1, 1, 1)), c(1.6, 0.4, 0.4);
    const glm::dvec3 u = glm::normalize(glm::dvec3(1, -1, 0)), w = glm::cross(n, u);
    for (glm::dvec3 p : {c - 0.3 * u - 0.3 * w, c + 0.3 * u - 0.3 * w, c + 0.3 * u + 0.3 * w + flat * 0.6 * n,
                         c - 0.3 * u + 0.3 * w})
      m.x.push_back(p.x), m.y.push_back(p.y), m.z.push_back(p.z);
    m.tets.insert(m.tets.end(), {b, b + 1, b + 2, b + 3});
    test::set_smooth_scalar(m);
    auto pm = prepare(std::move(m));
    SCOPED_TRACE("flatness " + std::to_string(flat));
    EXPECT_EQ(mesh_info(*pm).dropped_degenerate, flat < 1e-12 ? 1u : 0u);
    render_against_reference(*pm, 0.5);
  }
}

// Valid meshes stretched along one axis keep every tet: a grid scaled by
// 1e6 in x (its tets are 1e6 times longer than wide, and six times their
// volume is about 1e-12 of the cube of their longest edge, which the
// degeneracy test once compared with), and a lone needle 1e6 long and 1
// wide. Both render as the reference on the same tets, seen nearly along
// the long axis, where they cover an area of the image.
TEST(Hostile, StretchedMeshesKeepTheirTets) {
  TetMesh grid = test::rectilinear_mesh(test::linspace(0, 1e6, 5), test::linspace(0, 1, 5), test::linspace(0, 1, 5));
  for (size_t p = 0; p < grid.point_count(); ++p) grid.scalar[p] = test::smooth_scalar(grid.x[p] * 1e-6, grid.y[p], grid.z[p]);
  TetMesh needle = TetMesh::from_arrays(std::vector<double>{0, 0, 0, 0, 1, 0, 0, 0, 1, 1e6, 0.3, 0.2},
                                        std::vector<uint32_t>{0, 1, 2, 3}, std::vector<double>{0, 1, 2, 3}, "needle");
  for (TetMesh* m : {&grid, &needle}) {
    SCOPED_TRACE(m->source);
    const size_t tets = m->tet_count();
    auto pm = prepare(std::move(*m));
    const MeshInfo info = mesh_info(*pm);
    EXPECT_EQ(info.dropped_degenerate, 0u);
    EXPECT_EQ(info.render_tets, tets);
    double worst = 0;
    uint64_t active = 0;
    for (glm::dvec3 dir : {glm::dvec3(0, 0.3e-6, 1), glm::dvec3(0.2e-6, -0.5e-6, -1)})
      for (Isa isa : every_isa()) {
        RenderOptions o;
        o.camera.view_dir = {dir.z, dir.x, dir.y};  // nearly along x
        o.camera.zoom = 3e5;  // the fitted view frames the whole length
        o.camera.width = 48;
        o.camera.height = 40;
        o.isa = isa;
        o.unit_distance = 2e5;
        const RenderResult r = render(*pm, o);
        const test::ReferenceImage ref = test::reference_render(*pm, o);
        double here = 0;
        for (size_t k = 0; k < r.image.rgba.size(); ++k)
          here = std::max(here, double(std::abs(r.image.rgba[k] - ref.image.rgba[k])));
        EXPECT_LT(here, isa == Isa::scalar ? 1e-4 : 1e-3) << isa_name(isa);
        EXPECT_EQ(r.stats.lost_pixels, 0u) << isa_name(isa);
        EXPECT_GT(r.stats.active_pixels, 50u) << isa_name(isa);
        worst = std::max(worst, here);
        active += r.stats.active_pixels;
      }
    std::cout << "[hostile] stretched " << pm->mesh.source << ": " << active << " rays, largest difference " << worst << "\n";
  }
}

// Two blocks that touch along a face whose points are duplicated (the
// same coordinates, other ids): rays leave one block and enter the other
// at the same depth; nothing is lost or counted twice.
TEST(Hostile, DuplicatePointsAlongAFace) {
  TetMesh a = test::rectilinear_mesh(test::linspace(0, 1, 4), test::linspace(0, 1, 4), test::linspace(0, 1, 4));
  TetMesh m = a;
  const uint32_t n = uint32_t(a.point_count());
  for (size_t p = 0; p < n; ++p) {
    m.x.push_back(a.x[p] + 1);
    m.y.push_back(a.y[p]);
    m.z.push_back(a.z[p]);
  }
  for (uint32_t v : a.tets) m.tets.push_back(v + n);
  test::set_smooth_scalar(m);
  auto pm = prepare(std::move(m));
  EXPECT_EQ(mesh_info(*pm).components, 2u);
  EXPECT_EQ(render_against_reference(*pm, 0.5).overlapping, 0u);  // touching is not overlapping
}

// Parts of one mesh that overlap in space (blocks never merged, a part
// folded over another): each stretch of a ray is integrated once, as the
// reference does, and the rays are counted. One cube through another, and
// a small cube wholly inside a larger one. The field is linear, so both
// parts interpolate it alike where they overlap (the reference takes each
// stretch from the tet it met first, the walk from the part).
// A unit cube of tets and a copy of it scaled and shifted, sharing no
// points; the field is linear, so both parts give the same values where
// they overlap.
std::shared_ptr<const PreparedMesh> two_overlapping_cubes(double scale, glm::dvec3 shift) {
  const TetMesh a = test::rectilinear_mesh(test::linspace(0, 1, 4), test::linspace(0, 1, 4), test::linspace(0, 1, 4));
  TetMesh m = a;
  const uint32_t n = uint32_t(a.point_count());
  for (size_t p = 0; p < n; ++p) {
    m.x.push_back(a.x[p] * scale + shift.x);
    m.y.push_back(a.y[p] * scale + shift.y);
    m.z.push_back(a.z[p] * scale + shift.z);
  }
  for (uint32_t v : a.tets) m.tets.push_back(v + n);
  m.scalar.resize(m.point_count());
  for (size_t p = 0; p < m.point_count(); ++p) m.scalar[p] = m.x[p] + 2 * m.y[p] - 0.5 * m.z[p];
  return prepare(std::move(m));
}

TEST(Hostile, OverlappingParts) {
  for (auto [scale, shift] : {std::pair{1.0, glm::dvec3(0.4, 0.3, 0.35)}, std::pair{0.3, glm::dvec3(0.33, 0.35, 0.31)}}) {
    auto pm = two_overlapping_cubes(scale, shift);
    EXPECT_EQ(mesh_info(*pm).components, 2u);
    const Outcome o = render_against_reference(*pm, 0.5);
    EXPECT_GT(o.overlapping, 0u);
    std::cout << "[hostile] overlapping parts, scale " << scale << ": " << o.overlapping << " of " << o.active
              << " rays overlapped, largest difference " << o.worst << "\n";
  }
}

// The same from a camera inside the first cube (the near zone's walk
// starts the rays), looking through the second: from inside the first
// only, from just outside the second (its entry lies among the near tets
// of the first, before the packet kernels could take over), and from
// inside both.
TEST(Hostile, OverlappingPartsSeenFromInside) {
  auto pm = two_overlapping_cubes(1.0, glm::dvec3(0.4, 0.3, 0.35));
  for (glm::dvec3 position : {glm::dvec3(0.2, 0.15, 0.1), glm::dvec3(0.35, 0.25, 0.3), glm::dvec3(0.6, 0.5, 0.5)})
    for (Isa isa : {Isa::scalar, Isa::automatic}) {
      RenderOptions o;
      SceneCamera c;
      c.position = position;
      c.focal_point = glm::dvec3(1.2, 1.1, 1.0);
      c.view_up = glm::dvec3(0, 0, 1);
      c.view_angle = 50;
      c.clipping_range = std::make_pair(0.01, 10.0);
      o.camera.scene = c;
      o.camera.width = 48;
      o.camera.height = 40;
      o.isa = isa;
      o.unit_distance = 0.5;
      const RenderResult r = render(*pm, o);
      const test::ReferenceImage ref = test::reference_render(*pm, o);
      double worst = 0, opacity = 0;
      for (size_t k = 0; k < r.image.rgba.size(); ++k)
        worst = std::max(worst, double(std::abs(r.image.rgba[k] - ref.image.rgba[k])));
      for (size_t k = 3; k < r.image.rgba.size(); k += 4) opacity += r.image.rgba[k] / double(r.image.rgba.size() / 4);
      EXPECT_GT(opacity, 0.2) << "mean opacity";  // not an empty image
      EXPECT_GT(r.stats.near_zone_pixels, 0u);
      EXPECT_EQ(r.stats.lost_pixels, 0u);
      EXPECT_LT(worst, isa == Isa::scalar ? 1e-4 : 1e-3) << isa_name(isa) << " from " << position.x;
      std::cout << "[hostile] overlapping parts from inside (" << position.x << ", " << position.y << ", "
                << position.z << "), " << isa_name(isa) << ": " << r.stats.near_zone_pixels << " near-zone rays, "
                << r.stats.overlapping_pixels << " overlapping, mean opacity " << opacity << ", largest difference "
                << worst << "\n";
    }
}

// A grid dented as a crash simulation leaves a crushed part: a patch of
// interior points pushed down through the layer below, so the tets between
// the two layers turn over and fold onto their neighbours. Each face between
// two tets on one side of it is a boundary face of both: rays leave there
// and the pixel lists take them on, so nothing is lost and each stretch is
// integrated once, as the reference (which knows no links) does on the
// same tets. The field is linear, so the tets that overlap interpolate it
// alike (the walk takes an overlapped stretch from the part it entered
// first, the reference from the tet it met first).
TetMesh crushed_grid() {
  const std::vector<double> t = test::linspace(0, 1, 6);
  TetMesh m = test::rectilinear_mesh(t, t, t, {}, "crushed grid");
  int moved = 0;
  for (size_t p = 0; p < m.point_count(); ++p)
    if (m.x[p] > 0.3 && m.x[p] < 0.7 && m.y[p] > 0.3 && m.y[p] < 0.7 && std::abs(m.z[p] - 0.6) < 1e-9)
      m.z[p] -= 0.25 + 0.01 * moved++;  // 1.25 to 1.28 cells: below the next layer
  EXPECT_EQ(moved, 4);
  m.scalar.resize(m.point_count());
  for (size_t p = 0; p < m.point_count(); ++p) m.scalar[p] = 1 + m.x[p] - 0.5 * m.y[p] + 2 * m.z[p];
  return m;
}

TEST(Hostile, FoldedCellsRenderAsTheReference) {
  auto pm = prepare(crushed_grid());
  const MeshInfo info = mesh_info(*pm);
  EXPECT_GT(info.folded_faces, 0u);
  EXPECT_EQ(info.render_tets, info.tets);  // every tet is rendered
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("crushed grid: " + std::to_string(info.folded_faces) + " faces lie between two tets"),
            std::string::npos) << info.warnings[0];
  const Outcome o = render_against_reference(*pm, 0.5, 1e-4, every_isa());
  EXPECT_GT(o.overlapping, 0u);
  std::cout << "[hostile] crushed grid: " << info.folded_faces << " folded faces, " << o.overlapping << " of "
            << o.active << " rays overlapped, largest difference " << o.worst << "\n";
}

// NaN scalars are no value: the tets touching a NaN point (or of a cell
// whose value is NaN) are left out, so rays pass through the hole. The
// image is the reference's on the same mesh with those tets removed by the
// test itself, and the warning counts the points (cells) and the tets.
TEST(Hostile, NaNScalarsAreTransparent) {
  TetMesh m = test::rectilinear_mesh(test::linspace(0, 1, 5), test::linspace(0, 1, 5), test::linspace(0, 1, 5), {}, "nan.vtk");
  m.scalar_name = "pressure";
  const size_t nan_points[] = {31, 62, 63, 100};  // interior and boundary points
  for (size_t p : nan_points) m.scalar[p] = std::nan("");
  TetMesh holed = m;
  holed.tets.clear();
  size_t left_out = 0;
  for (size_t t = 0; t < m.tet_count(); ++t) {
    bool touches = false;
    for (int k = 0; k < 4; ++k) touches |= std::isnan(m.scalar[m.tets[4 * t + k]]);
    if (touches) ++left_out;
    else holed.tets.insert(holed.tets.end(), &m.tets[4 * t], &m.tets[4 * t + 4]);
  }
  for (size_t p : nan_points) holed.scalar[p] = 0;  // on no tet of `holed`
  auto pm = prepare(m);
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.dropped_no_value, left_out);
  EXPECT_EQ(info.render_tets, m.tet_count() - left_out);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_EQ(info.warnings[0], "nan.vtk: the scalar \"pressure\" is NaN at 4 points (the first: point 31): the " +
                                  std::to_string(left_out) + " tets there are not rendered (transparent)");
  // The range is that of the values there are.
  auto reference_mesh = prepare(holed);
  EXPECT_EQ(info.scalar_min, mesh_info(*reference_mesh).scalar_min);
  EXPECT_EQ(info.scalar_max, mesh_info(*reference_mesh).scalar_max);
  double worst = 0;
  for (glm::dvec3 dir : {glm::dvec3(-1, -0.7, -0.4), glm::dvec3(0, 0, 1)})
    for (Isa isa : every_isa()) {
      RenderOptions o;
      o.camera.view_dir = dir;
      o.camera.width = 64;
      o.camera.height = 56;
      o.isa = isa;
      o.unit_distance = 0.3;
      o.scalar_range = std::pair{info.scalar_min, info.scalar_max};
      const RenderResult r = render(*pm, o);
      const test::ReferenceImage ref = test::reference_render(*reference_mesh, o);
      double here = 0;
      for (size_t k = 0; k < r.image.rgba.size(); ++k)
        here = std::max(here, double(std::abs(r.image.rgba[k] - ref.image.rgba[k])));
      EXPECT_LT(here, isa == Isa::scalar ? 1e-4 : 1e-3) << isa_name(isa);
      EXPECT_EQ(r.stats.lost_pixels, 0u) << isa_name(isa);
      worst = std::max(worst, here);
    }
  std::cout << "[hostile] NaN at 4 points: " << left_out << " tets left out, largest difference " << worst << "\n";
}

// Cell data with NaN in some cells: those cells' tets are left out.
TEST(Hostile, NaNCellValuesAreTransparent) {
  CellMesh cells;
  cells.source = "cells.vtu";
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 4; ++i) cells.add_point(i, j, k);
  DataArray density{"density", 1, {}};
  for (uint32_t i = 0; i < 3; ++i) {
    const uint32_t hex[8] = {i, i + 1, i + 5, i + 4, i + 8, i + 9, i + 13, i + 12};
    cells.add_cell(kHexahedron, hex);
    density.values.push_back(i == 1 ? std::nan("") : 1.0 + i);
  }
  cells.cell_data.push_back(density);
  auto pm = prepare(TetMesh::from_cells(cells));
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.dropped_no_value, 6u);  // the middle hexahedron's tets
  EXPECT_EQ(info.render_tets, 12u);
  EXPECT_EQ(info.components, 2u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("cells.vtu: the scalar \"density\" is NaN in 1 cell (the first: cell 1)"),
            std::string::npos) << info.warnings[0];
  EXPECT_EQ(info.scalar_min, 1.0);
  EXPECT_EQ(info.scalar_max, 3.0);
  render_against_reference(*pm, 0.5, 1e-4, every_isa());
}

// A mesh made in memory names the array, not a file it does not have.
TEST(Hostile, NaNEverywhereIsRefusedNamingTheArray) {
  TetMesh m = TetMesh::from_arrays(std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, std::vector<uint32_t>{0, 1, 2, 3},
                                   std::vector<double>{0, std::nan(""), 1, 2});
  m.scalar_name = "s";
  try {
    prepare(m);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "the scalar \"s\" is NaN at 1 point (the first: point 1), and every tet has a NaN value: nothing to render");
  }
}

// Hanging nodes: one coarse hexahedron beside four fine ones, whose
// shared face is not conforming (a T-face); the walk leaves at the
// internal boundary and the pixel lists take it on.
TEST(Hostile, HangingNodes) {
  CellMesh m;
  m.source = "hanging nodes";
  auto add_hex = [&](double x0, double y0, double z0, double h) {
    const uint32_t b = uint32_t(m.point_count());
    for (auto [dx, dy, dz] : {std::array{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}})
      m.add_point(x0 + h * dx, y0 + h * dy, z0 + h * dz);
    const uint32_t ids[8] = {b, b + 1, b + 2, b + 3, b + 4, b + 5, b + 6, b + 7};
    m.add_cell(kHexahedron, ids);
  };
  add_hex(0, 0, 0, 1);
  for (double y : {0.0, 0.5})
    for (double z : {0.0, 0.5}) add_hex(1, y, z, 0.5), add_hex(1.5, y, z, 0.5);
  weld_points(m);
  DataArray f{"f", 1, {}};
  for (size_t p = 0; p < m.point_count(); ++p) f.values.push_back(test::smooth_scalar(m.x[p], m.y[p], m.z[p]));
  m.point_data.push_back(f);
  auto pm = prepare(TetMesh::from_cells(m));
  render_against_reference(*pm, 0.5);
}

// A tet whose four points project into one pixel, beside a normal grid.
TEST(Hostile, TetInsideOnePixel) {
  TetMesh m = test::unit_cube_grid(4);
  const uint32_t b = uint32_t(m.point_count());
  for (auto [x, y, z] : {std::array{1.5, 0.5, 0.5}, {1.5004, 0.5, 0.5}, {1.5, 0.5004, 0.5}, {1.5, 0.5, 0.5004}})
    m.x.push_back(x), m.y.push_back(y), m.z.push_back(z);
  m.tets.insert(m.tets.end(), {b, b + 1, b + 2, b + 3});
  test::set_smooth_scalar(m);
  auto pm = prepare(std::move(m));
  render_against_reference(*pm, 0.5);
}

// One tet repeated 600 times: every face is shared by 600 tets (so each
// copy is a part of its own and every ray enters all of them), and a tile's
// candidates have room for far more than 65536 hits, which visibility tests
// in batches, counting the hits first and placing them after. The image is
// the one tet's, as the reference integrates each stretch once.
TEST(Hostile, ManyCopiesOfOneTet) {
  TetMesh m;
  for (auto [x, y, z] : {std::array{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}})
    m.x.push_back(x), m.y.push_back(y), m.z.push_back(z);
  for (int c = 0; c < 600; ++c) m.tets.insert(m.tets.end(), {0u, 1u, 2u, 3u});
  test::set_smooth_scalar(m);
  auto pm = prepare(std::move(m));
  const Outcome out = render_against_reference(*pm, 0.5);
  EXPECT_GT(out.overlapping, 0u);
}

// A neighbour table that sends the walk round in a circle (as a corrupt
// prepared mesh would) cannot make it run forever: the step bound ends
// the ray, which is counted as lost and filled, and render returns. (The
// packet walk hands such rays to the scalar path at its own step bound.)
TEST(Hostile, WalkStepBoundEndsACycle) {
  auto pm = std::const_pointer_cast<PreparedMesh>(prepare(test::unit_cube_grid(3)));
  // Every face of tet 0 leads back into tet 0 through its face 0, whose
  // point off it is tet 0's point 0 (so some rays of the packet walk circle
  // until its step bound).
  for (int f = 0; f < 4; ++f) {
    pm->connectivity.neighbor(face_handle(0, f)) = face_handle(0, 0);
    pm->connectivity.opposite(face_handle(0, f)) = pm->mesh.tets[0];
  }
  for (Isa isa : {Isa::scalar, Isa::automatic}) {
    RenderOptions o;
    o.camera.width = o.camera.height = 48;
    o.isa = isa;
    o.max_alpha = 1.0;  // no early termination to end the loop instead
    o.unit_distance = 1e9;
    const RenderResult r = render(*pm, o);
    EXPECT_GT(r.stats.active_pixels, 0u);
    EXPECT_GT(r.stats.lost_pixels, 0u);
    std::cout << "[hostile] cycle, " << isa_name(isa) << ": lost " << r.stats.lost_pixels << ", redone "
              << r.stats.redone_pixels << "\n";
  }
}


// ---- Float range -----------------------------------------------------------
//
// The packet kernels work in float (range 1e-38 to 3e38, 24 bits) while the
// mesh, the camera and the transfer function are double. Whatever the scale
// of the coordinates, the scalars or the attenuations, every instruction set
// must give the image of the double-precision scalar path and of the brute
// force reference, with no NaN pixel.

// The instruction sets this CPU has, the scalar path first.
std::vector<Isa> available_isas() {
  std::vector<Isa> out{Isa::scalar};
  for (Isa isa : packet_isas())
    if (isa_supported(isa)) out.push_back(isa);
  return out;
}

double largest_difference(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = a.size() == b.size() ? 0 : 1e30;
  for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    const double d = std::abs(double(a[k]) - double(b[k]));
    if (!(d <= worst)) worst = std::isnan(d) ? 1e30 : d;  // (NaN counts as the largest)
  }
  return worst;
}

// A view of `pm` rendered on every instruction set, against the scalar path
// and the brute-force reference (images and output depths): returns the
// largest channel difference from either; the mean opacity of the scalar
// image goes to `opacity`.
double every_isa_against_references(const PreparedMesh& pm, RenderOptions o, const std::string& label,
                                    double* opacity = nullptr) {
  o.isa = Isa::scalar;
  const RenderResult scalar = render(pm, o);
  const test::ReferenceImage ref = test::reference_render(pm, o);
  double worst = 0, mean_alpha = 0;
  for (size_t k = 3; k < scalar.image.rgba.size(); k += 4) mean_alpha += scalar.image.rgba[k];
  mean_alpha /= double(scalar.image.rgba.size() / 4);
  if (opacity) *opacity = mean_alpha;
  for (Isa isa : available_isas()) {
    o.isa = isa;
    const RenderResult r = isa == Isa::scalar ? scalar : render(pm, o);
    size_t nan = 0;
    for (float v : r.image.rgba) nan += !std::isfinite(v);
    EXPECT_EQ(nan, 0u) << label << ", " << isa_name(isa) << ": non-finite channels";
    EXPECT_EQ(r.stats.lost_pixels, 0u) << label << ", " << isa_name(isa);
    const double vs_scalar = largest_difference(r.image.rgba, scalar.image.rgba);
    const double vs_ref = largest_difference(r.image.rgba, ref.image.rgba);
    EXPECT_LE(vs_scalar, 1e-3) << label << ", " << isa_name(isa) << " against the scalar path";
    EXPECT_LE(vs_ref, 1e-3) << label << ", " << isa_name(isa) << " against brute force";
    worst = std::max({worst, vs_scalar, vs_ref});
    if (o.depth_opacity) {
      // Window depths: a pixel whose opacity reaches the threshold within
      // rounding on one path and not the other may differ more; few do.
      size_t differ = 0;
      for (size_t p = 0; p < r.depth.size(); ++p) differ += std::abs(r.depth[p] - ref.depth[p]) > 1e-3;
      EXPECT_LE(differ, r.depth.size() / 200) << label << ", " << isa_name(isa) << ": output depths";
    }
  }
  return worst;
}

// The views of the float range tests, for a mesh in the unit cube scaled
// by `scale`: the fitted orthographic view, a perspective camera outside
// the mesh, the same with a depth limit, and one inside it (the near
// zone), the last three with output depth.
struct ScaledView {
  std::string name;
  RenderOptions options;
  std::vector<float> depth_limit;
};

std::vector<ScaledView> scaled_views(double scale) {
  std::vector<ScaledView> views;
  RenderOptions o;
  o.camera.width = 56;
  o.camera.height = 48;
  o.camera.view_dir = {-1, -0.7, -0.4};
  o.unit_distance = 0.3 * scale;
  o.transfer = test::modest_transfer();
  views.push_back({"fitted", o, {}});
  SceneCamera c;
  c.position = glm::dvec3(2.3, -1.4, 1.6) * scale;
  c.focal_point = glm::dvec3(0.5, 0.45, 0.5) * scale;
  c.view_up = {0, 0, 1};
  c.view_angle = 35;
  o.camera.scene = c;
  o.depth_opacity = 0.3;
  views.push_back({"perspective", o, {}});
  // A plane of opaque geometry through the middle of the mesh, as a
  // z-buffer holds it.
  ScaledView limited{"perspective, depth limit", o, {}};
  limited.depth_limit.assign(size_t(o.camera.width) * o.camera.height, 0.0f);
  for (int j = 0; j < o.camera.height; ++j)
    for (int i = 0; i < o.camera.width; ++i)
      limited.depth_limit[size_t(j) * o.camera.width + i] = i < o.camera.width / 2 ? 0.9992f : 1.0f;
  views.push_back(limited);
  c.position = glm::dvec3(0.45, 0.4, 0.35) * scale;
  c.focal_point = glm::dvec3(1.2, 1.1, 1.0) * scale;
  c.clipping_range = std::make_pair(0.01 * scale, 10 * scale);
  o.camera.scene = c;
  views.push_back({"inside", o, {}});
  return views;
}

// The same grid scaled from 1e-39 (below float's smallest normal number)
// to 1e33 (its square above float's largest): the camera and the unit
// distance follow, so the image is the same at every scale.
TEST(Hostile, EveryScaleRendersAsTheDoublePathOnEveryIsa) {
  const TetMesh base = test::jittered_grid();
  std::vector<std::vector<float>> unit_images;
  for (double scale : {1.0, 1e-39, 1e-20, 1e20, 1e33}) {
    auto pm = prepare(transformed(base, scale, 0));
    const std::vector<ScaledView> views = scaled_views(scale);
    for (size_t v = 0; v < views.size(); ++v)
      for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
        RenderOptions o = views[v].options;
        o.integrator = integrator;
        o.depth_limit = views[v].depth_limit;
        char label[160];
        std::snprintf(label, sizeof label, "scale %g, %s view, %s", scale, views[v].name.c_str(),
                      integrator == Integrator::exact ? "exact" : "paper");
        double opacity = 0;
        const double worst = every_isa_against_references(*pm, o, label, &opacity);
        EXPECT_GT(opacity, 0.05) << label << ": an empty image";
        // The scalar path at this scale against the scalar path at 1 (the
        // exact model only: the paper integrator's colour is emitted per
        // world unit of length, not per unit distance, so its image
        // depends on the scale).
        if (integrator == Integrator::exact) {
          o.isa = Isa::scalar;
          const std::vector<float> image = render(*pm, o).image.rgba;
          if (scale == 1.0) unit_images.push_back(image);
          else EXPECT_LE(largest_difference(image, unit_images[v]), 1e-3) << label << " against scale 1";
        }
        std::cout << "[hostile] " << label << ": largest difference " << worst << ", mean opacity " << opacity
                  << "\n";
      }
  }
}

// Scalars at the ends of double's range (+-1e308: their range overflows):
// normalised to [0, 255] without overflow, as point data and as cell data.
TEST(Hostile, ScalarsNearDoublesLimitsRenderOnEveryIsa) {
  TetMesh m = test::jittered_grid();
  double largest = 0;
  for (double& s : m.scalar) largest = std::max(largest, std::abs(s));
  for (double& s : m.scalar) s *= 1.7e308 / largest;
  auto pm = prepare(TetMesh(m));
  EXPECT_GT(pm->scalar_max - pm->scalar_min, std::numeric_limits<double>::max());  // (overflows)
  for (const ScaledView& v : scaled_views(1.0)) {
    RenderOptions o = v.options;
    o.depth_limit = v.depth_limit;
    double opacity = 0;
    every_isa_against_references(*pm, o, "scalars +-1.7e308, " + v.name + " view", &opacity);
    EXPECT_GT(opacity, 0.05) << v.name;
    o.scalar_range = std::make_pair(-1e308, 1e308);  // points beyond it too
    every_isa_against_references(*pm, o, "scalars +-1.7e308, range +-1e308, " + v.name + " view");
  }
  // Cell data: each tet the mean of its points.
  TetMesh cells = m;
  cells.cell_scalar.resize(cells.tet_count());
  for (size_t t = 0; t < cells.tet_count(); ++t) {
    double sum = 0;
    for (int k = 0; k < 4; ++k) sum += 0.25 * cells.scalar[cells.tets[4 * t + k]];
    cells.cell_scalar[t] = sum;
  }
  auto pc = prepare(std::move(cells));
  every_isa_against_references(*pc, scaled_views(1.0)[0].options, "cell scalars +-1.7e308");
}

// Attenuations beyond float's range (1e39 and more per unit distance), at
// control points beside modest ones: an opaque surface where the scalar
// reaches them, the same on every path.
TEST(Hostile, HugeAttenuationsRenderOnEveryIsa) {
  for (double huge : {1e39, 1e300, 1.7e308})
    for (double scale : {1.0, 1e-39, 1e33}) {
      auto pm = prepare(transformed(test::jittered_grid(), scale, 0));
      for (const ScaledView& v : scaled_views(scale))
        for (Integrator integrator : {Integrator::exact, Integrator::paper}) {
          RenderOptions o = v.options;
          o.depth_limit = v.depth_limit;
          o.integrator = integrator;
          o.transfer = TransferFunction({{0, 0.1, 0.2, 0.9, 0.2},
                                         {100, 0.1, 0.9, 0.7, 0.8},
                                         {150, 0.9, 0.9, 0.1, huge},
                                         {200, 0.9, 0.3, 0.1, 0.5},
                                         {255, 1.0, 1.0, 1.0, huge}});
          char label[160];
          std::snprintf(label, sizeof label, "attenuation %g, scale %g, %s view, %s", huge, scale, v.name.c_str(),
                        integrator == Integrator::exact ? "exact" : "paper");
          double opacity = 0;
          every_isa_against_references(*pm, o, label, &opacity);
          EXPECT_GT(opacity, 0.05) << label;
        }
    }
}

}  // namespace
}  // namespace tetcast
