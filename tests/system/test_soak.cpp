// Differential soak: random valid meshes (perturbed grids of hexahedra split
// by the tetrahedralisation stage, grids with cavities, several components,
// grids aligned with the pixel lattice so that vertices fall on pixel centres
// and faces are seen exactly edge-on) under random cameras (random, axis-
// aligned and diagonal directions; zooms that put pixel centres on projected
// vertices; perspective cameras outside the mesh and inside it). Every instruction set is compared with the scalar path, and the
// scalar path with the brute-force reference.
//
//   test_soak                 the short run of the suite
//   test_soak --minutes N     runs cases for N minutes and prints the counts
//   test_soak --seed N        runs the one case N (to look at a mismatch again)
#include <chrono>
#include <cstring>
#include <array>
#include <iostream>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "reference/brute_force.hpp"
#include "reference/meshes.hpp"
#include "scene/prepared_mesh.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/render.hpp"

namespace tetcast {
namespace {

double g_minutes = 0;  // 0: the short run
uint64_t g_seed = 0;    // not 0: only this case

constexpr double kReferenceTolerance = 1e-5;  // scalar path against brute force (as test_walk_bruteforce)
constexpr double kPacketTolerance = 1e-3;     // float packets against the double scalar path

// True when the mesh folds over itself somewhere: two tets on one face whose
// far points lie on the same side of it. Such a mesh covers some points
// twice, with two different interpolations of the field there, so it is no
// valid mesh (folded meshes are the hostile tests' business, not the soak's).
bool folds(const TetMesh& m) {
  auto side = [&](const std::array<uint32_t, 3>& f, uint32_t d) {
    const glm::dvec3 a(m.x[f[0]], m.y[f[0]], m.z[f[0]]), b(m.x[f[1]], m.y[f[1]], m.z[f[1]]),
        c(m.x[f[2]], m.y[f[2]], m.z[f[2]]), p(m.x[d], m.y[d], m.z[d]);
    const double v = glm::dot(glm::cross(b - a, c - a), p - a);
    return v > 0 ? 1 : v < 0 ? -1 : 0;
  };
  std::map<std::array<uint32_t, 3>, int> first_side;
  for (size_t t = 0; t < m.tet_count(); ++t)
    for (int skip = 0; skip < 4; ++skip) {
      std::array<uint32_t, 3> f;
      for (int k = 0, n = 0; k < 4; ++k)
        if (k != skip) f[n++] = m.tets[4 * t + k];
      std::sort(f.begin(), f.end());
      const int s = side(f, m.tets[4 * t + skip]);
      if (s == 0) return true;
      auto [it, inserted] = first_side.emplace(f, s);
      if (!inserted && it->second == s) return true;
    }
  return false;
}

// A grid of ni x nj x nk hexahedra with random jitter and random point
// numbering, split by the tetrahedralisation stage; some hexes left out
// (cavities, or two components when a whole layer goes). A jitter that
// folds the grid is drawn again.
TetMesh random_hex_mesh(std::mt19937& rng) {
  std::uniform_int_distribution<int> size(2, 6);
  const int ni = size(rng), nj = size(rng), nk = size(rng);
  std::uniform_real_distribution<double> jitter(-0.22, 0.22), unit(0, 1);
  auto id = [&](int i, int j, int k) { return uint32_t(i + (ni + 1) * (j + (nj + 1) * k)); };
  const double holes = unit(rng) < 0.5 ? 0.0 : 0.25;
  const int cut_layer = unit(rng) < 0.3 && nk > 2 ? 1 + int(rng() % uint32_t(nk - 2)) : -1;
  std::vector<std::array<uint32_t, 8>> hexes;
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i) {
        if (k == cut_layer || unit(rng) < holes) continue;
        hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                         id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
      }
  if (hexes.empty())
    hexes.push_back({id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0), id(0, 0, 1), id(1, 0, 1), id(1, 1, 1),
                     id(0, 1, 1)});
  for (;;) {
    CellMesh m;
    m.source = "random hexahedra";
    for (int k = 0; k <= nk; ++k)
      for (int j = 0; j <= nj; ++j)
        for (int i = 0; i <= ni; ++i) m.add_point(i + jitter(rng), j + jitter(rng), k + jitter(rng));
    for (const auto& h : hexes) m.add_cell(kHexahedron, h);
    DataArray field{"field", 1, {}};
    for (size_t p = 0; p < m.point_count(); ++p) field.values.push_back(test::smooth_scalar(m.x[p], m.y[p], m.z[p]));
    m.point_data.push_back(std::move(field));
    TetMesh tets = TetMesh::from_cells(m);
    if (!folds(tets)) return tets;
  }
}

