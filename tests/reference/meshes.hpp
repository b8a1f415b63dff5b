#pragma once
// Small test meshes built in code, and the datasets when they are present.
//
// The structured meshes split every hex into 5 tets with the checkerboard
// parity of (i + j + k), written here independently of io's
// split_structured_grid, so that hexes can be left out (non-convex shapes,
// cavities) while neighbouring hexes still share their face diagonals.
#include <cmath>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "tetrahedralize/structured_grid.hpp"
#include "io/whole_mesh_readers.hpp"
#include "tetcast/io.hpp"
#include "tetcast/mesh.hpp"
#include "tetcast/render.hpp"
#include "tetcast/transfer_function.hpp"
#include "test_util.hpp"

namespace tetcast::test {

// A smooth, non-symmetric field, so that colour differences show up.
inline double smooth_scalar(double x, double y, double z) {
  return std::sin(1.7 * x + 0.3) + std::cos(2.3 * y - 0.5 * z) + 0.4 * z * x;
}

inline void set_smooth_scalar(TetMesh& m) {
  m.scalar.resize(m.point_count());
  for (size_t p = 0; p < m.point_count(); ++p) m.scalar[p] = smooth_scalar(m.x[p], m.y[p], m.z[p]);
}

// The 5 tets of a hex whose corners are numbered di + 2 dj + 4 dk. Even
// parity: the central tet takes the corners with di + dj + dk even, and
// each odd corner cuts off a corner tet with its three neighbours; odd
// parity swaps the roles. Orientation is left to prepare().
inline void append_hex_tets(const uint32_t c[8], bool odd, std::vector<uint32_t>& tets) {
  static constexpr int kEven[5][4] = {{0, 3, 5, 6}, {1, 0, 3, 5}, {2, 0, 3, 6}, {4, 0, 5, 6}, {7, 3, 5, 6}};
  static constexpr int kOdd[5][4] = {{1, 2, 4, 7}, {0, 1, 2, 4}, {3, 1, 2, 7}, {5, 1, 4, 7}, {6, 2, 4, 7}};
  const auto& table = odd ? kOdd : kEven;
  for (const auto& t : table)
    for (int k : t) tets.push_back(c[k]);
}

using HexFilter = std::function<bool(int i, int j, int k)>;

// A rectilinear grid with points at xs x ys x zs (i fastest), keeping the
// hexes (i, j, k) that `keep` accepts (all when empty). Points of dropped
// hexes stay in the mesh, unused.
inline TetMesh rectilinear_mesh(const std::vector<double>& xs, const std::vector<double>& ys,
                                const std::vector<double>& zs, const HexFilter& keep = {},
                                std::string name = "rectilinear") {
  TetMesh m;
  m.source = std::move(name);
  const int ni = int(xs.size()), nj = int(ys.size()), nk = int(zs.size());
  for (int k = 0; k < nk; ++k)
    for (int j = 0; j < nj; ++j)
      for (int i = 0; i < ni; ++i) {
        m.x.push_back(xs[i]);
        m.y.push_back(ys[j]);
        m.z.push_back(zs[k]);
      }
  auto index = [&](int i, int j, int k) { return uint32_t(i + ni * (j + nj * k)); };
  for (int k = 0; k + 1 < nk; ++k)
    for (int j = 0; j + 1 < nj; ++j)
      for (int i = 0; i + 1 < ni; ++i) {
        if (keep && !keep(i, j, k)) continue;
        uint32_t c[8];
        for (int corner = 0; corner < 8; ++corner)
          c[corner] = index(i + (corner & 1), j + ((corner >> 1) & 1), k + ((corner >> 2) & 1));
        append_hex_tets(c, (i + j + k) & 1, m.tets);
      }
  set_smooth_scalar(m);
  return m;
}

// n evenly spaced values from lo to hi.
inline std::vector<double> linspace(double lo, double hi, int n) {
  std::vector<double> v(n);
  for (int k = 0; k < n; ++k) v[k] = lo + (hi - lo) * k / (n - 1);
  v.back() = hi;
  return v;
}

// The unit cube as an n^3-point grid, split by io's split_structured_grid.
inline TetMesh unit_cube_grid(int n = 6) {
  TetMesh m;
  m.source = "unit cube grid";
  std::vector<double> t = linspace(0, 1, n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        m.x.push_back(t[i]);
        m.y.push_back(t[j]);
        m.z.push_back(t[k]);
      }
  m.tets = split_structured_grid(n, n, n);
  set_smooth_scalar(m);
  return m;
}

// A U shape: a 5x3x4-hex block with a 3x3x2 notch cut out of the top,
// open on both y sides, so rays leave and re-enter the same component.
inline TetMesh u_shaped_grid() {
  auto keep = [](int i, int, int k) { return !(i >= 1 && i <= 3 && k >= 2); };
  return rectilinear_mesh(linspace(0, 1.25, 6), linspace(0, 0.75, 4), linspace(0, 1, 5), keep,
                          "U-shaped grid");
}

// Two 3x3x3-hex cubes with a gap of half their size between them along x.
inline TetMesh two_cubes() {
  TetMesh a = rectilinear_mesh(linspace(0, 1, 4), linspace(0, 1, 4), linspace(0, 1, 4));
  TetMesh m = a;
  const uint32_t offset = uint32_t(a.point_count());
  for (size_t p = 0; p < a.point_count(); ++p) {
    m.x.push_back(a.x[p] + 1.5);
    m.y.push_back(a.y[p] + 0.2);  // shifted a little, so the views differ
    m.z.push_back(a.z[p]);
  }
  for (uint32_t v : a.tets) m.tets.push_back(v + offset);
  m.source = "two cubes";
  set_smooth_scalar(m);
  return m;
}

// A 5x5x5-hex cube with the 3x3x3 hexes at its centre removed: a closed
// internal cavity, so every ray through it exits and re-enters.
inline TetMesh cavity_grid() {
  auto keep = [](int i, int j, int k) {
    auto inner = [](int c) { return c >= 1 && c <= 3; };
    return !(inner(i) && inner(j) && inner(k));
  };
  return rectilinear_mesh(linspace(0, 1, 6), linspace(0, 1, 6), linspace(0, 1, 6), keep,
                          "cavity grid");
}

// An octahedron whose upper half is split along one diagonal of its
// square and the lower half along the other, glued by the flat tet of the
// square's four corners. prepare() drops the flat tet, so the square
// becomes two coincident boundary sheets: rays leave the mesh there and
// re-enter it at the same depth.
inline TetMesh octahedron_with_flat_tet() {
  TetMesh m;
  m.source = "octahedron with a flat tet";
  m.x = {0, 1, 1, 0, 0.5, 0.45};
  m.y = {0, 0, 1, 1, 0.55, 0.5};
  m.z = {0, 0, 0, 0, 0.8, -0.7};
  m.tets = {0, 1, 2, 4, 0, 2, 3, 4, 0, 1, 3, 5, 1, 2, 3, 5, 0, 1, 2, 3};
  set_smooth_scalar(m);
  return m;
}

// A deterministic value in [-1, 1) from an integer (a 64-bit mix), so the
// jitter is the same on every platform and standard library.
inline double hash_unit(uint64_t n) {
  n += 0x9E3779B97F4A7C15ull;
  n = (n ^ (n >> 30)) * 0xBF58476D1CE4E5B9ull;
  n = (n ^ (n >> 27)) * 0x94D049BB133111EBull;
  n ^= n >> 31;
  return double(n >> 11) * 0x1p-52 - 1;
}

// A 6x6x6-point grid with interior points moved by up to 0.2 cell in each
// coordinate: no face is axis-aligned, so views are generic.
inline TetMesh jittered_grid() {
  const int n = 6;
  const double h = 1.0 / (n - 1);
  TetMesh m = rectilinear_mesh(linspace(0, 1, n), linspace(0, 1, n), linspace(0, 1, n), {},
                               "jittered grid");
  for (int k = 1; k + 1 < n; ++k)
    for (int j = 1; j + 1 < n; ++j)
      for (int i = 1; i + 1 < n; ++i) {
        size_t p = size_t(i + n * (j + n * k));
        m.x[p] += 0.2 * h * hash_unit(3 * p);
        m.y[p] += 0.2 * h * hash_unit(3 * p + 1);
        m.z[p] += 0.2 * h * hash_unit(3 * p + 2);
      }
  set_smooth_scalar(m);
  return m;
}

inline std::optional<TetMesh> spx_mesh() {
  if (!have_data("spx/spx.vtk")) return std::nullopt;
  return read_vtk((data_dir() / "spx/spx.vtk").string());
}

inline std::optional<TetMesh> bluntfin_mesh() {
  if (!have_data("bluntfin/bluntfinxyz.bin") || !have_data("bluntfin/bluntfinq.bin"))
    return std::nullopt;
  return read_plot3d((data_dir() / "bluntfin/bluntfinxyz.bin").string(),
                     (data_dir() / "bluntfin/bluntfinq.bin").string());
}

inline TetMesh demo_mesh() { return make_demo_mesh(); }

// ---- Grids aligned with the pixel lattice, for axis-aligned views ----
//
// The box [0,4] x [0,4] x [0,7] has a diagonal of exactly 9, so a 72-pixel
// high image at zoom 1 has pixels of exactly 1/8 world unit and every
// screen coordinate below is computed without rounding. Grid lines at
// 0.5625 + k sit 1/16 off a multiple of 1/8 from the box centre, so they
// project onto pixel centres (interior vertices and edges are hit exactly
// by rays), while the box faces project onto pixel edges (no pixel centre
// lies on the silhouette, where the tie rule and a closed reference
// would legitimately differ).

// 0, offset, offset + 1, ... (below extent), extent.
inline std::vector<double> offset_lines(double extent, double offset) {
  std::vector<double> v{0};
  for (double c = offset; c < extent; c += 1) v.push_back(c);
  v.push_back(extent);
  return v;
}

// The same mesh with its points renumbered at random (tets keep their
// order and orientation).
inline TetMesh shuffled_points(const TetMesh& m, uint64_t seed) {
  std::vector<uint32_t> new_index(m.point_count());
  for (uint32_t i = 0; i < new_index.size(); ++i) new_index[i] = i;
  for (size_t i = new_index.size(); i > 1; --i)  // Fisher-Yates with hash_unit
    // hash_unit is in [-1, 1): shifted to [0, 1) (a negative double cast
    // to size_t is undefined).
    std::swap(new_index[i - 1], new_index[size_t((hash_unit(seed * 1000003 + i) + 1) / 2 * double(i)) % i]);
  TetMesh out = m;
  for (size_t p = 0; p < new_index.size(); ++p) {
    out.x[new_index[p]] = m.x[p];
    out.y[new_index[p]] = m.y[p];
    out.z[new_index[p]] = m.z[p];
    out.scalar[new_index[p]] = m.scalar[p];
  }
  for (uint32_t& v : out.tets) v = new_index[v];
  return out;
}

inline TetMesh axis_aligned_grid() {
  return rectilinear_mesh(offset_lines(4, 0.5625), offset_lines(4, 0.5625), offset_lines(7, 0.5625),
                          {}, "axis-aligned grid");
}

inline constexpr int kAxisImage = 72;  // width and height for axis_aligned_grid views

inline Camera axis_camera(glm::dvec3 dir, std::optional<glm::dvec3> up = std::nullopt) {
  Camera c;
  c.view_dir = dir;
  c.up = up;
  c.zoom = 1;
  c.width = c.height = kAxisImage;
  return c;
}

// For views along (1,1,0) and (1,1,1): pixels of 1/(8 sqrt 2) (up to
// rounding) make X = 8 (dx - dy) + W/2. The x lines sit at 0.5625 + k and
// the y lines at 0.5 + k, so interior vertical grid lines project to pixel
// centres and the box corners to pixel edges; the z lines sit half a pixel
// off multiples of 8 pixels, so along (1,1,0) interior vertices, and the
// face diagonals parallel to the view, fall on pixel centres too. The
// screen coordinates are rounded here: rays pass within ~1e-13 pixel of
// vertices and edges, which tests the consistency of the edge tests.
inline constexpr double kDiagonalPixel = 0.088388347648318440550;  // 1 / (8 sqrt 2)
inline constexpr int kDiagonalWidth = 80, kDiagonalHeight = 110;

inline TetMesh diagonal_grid() {
  std::vector<double> zs;
  for (double px : {-28.0, -23.5, -15.5, -7.5, 0.5, 8.5, 16.5, 24.5, 28.0})
    zs.push_back(3.5 + px * kDiagonalPixel);
  return rectilinear_mesh(offset_lines(4, 0.5625), offset_lines(4, 0.5), zs, {}, "diagonal grid");
}

inline Camera diagonal_camera(glm::dvec3 dir, const Bounds& b) {
  glm::dvec3 lo(b.lo[0], b.lo[1], b.lo[2]), hi(b.hi[0], b.hi[1], b.hi[2]);
  Camera c;
  c.view_dir = dir;
  c.width = kDiagonalWidth;
  c.height = kDiagonalHeight;
  // pixel_size = 2r / (zoom * height), with r half the diagonal.
  c.zoom = glm::length(hi - lo) / (kDiagonalHeight * kDiagonalPixel);
  return c;
}

// Colours that differ between neighbouring control points and a modest
// attenuation (optical depth about 1 across the mesh), so that colour
// errors anywhere along the ray stay visible.
inline TransferFunction modest_transfer() {
  return TransferFunction({{0, 0.1, 0.2, 0.9, 0.2},
                           {70, 0.1, 0.9, 0.7, 0.8},
                           {128, 0.9, 0.9, 0.1, 0.1},
                           {190, 0.9, 0.3, 0.1, 1.2},
                           {255, 1.0, 1.0, 1.0, 0.4}});
}

// ---- Random views ----

// Uniform on the unit sphere (z uniform in [-1, 1], longitude uniform).
inline glm::dvec3 random_direction(uint64_t seed) {
  double z = hash_unit(2 * seed);
  double phi = 3.14159265358979323846 * (hash_unit(2 * seed + 1) + 1);
  double r = std::sqrt(std::max(0.0, 1 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// A random camera: direction on the sphere, size in [w0, w1] x [h0, h1],
// zoom in [1, 2].
inline Camera random_camera(uint64_t seed, int w0, int w1, int h0, int h1) {
  auto pick = [&](uint64_t k, int lo, int hi) {
    return lo + int((hash_unit(seed * 7919 + k) + 1) / 2 * (hi - lo + 1)) % (hi - lo + 1);
  };
  Camera c;
  c.view_dir = random_direction(seed);
  c.width = pick(11, w0, w1);
  c.height = pick(12, h0, h1);
  c.zoom = 1 + (hash_unit(seed * 7919 + 13) + 1) / 2;
  return c;
}

}  // namespace tetcast::test
