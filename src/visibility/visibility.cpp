#include "visibility/visibility.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "render/prepared_mesh.hpp"
#include "simd/edge_function.hpp"

namespace tetcast {
namespace {

// A front-facing candidate: a boundary face and its pixel bounding box
// (inclusive pixel indices whose centres may lie inside).
struct Candidate {
  uint32_t face;
  int i0, i1, j0, j1;
};

struct FaceVertices {
  uint32_t u, v, w;
};

FaceVertices outward_vertices(const TetMesh& mesh, uint32_t handle) {
  const uint32_t* t = &mesh.tets[4 * handle_tet(handle)];
  const int* fv = kFaceVertices[handle_face(handle)];
  return {t[fv[0]], t[fv[1]], t[fv[2]]};
}

// A boundary face can be entered only where its edge tests all say -1
// (outward normal towards the viewer). Faces that are clearly back-facing
// are culled; near edge-on ones are kept and decided per pixel, so the
// cull never disagrees with the walk.
std::vector<Candidate> front_candidates(const PreparedMesh& pm, const ScreenPoints& sp,
                                        int width, int height) {
  std::vector<Candidate> out;
  for (uint32_t handle : pm.connectivity.boundary_faces) {
    auto [u, v, w] = outward_vertices(pm.mesh, handle);
    double minx = std::min({sp.x[u], sp.x[v], sp.x[w]}), maxx = std::max({sp.x[u], sp.x[v], sp.x[w]});
    double miny = std::min({sp.y[u], sp.y[v], sp.y[w]}), maxy = std::max({sp.y[u], sp.y[v], sp.y[w]});
    double area2 = simd::edge_value(sp.x[u], sp.y[u], sp.x[v], sp.y[v], sp.x[w], sp.y[w]);
    double extent = std::max(maxx - minx, maxy - miny);
    if (area2 > 1e-10 * extent * extent) continue;
    // Pixel centres c = i + 1/2 inside [min, max].
    int i0 = std::max(0, int(std::ceil(minx - 0.5))), i1 = std::min(width - 1, int(std::floor(maxx - 0.5)));
    int j0 = std::max(0, int(std::ceil(miny - 0.5))), j1 = std::min(height - 1, int(std::floor(maxy - 0.5)));
    if (minx > width || maxx < 0 || miny > height || maxy < 0 || i0 > i1 || j0 > j1) continue;
    out.push_back({handle, i0, i1, j0, j1});
  }
  return out;
}

// Candidates per tile: counts, prefix sums and one array.
struct TileBins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<uint32_t> offset;
  std::vector<uint32_t> items;  // indices into the candidate array
};

TileBins bin_to_tiles(const std::vector<Candidate>& cands, int width, int height) {
  TileBins bins;
  bins.tiles_x = (width + kTileSize - 1) / kTileSize;
  bins.tiles_y = (height + kTileSize - 1) / kTileSize;
  bins.offset.assign(size_t(bins.tiles_x) * bins.tiles_y + 1, 0);
  auto for_tiles = [&](const Candidate& c, auto&& fn) {
    for (int ty = c.j0 / kTileSize; ty <= c.j1 / kTileSize; ++ty)
      for (int tx = c.i0 / kTileSize; tx <= c.i1 / kTileSize; ++tx) fn(size_t(ty) * bins.tiles_x + tx);
  };
  for (const Candidate& c : cands) for_tiles(c, [&](size_t t) { ++bins.offset[t + 1]; });
  for (size_t t = 1; t < bins.offset.size(); ++t) bins.offset[t] += bins.offset[t - 1];
  std::vector<uint32_t> cursor(bins.offset.begin(), bins.offset.end() - 1);
  bins.items.resize(bins.offset.back());
  for (uint32_t k = 0; k < cands.size(); ++k)
    for_tiles(cands[k], [&](size_t t) { bins.items[cursor[t]++] = k; });
  return bins;
}

// Calls fn(pixel_index, test) for every pixel of the tile that the
// candidate's face is entered at.
template <class Fn>
void scan_tile(const PreparedMesh& pm, const ScreenPoints& sp, const Candidate& c, int tx, int ty,
               int width, Fn&& fn) {
  auto [u, v, w] = outward_vertices(pm.mesh, c.face);
  int i0 = std::max(c.i0, tx * kTileSize), i1 = std::min(c.i1, tx * kTileSize + kTileSize - 1);
  int j0 = std::max(c.j0, ty * kTileSize), j1 = std::min(c.j1, ty * kTileSize + kTileSize - 1);
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      simd::TriangleTest t = simd::triangle_test(sp.x.data(), sp.y.data(), u, v, w, i + 0.5, j + 0.5);
      if (t.side() == -1) fn(size_t(j) * width + i, t, u, v, w);
    }
}

