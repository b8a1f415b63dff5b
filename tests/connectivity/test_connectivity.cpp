// Prep.I against independent counts: the formula 4H + 2Q for structured
// grids split into 5 tets per hex, and the paper's Table 1.
#include <cmath>
#include <array>
#include <map>
#include <tuple>
#include <set>

#include "tetrahedralize/structured_grid.hpp"
#include "io/whole_mesh_readers.hpp"
#include "scene/prepared_mesh.hpp"
#include "test_util.hpp"
#include "tetcast/tetcast.hpp"

namespace tetcast {
namespace {

TetMesh grid_mesh(int ni, int nj, int nk) {
  TetMesh m;
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i) {
        m.x.push_back(i);
        m.y.push_back(1.5 * j);
        m.z.push_back(0.7 * k + 0.1 * i);
        m.scalar.push_back(i + j + k);
      }
  m.tets = split_structured_grid(ni, nj, nk);
  m.source = "grid";
  return m;
}

struct GridCounts {
  uint64_t hexes, quads, boundary_quads;
};

GridCounts grid_counts(uint64_t ni, uint64_t nj, uint64_t nk) {
  GridCounts c;
  c.hexes = (ni - 1) * (nj - 1) * (nk - 1);
  c.quads = ni * (nj - 1) * (nk - 1) + (ni - 1) * nj * (nk - 1) + (ni - 1) * (nj - 1) * nk;
  c.boundary_quads = 2 * ((nj - 1) * (nk - 1) + (ni - 1) * (nk - 1) + (ni - 1) * (nj - 1));
  return c;
}

TEST(Connectivity, StructuredGridsMatchFormula) {
  const int sizes[][3] = {{2, 2, 2}, {3, 2, 2}, {3, 3, 3}, {5, 4, 3}, {8, 7, 6}, {17, 9, 12}};
  for (auto& s : sizes) {
    auto pm = prepare(grid_mesh(s[0], s[1], s[2]), 2);
    MeshInfo info = mesh_info(*pm);
    GridCounts c = grid_counts(s[0], s[1], s[2]);
    SCOPED_TRACE(std::to_string(s[0]) + "x" + std::to_string(s[1]) + "x" + std::to_string(s[2]));
    EXPECT_EQ(info.tets, 5 * c.hexes);
    EXPECT_EQ(info.triangles, 4 * c.hexes + 2 * c.quads);
    EXPECT_EQ(info.boundary_triangles, 2 * c.boundary_quads);
    EXPECT_EQ(info.components, 1u);
    EXPECT_EQ(info.dropped_degenerate, 0u);
  }
}

// The second half of each link: 0 on the boundary, else the other tet's
// point off the face and a rotation r under which every point of the face
// is where the walk takes it to be, kFaceVertices[f][i] of this tet being
// kFaceVertices[g][(r - i) mod 3] of the other.
// Every rotation occurs (the links do not all share one by accident).
void expect_opposite_points(const PreparedMesh& pm) {
  const Connectivity& c = pm.connectivity;
  std::set<uint32_t> rotations;
  for (uint32_t h = 0; h < c.handles(); ++h) {
    const uint32_t other = c.neighbor(h);
    if (other == kNoNeighbor) {
      ASSERT_EQ(c.opposite(h), 0u) << "handle " << h;
      continue;
    }
    const uint32_t* mine = &pm.mesh.tets[4 * handle_tet(h)];
    const uint32_t* theirs = &pm.mesh.tets[4 * handle_tet(other)];
    ASSERT_EQ(link_point(c.opposite(h)), theirs[handle_face(other)]) << "handle " << h;
    const uint32_t r = link_rotation(c.opposite(h));
    ASSERT_LT(r, 3u) << "handle " << h;
    rotations.insert(r);
    for (uint32_t i = 0; i < 3; ++i)
      ASSERT_EQ(mine[kFaceVertices[handle_face(h)][i]], theirs[kFaceVertices[handle_face(other)][(r + 3 - i) % 3]])
          << "handle " << h << ", vertex " << i;
  }
  EXPECT_EQ(rotations.size(), 3u);
}

// Each boundary face's three points, as visibility reads them, are its
// tet's points on that face in outward order.
void expect_boundary_points(const PreparedMesh& pm) {
  const Connectivity& c = pm.connectivity;
  ASSERT_EQ(c.boundary_points.size(), 3 * c.boundary_faces.size());
  for (size_t k = 0; k < c.boundary_faces.size(); ++k) {
    const uint32_t h = c.boundary_faces[k];
    for (int n = 0; n < 3; ++n)
      ASSERT_EQ(c.boundary_points[3 * k + n], pm.mesh.tets[4 * handle_tet(h) + kFaceVertices[handle_face(h)][n]])
          << "boundary face " << k;
  }
}

// Every link joins tets on opposite sides of their face (the rotation
// table holds only for those), and a face whose tets lie on one side is
// linked by neither.
void expect_links_between_sides(const PreparedMesh& pm) {
  const Connectivity& c = pm.connectivity;
  auto points = [&](uint32_t h) {
    std::array<uint32_t, 3> p;
    for (int k = 0; k < 3; ++k) p[k] = pm.mesh.tets[4 * handle_tet(h) + kFaceVertices[handle_face(h)][k]];
    return p;
  };
  // The signed volume of the face's triangle with a point: which side it is on.
  auto side = [&](std::array<uint32_t, 3> f, uint32_t q) {
    const double ax = pm.mesh.x[f[1]] - pm.mesh.x[f[0]], ay = pm.mesh.y[f[1]] - pm.mesh.y[f[0]],
                 az = pm.mesh.z[f[1]] - pm.mesh.z[f[0]];
    const double bx = pm.mesh.x[f[2]] - pm.mesh.x[f[0]], by = pm.mesh.y[f[2]] - pm.mesh.y[f[0]],
                 bz = pm.mesh.z[f[2]] - pm.mesh.z[f[0]];
    const double qx = pm.mesh.x[q] - pm.mesh.x[f[0]], qy = pm.mesh.y[q] - pm.mesh.y[f[0]], qz = pm.mesh.z[q] - pm.mesh.z[f[0]];
    return (ay * bz - az * by) * qx + (az * bx - ax * bz) * qy + (ax * by - ay * bx) * qz;
  };
  for (uint32_t h = 0; h < c.handles(); ++h) {
    const uint32_t other = c.neighbor(h);
    if (other == kNoNeighbor) continue;
    // Outward order: this tet's own point is behind its face, the other's in front.
    const auto f = points(h);
    ASSERT_LT(side(f, pm.mesh.tets[4 * handle_tet(h) + handle_face(h)]), 0) << "handle " << h;
    ASSERT_GT(side(f, pm.mesh.tets[4 * handle_tet(other) + handle_face(other)]), 0) << "handle " << h;
  }
}

// Neighbour links are symmetric, join tets that share 3 vertices, and the
// two tets lie on opposite sides of the shared face.
TEST(Connectivity, NeighboursAreSymmetricAndShareAFace) {
  auto pm = prepare(grid_mesh(6, 5, 4), 1);
  auto n = [&](uint32_t h) { return pm->connectivity.neighbor(h); };
  const auto& tets = pm->mesh.tets;
  size_t boundary = 0;
  for (uint32_t h = 0; h < pm->connectivity.handles(); ++h) {
    if (n(h) == kNoNeighbor) {
      ++boundary;
      continue;
    }
    ASSERT_EQ(n(n(h)), h);
    std::set<uint32_t> a, b;
    for (int k = 0; k < 3; ++k) {
      a.insert(tets[4 * handle_tet(h) + kFaceVertices[handle_face(h)][k]]);
      b.insert(tets[4 * handle_tet(n(h)) + kFaceVertices[handle_face(n(h))][k]]);
    }
    ASSERT_EQ(a, b);
    // The opposite vertices are not on the face.
    EXPECT_FALSE(a.count(tets[4 * handle_tet(n(h)) + handle_face(n(h))]));
  }
  expect_opposite_points(*pm);
  expect_boundary_points(*pm);
  expect_links_between_sides(*pm);
  // Whole rows per cache line: the walk reads a row with one load.
  EXPECT_EQ(reinterpret_cast<uintptr_t>(pm->connectivity.links.data()) % memory::kCacheLine, 0u);
  EXPECT_EQ(boundary, pm->connectivity.boundary_faces.size());
}

// A double cone of 2m tets around point 0 (the smallest vertex of 6m of
// their faces, so one bucket far larger than the grids'): 3m interior
// triangles, 2m on the boundary, 3 neighbours for every tet.
TEST(Connectivity, LargeBucketOfAFan) {
  const int m = 40;
  TetMesh mesh;
  auto add_point = [&](double x, double y, double z) {
    mesh.x.push_back(x);
    mesh.y.push_back(y);
    mesh.z.push_back(z);
    mesh.scalar.push_back(z);
  };
  add_point(0, 0, 0);
  add_point(0, 0, 1);
  add_point(0, 0, -1);
  for (int i = 0; i < m; ++i) add_point(std::cos(2 * M_PI * i / m), std::sin(2 * M_PI * i / m), 0);
  for (int i = 0; i < m; ++i) {
    const uint32_t r0 = 3 + i, r1 = 3 + (i + 1) % m;
    mesh.tets.insert(mesh.tets.end(), {0, 1, r0, r1});
    mesh.tets.insert(mesh.tets.end(), {0, 2, r1, r0});
  }
  auto pm = prepare(mesh, 2);
  MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.triangles, uint64_t(5 * m));
  EXPECT_EQ(info.boundary_triangles, uint64_t(2 * m));
  EXPECT_EQ(info.components, 1u);
  auto n = [&](uint32_t h) { return pm->connectivity.neighbor(h); };
  for (uint32_t t = 0; t < 2 * m; ++t) {
    int linked = 0;
    for (int f = 0; f < 4; ++f) {
      const uint32_t h = face_handle(t, f);
      if (n(h) == kNoNeighbor) continue;
      ++linked;
      EXPECT_EQ(n(n(h)), h);
    }
    EXPECT_EQ(linked, 3) << "tet " << t;
  }
}