struct Case {
  TetMesh mesh;
  Camera camera;
  std::string name;
};

Case random_case(uint64_t seed) {
  std::mt19937 rng(uint32_t(seed * 2654435761u + 17));
  Case c;
  switch (seed % 6) {
    case 4:
    case 5: {
      // Perspective: from outside (4), or from inside the mesh with a near
      // plane that cuts it (5).
      c.mesh = random_hex_mesh(rng);
      const Bounds b = mesh_bounds(c.mesh);
      const glm::dvec3 lo(b.lo[0], b.lo[1], b.lo[2]), hi(b.hi[0], b.hi[1], b.hi[2]);
      std::uniform_real_distribution<double> unit(0, 1);
      SceneCamera s;
      if (seed % 6 == 4) {
        s.position = 0.5 * (lo + hi) + (0.8 + 2 * unit(rng)) * glm::length(hi - lo) * test::random_direction(seed);
        s.focal_point = 0.5 * (lo + hi);
      } else {
        s.position = lo + glm::dvec3(unit(rng), unit(rng), unit(rng)) * (hi - lo);
        s.focal_point = s.position + test::random_direction(seed);
        s.clipping_range = std::make_pair(0.02 + 0.5 * unit(rng), 4 * glm::length(hi - lo));
      }
      s.view_up = test::random_direction(seed + 7);
      s.view_angle = 20 + 50 * unit(rng);
      c.camera.scene = s;
      c.camera.width = 40 + int(rng() % 41);
      c.camera.height = 40 + int(rng() % 41);
      c.name = seed % 6 == 4 ? "perspective from outside" : "perspective from inside";
      break;
    }
    case 0:
    case 1:
      c.mesh = random_hex_mesh(rng);
      c.camera = test::random_camera(seed, 40, 80, 40, 80);
      c.name = "random hexahedra";
      break;
    case 2: {
      // The lattice-aligned grid, renumbered: vertices on pixel centres.
      c.mesh = test::shuffled_points(test::axis_aligned_grid(), seed);
      const glm::dvec3 axes[] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
      c.camera = test::axis_camera(axes[seed / 4 % 6]);
      c.name = "aligned grid";
      break;
    }
    default: {
      c.mesh = test::shuffled_points(test::diagonal_grid(), seed);
      const Bounds b = mesh_bounds(c.mesh);
      c.camera = test::diagonal_camera(seed / 4 % 2 ? glm::dvec3(1, 1, 0) : glm::dvec3(1, 1, 1), b);
      c.name = "diagonal grid";
      break;
    }
  }
  return c;
}

struct Counts {
  uint64_t cases = 0, images = 0, pixels = 0, mismatches = 0;
  // Differences that float and double may rightly make (see run_case).
  uint64_t termination_ties = 0, silhouette_pixels = 0;
  double worst_reference = 0, worst_packet = 0;
};

double max_diff(const Image& a, const Image& b) {
  double d = 0;
  for (size_t k = 0; k < a.rgba.size(); ++k) d = std::max(d, double(std::abs(a.rgba[k] - b.rgba[k])));
  return d;
}

