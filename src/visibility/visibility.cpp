#include "visibility/visibility.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "render/prepared_mesh.hpp"
#include "simd/edge_function.hpp"

namespace tetcast {
namespace {

using simd::TriangleCandidate;

// A boundary face can be entered only where its edge tests all say -1
// (outward normal towards the viewer). Faces that are clearly back-facing
// are culled; near edge-on ones are kept and decided per pixel, so the
// cull never disagrees with the walk. The pixel range is widened by a
// hair (more for far coordinates) so that a centre the edge tests accept
// is never outside it.
template <class T>
bool front_candidate(const PreparedMesh& pm, const ScreenArrays<T>& sp, int width, int height,
                     std::span<const uint8_t> left_out, uint32_t handle, TriangleCandidate& out) {
  const uint32_t* t = &pm.mesh.tets[4 * handle_tet(handle)];
  const int* fv = kFaceVertices[handle_face(handle)];
  const uint32_t u = t[fv[0]], v = t[fv[1]], w = t[fv[2]];
  if (!left_out.empty() && (left_out[u] | left_out[v] | left_out[w])) return false;
  double xs[3] = {sp.x[u], sp.x[v], sp.x[w]}, ys[3] = {sp.y[u], sp.y[v], sp.y[w]};
  double minx = std::min({xs[0], xs[1], xs[2]}), maxx = std::max({xs[0], xs[1], xs[2]});
  double miny = std::min({ys[0], ys[1], ys[2]}), maxy = std::max({ys[0], ys[1], ys[2]});
  double area2 = simd::edge_value(xs[0], ys[0], xs[1], ys[1], xs[2], ys[2]);
  double extent = std::max(maxx - minx, maxy - miny);
  if (area2 > 1e-5 * extent * extent) return false;
  if (minx > width || maxx < 0 || miny > height || maxy < 0) return false;
  // Float edge tests round in proportion to the coordinates' size.
  const double far = std::max({std::abs(minx), std::abs(maxx), std::abs(miny), std::abs(maxy)});
  const double hair = 1e-3 + 1e-6 * far;  // pixels
  // Pixel centres c = i + 1/2 inside [min, max].
  int i0 = std::max(0, int(std::ceil(minx - 0.5 - hair)));
  int i1 = std::min(width - 1, int(std::floor(maxx - 0.5 + hair)));
  int j0 = std::max(0, int(std::ceil(miny - 0.5 - hair)));
  int j1 = std::min(height - 1, int(std::floor(maxy - 0.5 + hair)));
  if (i0 > i1 || j0 > j1) return false;
  out = {handle, u, v, w, i0, i1, j0, j1};
  return true;
}

// In parallel over fixed chunks of the boundary, joined in chunk order, so
// the candidates (and everything after them) do not depend on threads.
template <class T>
std::vector<TriangleCandidate> front_candidates(const PreparedMesh& pm, const ScreenArrays<T>& sp,
                                                int width, int height,
                                                std::span<const uint8_t> left_out) {
  constexpr size_t kChunk = 4096;
  const std::vector<uint32_t>& faces = pm.connectivity.boundary_faces;
  std::vector<std::vector<TriangleCandidate>> chunks((faces.size() + kChunk - 1) / kChunk);
  tbb::parallel_for(size_t(0), chunks.size(), [&](size_t c) {
    const size_t end = std::min(faces.size(), (c + 1) * kChunk);
    TriangleCandidate cand;
    for (size_t f = c * kChunk; f < end; ++f)
      if (front_candidate(pm, sp, width, height, left_out, faces[f], cand)) chunks[c].push_back(cand);
  });
  size_t total = 0;
  for (const auto& c : chunks) total += c.size();
  std::vector<TriangleCandidate> out;
  out.reserve(total);
  for (const auto& c : chunks) out.insert(out.end(), c.begin(), c.end());
  return out;
}

// Candidates per tile: counts, prefix sums and one array.
struct TileBins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<uint32_t> offset;
  std::vector<uint32_t> items;  // indices into the candidate array
};

TileBins bin_to_tiles(const std::vector<TriangleCandidate>& cands, int width, int height) {
  TileBins bins;
  bins.tiles_x = (width + kTileSize - 1) / kTileSize;
  bins.tiles_y = (height + kTileSize - 1) / kTileSize;
  bins.offset.assign(size_t(bins.tiles_x) * bins.tiles_y + 1, 0);
  auto for_tiles = [&](const TriangleCandidate& c, auto&& fn) {
    for (int ty = c.j0 / kTileSize; ty <= c.j1 / kTileSize; ++ty)
      for (int tx = c.i0 / kTileSize; tx <= c.i1 / kTileSize; ++tx) fn(size_t(ty) * bins.tiles_x + tx);
  };
  for (const TriangleCandidate& c : cands) for_tiles(c, [&](size_t t) { ++bins.offset[t + 1]; });
  for (size_t t = 1; t < bins.offset.size(); ++t) bins.offset[t] += bins.offset[t - 1];
  std::vector<uint32_t> cursor(bins.offset.begin(), bins.offset.end() - 1);
  bins.items.resize(bins.offset.back());
  for (uint32_t k = 0; k < cands.size(); ++k)
    for_tiles(cands[k], [&](size_t t) { bins.items[cursor[t]++] = k; });
  return bins;
}

// The scalar reference of PacketKernels::tile_hits: the same contract,
// one pixel at a time in double precision.
void scalar_tile_hits(const ScreenPoints& sp, const simd::VisibilityTile& tile, uint32_t* hits,
                      PixelEntry* entries, uint32_t* cursor) {
  const simd::TileRect& r = tile.rect;
  for (uint32_t n = 0; n < tile.count; ++n) {
    const TriangleCandidate& c = tile.candidates[tile.items[n]];
    const int i0 = std::max(c.i0, r.x0), i1 = std::min(c.i1, r.x1 - 1);
    const int j0 = std::max(c.j0, r.y0), j1 = std::min(c.j1, r.y1 - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        simd::TriangleTest t =
            simd::triangle_test(sp.x.data(), sp.y.data(), c.u, c.v, c.w, i + 0.5, j + 0.5);
        if (t.side() != -1) continue;
        const int local = (j - r.y0) * kTileSize + (i - r.x0);
        ++hits[local];
        if (entries) entries[cursor[local]++] = {t.interpolate(sp.z[c.u], sp.z[c.v], sp.z[c.w]), c.face};
      }
  }
}

// Both passes over the tiles, in parallel, with `tile_hits` doing the
// point-in-triangle tests: pass 1 counts every pixel's hits (each tile
// owns its pixels), prefix sums make the offsets, pass 2 fills in depth
// and face and sorts each list by depth (the face handle breaks ties, so
// the order is fixed).
template <class T, class TileHits>
void build_lists(const PreparedMesh& pm, const ScreenArrays<T>& sp, int width, int height,
                 TileHits&& tile_hits, PixelLists& lists, std::span<const uint8_t> left_out) {
  lists.width = width;
  lists.height = height;
  const size_t pixels = size_t(width) * height;
  const std::vector<TriangleCandidate> cands = front_candidates(pm, sp, width, height, left_out);
  const TileBins bins = bin_to_tiles(cands, width, height);
  auto for_each_tile = [&](auto&& fn) {
    tbb::parallel_for(tbb::blocked_range<int>(0, bins.tiles_x * bins.tiles_y, 1), [&](auto range) {
      for (int t = range.begin(); t != range.end(); ++t) {
        const int x0 = (t % bins.tiles_x) * kTileSize, y0 = (t / bins.tiles_x) * kTileSize;
        simd::VisibilityTile tile{{x0, y0, std::min(width, x0 + kTileSize), std::min(height, y0 + kTileSize)},
                                  cands.data(), bins.items.data() + bins.offset[t],
                                  bins.offset[t + 1] - bins.offset[t]};
        fn(tile);
      }
    });
  };
  auto for_each_pixel = [](const simd::TileRect& r, auto&& fn) {
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) fn(i, j, (j - r.y0) * kTileSize + (i - r.x0));
  };