// The curve order renumbers points and tets only: the same tets (by their
// corner coordinates, in the same corner order), the same links between
// them, the same boundary, and the same image on both render paths.
TEST(Connectivity, CurveOrderKeepsTheMeshAndTheImage) {
  TetMesh input = grid_mesh(14, 11, 9);
  // Points numbered at random, so that the curve has something to do.
  std::vector<uint32_t> shuffle(input.point_count());
  for (uint32_t i = 0; i < shuffle.size(); ++i) shuffle[i] = uint32_t((uint64_t(i) * 7919) % shuffle.size());
  TetMesh m = input;
  for (size_t p = 0; p < shuffle.size(); ++p) {
    m.x[shuffle[p]] = input.x[p];
    m.y[shuffle[p]] = input.y[p];
    m.z[shuffle[p]] = input.z[p];
    m.scalar[shuffle[p]] = input.scalar[p];
  }
  for (uint32_t& v : m.tets) v = shuffle[v];
  auto pm = prepare(m, 2);
  PreparedMesh ordered = *pm;
  order_along_curve(ordered.mesh, ordered.connectivity);
  ASSERT_EQ(ordered.mesh.tets.size(), pm->mesh.tets.size());
  ASSERT_NE(ordered.mesh.tets, pm->mesh.tets);
  using Corners = std::array<double, 16>;  // x, y, z, s of the 4 corners in order
  auto corners = [](const TetMesh& mesh, uint32_t t) {
    Corners c;
    for (int k = 0; k < 4; ++k) {
      const uint32_t p = mesh.tets[4 * t + k];
      c[4 * k] = mesh.x[p], c[4 * k + 1] = mesh.y[p], c[4 * k + 2] = mesh.z[p], c[4 * k + 3] = mesh.scalar[p];
    }
    return c;
  };
  // Each face's link, described by the corners of both tets and the faces.
  using Link = std::tuple<Corners, int, Corners, int>;
  auto links = [&](const PreparedMesh& p) {
    std::multiset<Link> out;
    std::multiset<Corners> tets;
    for (uint32_t h = 0; h < p.connectivity.handles(); ++h) {
      const uint32_t n = p.connectivity.neighbor(h);
      if (handle_face(h) == 0) tets.insert(corners(p.mesh, handle_tet(h)));
      Corners none{};
      out.insert(n == kNoNeighbor ? Link{corners(p.mesh, handle_tet(h)), handle_face(h), none, -1}
                                  : Link{corners(p.mesh, handle_tet(h)), handle_face(h),
                                         corners(p.mesh, handle_tet(n)), handle_face(n)});
    }
    return std::pair{tets, out};
  };
  EXPECT_EQ(links(*pm), links(ordered));
  EXPECT_EQ(ordered.connectivity.boundary_faces.size(), pm->connectivity.boundary_faces.size());
  EXPECT_TRUE(std::is_sorted(ordered.connectivity.boundary_faces.begin(), ordered.connectivity.boundary_faces.end()));
  for (uint32_t h : ordered.connectivity.boundary_faces) EXPECT_EQ(ordered.connectivity.neighbor(h), kNoNeighbor);
  expect_opposite_points(ordered);
  expect_boundary_points(ordered);
  for (Isa isa : {Isa::scalar, Isa::automatic}) {
    RenderOptions o;
    o.camera.width = 96;
    o.camera.height = 80;
    o.camera.view_dir = {-1, -0.4, -0.7};
    o.isa = isa;
    RenderResult a = render(*pm, o), b = render(ordered, o);
    EXPECT_EQ(a.stats.samples, b.stats.samples) << isa_name(isa);
    ASSERT_EQ(a.image.rgba.size(), b.image.rgba.size());
    float worst = 0;
    for (size_t i = 0; i < a.image.rgba.size(); ++i) worst = std::max(worst, std::abs(a.image.rgba[i] - b.image.rgba[i]));
    EXPECT_LT(worst, 1e-5f) << isa_name(isa);
  }
}