void run_case(uint64_t seed, Counts& counts) {
  Case c = random_case(seed);
  auto pm = prepare(std::move(c.mesh));
  RenderOptions o;
  o.camera = c.camera;
  o.integrator = seed % 2 ? Integrator::paper : Integrator::exact;
  o.unit_distance = 0.5 + double(seed % 5);
  o.isa = Isa::scalar;
  const RenderResult scalar = render(*pm, o);
  const test::ReferenceImage ref = test::reference_render(*pm, o);
  const double d = max_diff(scalar.image, ref.image);
  counts.worst_reference = std::max(counts.worst_reference, d);
  ++counts.cases;
  ++counts.images;
  counts.pixels += scalar.stats.active_pixels;
  // The meshes are valid (no folds, no overlapping parts), so no ray may
  // find itself inside the mesh twice over.
  if (d > kReferenceTolerance || scalar.stats.lost_pixels || scalar.stats.overlapping_pixels) {
    ++counts.mismatches;
    ADD_FAILURE() << "seed " << seed << " (" << c.name << "): scalar path against brute force differs by " << d
                  << ", lost " << scalar.stats.lost_pixels << ", overlapping " << scalar.stats.overlapping_pixels;
  }
  for (Isa isa : packet_isas()) {
    if (!isa_supported(isa)) continue;
    o.isa = isa;
    const RenderResult packet = render(*pm, o);
    double dp = max_diff(packet.image, scalar.image);
    ++counts.images;
    // A ray whose opacity lands on max_alpha (regular meshes and constant
    // attenuation make sums land on round values) stops after that
    // segment in one precision and one segment later in the other: a tie
    // of the early termination, told apart by rendering both without it.
    if (dp > kPacketTolerance) {
      RenderOptions all = o;
      all.max_alpha = 1;
      const RenderResult packet_all = render(*pm, all);
      all.isa = Isa::scalar;
      if (max_diff(packet_all.image, render(*pm, all).image) <= kPacketTolerance) {
        ++counts.termination_ties;
        dp = 0;
      }
    }
    counts.worst_packet = std::max(counts.worst_packet, dp);
    // A pixel centre within float rounding of the silhouette may be in the
    // mesh for one precision only; its ray grazes the boundary, so the
    // colour check above still holds it (a hole would not pass it).
    counts.silhouette_pixels += packet.stats.active_pixels > scalar.stats.active_pixels
                                    ? packet.stats.active_pixels - scalar.stats.active_pixels
                                    : scalar.stats.active_pixels - packet.stats.active_pixels;
    if (dp > kPacketTolerance || packet.stats.lost_pixels) {
      ++counts.mismatches;
      ADD_FAILURE() << "seed " << seed << " (" << c.name << "): " << isa_name(isa) << " against scalar differs by "
                    << dp << ", active " << packet.stats.active_pixels << " vs " << scalar.stats.active_pixels;
    }
  }
}

TEST(Soak, RandomMeshesAndCamerasAgreeWithTheReferences) {
  Counts counts;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed_minutes = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 60;
  };
  for (uint64_t seed = g_seed ? g_seed : 1;; ++seed) {
    run_case(seed, counts);
    if (g_seed) break;
    if (g_minutes > 0 ? elapsed_minutes() >= g_minutes : seed >= 60) break;
  }
  std::cout << "[soak] " << counts.cases << " cases, " << counts.images << " images, " << counts.pixels
            << " active pixels (scalar path), " << counts.mismatches << " mismatches; largest difference "
            << counts.worst_reference << " (scalar vs brute force), " << counts.worst_packet
            << " (packets vs scalar); " << counts.termination_ties << " early-termination ties, "
            << counts.silhouette_pixels << " silhouette pixels in the mesh for one precision only, "
            << elapsed_minutes() << " min\n";
  EXPECT_EQ(counts.mismatches, 0u);
}

}  // namespace
}  // namespace tetcast

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  for (int k = 1; k + 1 < argc; ++k)
    if (std::strcmp(argv[k], "--minutes") == 0) tetcast::g_minutes = std::atof(argv[k + 1]);
    else if (std::strcmp(argv[k], "--seed") == 0) tetcast::g_seed = std::strtoull(argv[k + 1], nullptr, 10);
  return RUN_ALL_TESTS();
}