template <class Fn>
void for_each_tile(const TileBins& bins, Fn&& fn) {
  tbb::parallel_for(tbb::blocked_range<int>(0, bins.tiles_x * bins.tiles_y, 1), [&](auto range) {
    for (int t = range.begin(); t != range.end(); ++t) fn(t % bins.tiles_x, t / bins.tiles_x, t);
  });
}

}  // namespace

void build_pixel_lists(const PreparedMesh& pm, const ScreenPoints& sp, int width, int height,
                       PixelLists& lists) {
  lists.width = width;
  lists.height = height;
  const size_t pixels = size_t(width) * height;
  std::vector<Candidate> cands = front_candidates(pm, sp, width, height);
  TileBins bins = bin_to_tiles(cands, width, height);

  // Pass 1: count the hits of every pixel (each tile owns its pixels).
  lists.offset.assign(pixels + 1, 0);
  uint32_t* count = lists.offset.data() + 1;
  for_each_tile(bins, [&](int tx, int ty, int t) {
    for (uint32_t k = bins.offset[t]; k < bins.offset[t + 1]; ++k)
      scan_tile(pm, sp, cands[bins.items[k]], tx, ty, width,
                [&](size_t p, const simd::TriangleTest&, uint32_t, uint32_t, uint32_t) { ++count[p]; });
  });
  for (size_t p = 0; p < pixels; ++p) lists.offset[p + 1] += lists.offset[p];
  lists.entries.resize(lists.offset[pixels]);

  // Pass 2: fill in depth and face, then sort each pixel's list by depth
  // (the face handle breaks ties, so the order is fixed).
  for_each_tile(bins, [&](int tx, int ty, int t) {
    int x0 = tx * kTileSize, x1 = std::min(width, x0 + kTileSize);
    int y0 = ty * kTileSize, y1 = std::min(height, y0 + kTileSize);
    uint32_t cursor[kTileSize * kTileSize];
    for (int j = y0; j < y1; ++j)
      for (int i = x0; i < x1; ++i) cursor[(j - y0) * kTileSize + (i - x0)] = lists.offset[size_t(j) * width + i];
    for (uint32_t k = bins.offset[t]; k < bins.offset[t + 1]; ++k) {
      const Candidate& c = cands[bins.items[k]];
      scan_tile(pm, sp, c, tx, ty, width,
                [&](size_t p, const simd::TriangleTest& test, uint32_t u, uint32_t v, uint32_t w) {
                  int i = int(p % width), j = int(p / width);
                  uint32_t& at = cursor[(j - y0) * kTileSize + (i - x0)];
                  lists.entries[at++] = {test.interpolate(sp.z[u], sp.z[v], sp.z[w]), c.face};
                });
    }
    for (int j = y0; j < y1; ++j)
      for (int i = x0; i < x1; ++i) {
        size_t p = size_t(j) * width + i;
        std::sort(lists.entries.begin() + lists.offset[p], lists.entries.begin() + lists.offset[p + 1],
                  [](const PixelEntry& a, const PixelEntry& b) {
                    return a.depth != b.depth ? a.depth < b.depth : a.face < b.face;
                  });
      }
  });
}

}  // namespace tetcast