TEST(Connectivity, CountsDisconnectedParts) {
  TetMesh a = grid_mesh(3, 3, 3), b = grid_mesh(4, 3, 2);
  uint32_t offset = uint32_t(a.point_count());
  for (size_t i = 0; i < b.point_count(); ++i) {
    a.x.push_back(b.x[i] + 100);
    a.y.push_back(b.y[i]);
    a.z.push_back(b.z[i]);
    a.scalar.push_back(b.scalar[i]);
  }
  for (uint32_t v : b.tets) a.tets.push_back(v + offset);
  EXPECT_EQ(mesh_info(*prepare(a)).components, 2u);
}

TEST(Connectivity, ReorientsNegativeTetsAndDropsFlatOnes) {
  TetMesh m = grid_mesh(3, 3, 3);
  std::swap(m.tets[0], m.tets[1]);  // tet 0 now has negative volume
  // A flat tet: four points of one grid face.
  m.tets.insert(m.tets.end(), {0, 1, 3, 4});
  auto pm = prepare(m);
  MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.dropped_degenerate, 1u);
  EXPECT_EQ(info.folded_faces, 0u);
  EXPECT_GE(info.reoriented, 1u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("degenerate"), std::string::npos);
  EXPECT_EQ(info.tets, 41u);         // as read
  EXPECT_EQ(info.render_tets, 40u);  // as rendered
  // The flat tet's faces (0,1,3) and (0,3,4)... are new triangles; those it
  // shares with the grid are not.
  EXPECT_EQ(info.render_boundary_triangles, 2 * grid_counts(3, 3, 3).boundary_quads);
  expect_opposite_points(*pm);  // made after the reorientation and compaction
}