  lists.offset.assign(pixels + 1, 0);
  for_each_tile([&](const simd::VisibilityTile& tile) {
    uint32_t hits[simd::kTilePixels] = {};
    tile_hits(sp, tile, hits, nullptr, nullptr);
    for_each_pixel(tile.rect, [&](int i, int j, int local) {
      lists.offset[size_t(j) * width + i + 1] = hits[local];
    });
  });
  for (size_t p = 0; p < pixels; ++p) lists.offset[p + 1] += lists.offset[p];
  lists.entries.resize(lists.offset[pixels]);

  for_each_tile([&](const simd::VisibilityTile& tile) {
    uint32_t hits[simd::kTilePixels] = {}, cursor[simd::kTilePixels];
    for_each_pixel(tile.rect, [&](int i, int j, int local) {
      cursor[local] = lists.offset[size_t(j) * width + i];
    });
    tile_hits(sp, tile, hits, lists.entries.data(), cursor);
    for_each_pixel(tile.rect, [&](int i, int j, int) {
      const size_t p = size_t(j) * width + i;
      std::sort(lists.entries.begin() + lists.offset[p], lists.entries.begin() + lists.offset[p + 1],
                [](const PixelEntry& a, const PixelEntry& b) {
                  return a.depth != b.depth ? a.depth < b.depth : a.face < b.face;
                });
    });
  });
}

}  // namespace

void build_pixel_lists(const PreparedMesh& pm, const ScreenPoints& sp, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out) {
  build_lists(pm, sp, width, height, scalar_tile_hits, lists, left_out);
}

void build_pixel_lists(const PreparedMesh& pm, const ScreenPointsF& sp,
                       const simd::PacketKernels& kernels, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out) {
  const simd::ScreenF screen{sp.x.data(), sp.y.data(), sp.z.data(), sp.s.data()};
  build_lists(pm, sp, width, height,
              [&](const ScreenPointsF&, const simd::VisibilityTile& tile, uint32_t* hits,
                  PixelEntry* entries, uint32_t* cursor) {
                kernels.tile_hits(screen, tile, hits, entries, cursor);
              },
              lists, left_out);
}

}  // namespace tetcast
