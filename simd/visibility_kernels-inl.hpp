// Visibility on packets: the boundary triangles' pixel hits, and the
// point-in-triangle test kernel.
// Per instruction set (the -inl convention): included by simd/kernels_impl.hpp
// in each kernels_<isa>.cpp, which defines TETCAST_KERNEL_ISA.
#pragma once
#include "simd/edge_tests-inl.hpp"
#include "simd/packet_kernels.hpp"
#include "simd/vec.hpp"

namespace tetcast::simd::TETCAST_KERNEL_ISA {
namespace {

// ---------------------------------------------------------------------------
// Visibility: each candidate triangle of a tile is tested on blocks of
// pixel centres (4x4 for 16 lanes, 4x2 for 8, 2x2 for 4), so the lanes
// follow the shape of small triangles.
template <int W>
struct BlockShape {
  static constexpr int width = W == 4 ? 2 : 4;
  static constexpr int shift = W == 4 ? 1 : 2;  // log2(width)
  static constexpr int height = W / width;
};

template <int W>
uint32_t tile_hits(const ScreenF& sp, const VisibilityTile& tile, PixelEntry* entries, uint16_t* pixels) {
  using F = typename Pack<W>::F;
  using I = typename Pack<W>::I;
  using Shape = BlockShape<W>;
  const I lane = lane_index<I>();
  const I ox = lane & (Shape::width - 1), oy = lane >> Shape::shift;
  const TileRect& r = tile.rect;
  uint32_t appended = 0;
  for (uint32_t n = 0; n < tile.count; ++n) {
    const TriangleCandidate& c = tile.candidates[tile.items[n]];
    const int i0 = c.i0 > r.x0 ? c.i0 : r.x0, i1 = c.i1 < r.x1 - 1 ? c.i1 : r.x1 - 1;
    const int j0 = c.j0 > r.y0 ? c.j0 : r.y0, j1 = c.j1 < r.y1 - 1 ? c.j1 : r.y1 - 1;
    const TrianglePack<W> t = triangle_pack<W>(sp, c.u, c.v, c.w);
    const float zu = sp.z[c.u], zv = sp.z[c.v], zw = sp.z[c.w];
    for (int j = j0; j <= j1; j += Shape::height)
      for (int i = i0; i <= i1; i += Shape::width) {
        const I pi = ox + i, pj = oy + j;
        const F px = __builtin_convertvector(pi, F) + 0.5f;
        const F py = __builtin_convertvector(pj, F) + 0.5f;
        F e[3];
        const I inside = front_inside<W>(t, px, py, e) & (pi <= i1) & (pj <= j1);
        const uint32_t bits = mask_bits<W>(inside);
        // (Compress stores append without a branch on the hits: on AVX-512
        // the branch was mispredicted often, and an empty block appends
        // nothing.)
        if (!kCompressStore && !bits) continue;
        // Barycentric weights from the edge values, as the scalar path.
        const F sum = e[0] + e[1] + e[2];
        const F interpolated = (e[1] * zu + e[2] * zv + e[0] * zw) /
                               (sum == 0 ? splat<F>(1.0f) : sum);
        const F depth = sum == 0 ? splat<F>((zu + zv + zw) / 3) : interpolated;
        appended += append_lanes<W>(bits, depth, (pj - r.y0) * kTileSize + (pi - r.x0), c.face,
                                    entries + appended, pixels + appended);
      }
  }
  return appended;
}

template <int W>
void points_in_triangle(const ScreenF& sp, uint32_t u, uint32_t v, uint32_t w, const float* px,
                        const float* py, uint32_t n, uint8_t* inside) {
  using F = typename Pack<W>::F;
  const TrianglePack<W> t = triangle_pack<W>(sp, u, v, w);
  for (uint32_t first = 0; first < n; first += W) {
    F x{}, y{};
    const uint32_t count = n - first < W ? n - first : W;
    if (count == W) {
      __builtin_memcpy(&x, px + first, sizeof x);
      __builtin_memcpy(&y, py + first, sizeof y);
    } else {
      for (uint32_t k = 0; k < count; ++k) {
        x[k] = px[first + k];
        y[k] = py[first + k];
      }
    }
    F e[3];
    const uint32_t bits = mask_bits<W>(front_inside<W>(t, x, y, e));
    for (uint32_t k = 0; k < count; ++k) inside[first + k] = (bits >> k) & 1;
  }
}

}  // namespace
}  // namespace tetcast::simd::TETCAST_KERNEL_ISA