TEST(Connectivity, NonManifoldFaceIsBoundaryWithAWarning) {
  TetMesh m = TetMesh::from_arrays(
      std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 1, 1, 1},
      std::vector<uint32_t>{0, 1, 2, 3, 0, 2, 1, 4, 0, 1, 2, 5}, std::vector<double>(6, 1.0),
      "three.vtk");
  auto pm = prepare(m);
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.render_boundary_triangles, 12u);  // every face of the three tets
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("three.vtk"), std::string::npos) << info.warnings[0];
  EXPECT_NE(info.warnings[0].find("non-manifold"), std::string::npos) << info.warnings[0];
  EXPECT_NE(info.warnings[0].find("shared by 3 tets (0, 1, 2)"), std::string::npos) << info.warnings[0];
}

// A grid in which one tet is replaced by its mirror image through one of
// its faces: the mirrored tet lies on its neighbour's side of that face.
// Both are kept and rendered; the face between them links neither.
TEST(Connectivity, KeepsAFoldedTetWithItsFaceUnlinked) {
  TetMesh m = grid_mesh(8, 8, 8);
  uint32_t t = 5 * 100 + 2;  // some interior tet
  uint32_t* v = &m.tets[4 * t];
  double cx = (m.x[v[0]] + m.x[v[1]] + m.x[v[2]]) / 3, cy = (m.y[v[0]] + m.y[v[1]] + m.y[v[2]]) / 3,
         cz = (m.z[v[0]] + m.z[v[1]] + m.z[v[2]]) / 3;
  m.x.push_back(2 * cx - m.x[v[3]]);
  m.y.push_back(2 * cy - m.y[v[3]]);
  m.z.push_back(2 * cz - m.z[v[3]]);
  m.scalar.push_back(0);
  // The folded tet keeps face (v0,v1,v2) shared with its old neighbour
  // across it, but lies on that neighbour's side.
  std::vector<uint32_t> folded{v[0], v[1], v[2], uint32_t(m.x.size() - 1)};
  m.tets.erase(m.tets.begin() + 4 * t, m.tets.begin() + 4 * t + 4);
  m.tets.insert(m.tets.end(), folded.begin(), folded.end());
  auto pm = prepare(m);
  MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.folded_faces, 1u);
  EXPECT_EQ(info.render_tets, info.tets);
  EXPECT_EQ(info.dropped_degenerate + info.dropped_no_value, 0u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("1 faces lie between two tets on the same side"), std::string::npos)
      << info.warnings[0];
  // The removed tet leaves a hole of 4 faces (3 around it on the grid's
  // tets, and the shared one, now the neighbour's and the folded tet's),
  // and the folded tet's other 3 faces are its own.
  EXPECT_EQ(info.render_boundary_triangles, 2 * grid_counts(8, 8, 8).boundary_quads + 3 + 1 + 1 + 3);
  expect_opposite_points(*pm);
  expect_boundary_points(*pm);
  expect_links_between_sides(*pm);
}

