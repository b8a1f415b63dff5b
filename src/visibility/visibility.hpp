#pragma once
// Visibility: for every pixel, the boundary triangles where its ray enters
// the mesh, sorted by the depth at which the ray crosses each of them.
//
// Layout: counts turned into prefix sums (offset, one per pixel plus one)
// and one array of entries, so a pixel's list is entries[offset[p] ..
// offset[p+1]). Built tile by tile in parallel; the result does not depend
// on the number of threads.
#include <cstdint>
#include <span>
#include <vector>

#include "simd/packet_kernels.hpp"
#include "view/view_transform.hpp"

namespace tetcast {

class PreparedMesh;

using simd::PixelEntry;

struct PixelLists {
  int width = 0, height = 0;
  std::vector<uint32_t> offset;
  std::vector<PixelEntry> entries;

  std::span<const PixelEntry> at(int i, int j) const {
    size_t p = size_t(j) * width + i;
    return {entries.data() + offset[p], entries.data() + offset[p + 1]};
  }
  uint64_t bytes() const {
    return offset.capacity() * sizeof(uint32_t) + entries.capacity() * sizeof(PixelEntry);
  }
};

// Square screen tiles: the unit of parallel work in visibility and ray casting.
using simd::kTileSize;

// Boundary faces with a point marked in `left_out` (one byte per point,
// or empty: none) are left out: the near zone's points in front of the
// near plane (view/near_zone.hpp).
//
// The scalar reference, on double screen points.
void build_pixel_lists(const PreparedMesh& mesh, const ScreenPoints& screen, int width,
                       int height, PixelLists& lists, std::span<const uint8_t> left_out = {});
// The packet kernels' version, on float screen points.
void build_pixel_lists(const PreparedMesh& mesh, const ScreenPointsF& screen,
                       const simd::PacketKernels& kernels, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out = {});

}  // namespace tetcast
