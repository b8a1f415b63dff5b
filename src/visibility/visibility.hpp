#pragma once
// Visibility: for every pixel, the boundary triangles where its ray enters
// the mesh, sorted by the depth at which the ray crosses each of them.
//
// Layout: counts turned into prefix sums (offset, kTileSlots per tile) and
// one array of entries, so a pixel's list is entries[offset[q] ..
// offset[q+1]) with q = list_slot(i, j, width): tile by tile (see
// simd/packet_kernels.hpp). Each tile's lists are one range of `entries`,
// claimed in the entry array once the tile's hits are known, so tiles are
// built independently, in parallel; the array has room for the most hits
// the tiles can have (or for what a memory limit allows, if less), and the
// room not used is never written (nor, where the memory is fresh, paged in).
// The lists do not depend on the number of threads (where each tile's lists
// lie in the array does).
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "simd/packet_kernels.hpp"
#include "tetcast/error.hpp"
#include "view/view_transform.hpp"

namespace tetcast {

class PreparedMesh;

using simd::PixelEntry;

// A vector whose resize leaves new elements uninitialised: the lists are
// written in full in parallel, so zeroing them first would be serial work.
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

struct PixelLists {
  int width = 0, height = 0;
  std::vector<uint32_t, UninitialisedAllocator<uint32_t>> offset;
  std::vector<PixelEntry, UninitialisedAllocator<PixelEntry>> entries;

  uint64_t used = 0;  // entries written (the rest is unused room)
  // The boundary faces facing the viewer, as the lists were built from
  // them; kept as room for the next frame's (see FrameBuffers).
  std::vector<simd::TriangleCandidate, UninitialisedAllocator<simd::TriangleCandidate>> candidates;

  // Slots: whole tiles and one more per tile (offset has slots() values).
  size_t slots() const { return size_t(simd::tiles_across(width)) * simd::tiles_across(height) * simd::kTileSlots; }
  std::span<const PixelEntry> at(int i, int j) const {
    const uint64_t q = simd::list_slot(i, j, width);
    return {entries.data() + offset[q], entries.data() + offset[q + 1]};
  }
  // What the lists occupy (not the room left unused).
  uint64_t bytes() const {
    return offset.size() * sizeof(uint32_t) + used * sizeof(PixelEntry) +
           candidates.size() * sizeof(simd::TriangleCandidate);
  }
  // The room the arrays hold (kept from frame to frame by FrameBuffers).
  uint64_t room() const {
    return offset.capacity() * sizeof(uint32_t) + entries.capacity() * sizeof(PixelEntry) +
           candidates.capacity() * sizeof(simd::TriangleCandidate);
  }
};

// Thrown when the lists have more entries than `max_entries` allows: the
// tiles stop claiming room as soon as their hits pass it, so no more than
// that is ever written. `entries` is how many were found by then (a lower
// bound of the lists' size).
class PixelListsTooLarge : public Error {
 public:
  PixelListsTooLarge(uint64_t entries, uint64_t max_entries)
      : Error("visibility: the pixel lists have more than " + std::to_string(max_entries) + " entries"),
        entries(entries), max_entries(max_entries) {}
  uint64_t entries, max_entries;
};

// Square screen tiles: the unit of parallel work in visibility and ray casting.
using simd::kTileSize;

// Boundary faces with a point marked in `left_out` (one byte per point,
// or empty: none) are left out: the near zone's points in front of the
// near plane (view/near_zone.hpp).
//
// `max_entries`: the most entries the lists may have (a memory limit);
// beyond it PixelListsTooLarge is thrown. More than 2^32 entries is an
// Error in any case.
//
// The scalar reference, on double screen points.
void build_pixel_lists(const PreparedMesh& mesh, const ScreenPoints& screen, int width,
                       int height, PixelLists& lists, std::span<const uint8_t> left_out = {},
                       uint64_t max_entries = UINT64_MAX);
// The packet kernels' version, on float screen points.
void build_pixel_lists(const PreparedMesh& mesh, const ScreenPointsF& screen,
                       const simd::PacketKernels& kernels, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out = {},
                       uint64_t max_entries = UINT64_MAX);

// The lists of rays handed over to the kernels part-way (the near zone's,
// view/near_zone.hpp): for each pixel whose byte in `marks` equals `take`,
// its hand-over entry first, then its entries of `lists` beyond it
// (deeper, and of another face); the other pixels' lists are empty.
void hand_over_lists(const PixelLists& lists, std::span<const uint8_t> marks, uint8_t take,
                     std::span<const PixelEntry> handover, PixelLists& out);

}  // namespace tetcast