// The links of an unstructured mesh (the built-in demo: several parts,
// tets of every shape) as the walk reads them.
TEST(Connectivity, DemoMeshLinks) {
  auto pm = prepare(make_demo_mesh());
  expect_opposite_points(*pm);
  expect_boundary_points(*pm);
}

// Two tets on the same side of their shared face (0,1,2): the face is a
// boundary face of both, and the warning counts it and names the tets.
TEST(Connectivity, FoldedTetsAreNotLinked) {
  TetMesh m = TetMesh::from_arrays(
      std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.2, 0.2, 0.5},
      std::vector<uint32_t>{0, 1, 2, 3, 0, 1, 2, 4}, std::vector<double>(5, 1.0), "folded.vtk");
  auto pm = prepare(m);
  const MeshInfo info = mesh_info(*pm);
  EXPECT_EQ(info.folded_faces, 1u);
  EXPECT_EQ(info.render_tets, 2u);
  EXPECT_EQ(info.render_boundary_triangles, 8u);  // every face of both
  EXPECT_EQ(info.components, 2u);
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("folded.vtk: 1 faces"), std::string::npos) << info.warnings[0];
  EXPECT_NE(info.warnings[0].find("the first: tets 0 and 1"), std::string::npos) << info.warnings[0];
  for (uint32_t h = 0; h < pm->connectivity.handles(); ++h) EXPECT_EQ(pm->connectivity.neighbor(h), kNoNeighbor);
}

TEST(Connectivity, ResultDoesNotDependOnThreads) {
  auto a = prepare(grid_mesh(12, 9, 7), 1), b = prepare(grid_mesh(12, 9, 7), 2);
  EXPECT_EQ(a->connectivity.links, b->connectivity.links);
  EXPECT_EQ(a->connectivity.boundary_faces, b->connectivity.boundary_faces);
}

struct Table1Row {
  const char* xyz;
  const char* q;
  uint64_t points, tets, triangles;
  uint64_t components;  // Combustion Chamber's two folded tets are linked to nothing
};

TEST(Connectivity, PaperTable1) {
  const Table1Row rows[] = {
      {"bluntfin/bluntfinxyz.bin", "bluntfin/bluntfinq.bin", 40960, 187395, 381548, 1},
      {"combustion/combxyz.bin", "combustion/combq.bin", 47025, 215040, 437888, 3},
  };
  for (const Table1Row& row : rows) {
    TETCAST_REQUIRE_DATA(row.xyz);
    auto dir = test::data_dir();
    auto pm = prepare(read_plot3d((dir / row.xyz).string(), (dir / row.q).string()));
    MeshInfo info = mesh_info(*pm);
    EXPECT_EQ(info.points, row.points);
    EXPECT_EQ(info.tets, row.tets);
    EXPECT_EQ(info.triangles, row.triangles);
    EXPECT_EQ(info.render_tets + info.dropped_degenerate, row.tets);
    EXPECT_EQ(info.components, row.components);
    // The command line prints the same counts.
    auto r = test::run_cli("info '" + (dir / row.xyz).string() + "' --q '" + (dir / row.q).string() + "'");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("\"points\": " + std::to_string(row.points)), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"tets\": " + std::to_string(row.tets)), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"triangles\": " + std::to_string(row.triangles)), std::string::npos)
        << r.output;
  }
}

}  // namespace
}  // namespace tetcast
