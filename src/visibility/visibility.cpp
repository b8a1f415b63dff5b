#include "visibility/visibility.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <numeric>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "scene/prepared_mesh.hpp"
#include "simd/edge_function.hpp"
#include "tetcast/error.hpp"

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
                     std::span<const uint8_t> left_out, size_t face, TriangleCandidate& out) {
  const uint32_t* points = &pm.connectivity.boundary_points[3 * face];
  const uint32_t handle = pm.connectivity.boundary_faces[face];
  const uint32_t u = points[0], v = points[1], w = points[2];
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

// In parallel over fixed chunks of the boundary, each written where the
// chunk's faces are and then moved up behind the chunks before it, so the
// candidates (and everything after them) do not depend on threads. `out`
// is room kept from frame to frame (PixelLists::candidates).
template <class T, class Out>
void front_candidates(const PreparedMesh& pm, const ScreenArrays<T>& sp, int width, int height,
                      std::span<const uint8_t> left_out, Out& out) {
  constexpr size_t kChunk = 1024;  // (Blunt Fin: 14 chunks; 4 were too few to share)
  const std::vector<uint32_t>& faces = pm.connectivity.boundary_faces;
  std::vector<size_t> found((faces.size() + kChunk - 1) / kChunk);
  out.clear();  // (kept room: not copied on growth, nor grown beyond this frame)
  out.resize(faces.size());
  tbb::parallel_for(size_t(0), found.size(), [&](size_t c) {
    const size_t end = std::min(faces.size(), (c + 1) * kChunk);
    size_t n = c * kChunk;
    for (size_t f = c * kChunk; f < end; ++f) n += front_candidate(pm, sp, width, height, left_out, f, out[n]);
    found[c] = n - c * kChunk;
  });
  // Moved by one thread. (Copied in parallel, Blunt Fin's join took 31 us
  // on two threads against 5 on one: a line written on one core and then
  // read or overwritten on the other costs about 10 ns here.)
  size_t total = found.empty() ? 0 : found[0];
  for (size_t c = 1; c < found.size(); ++c) {
    std::memmove(out.data() + total, out.data() + c * kChunk, found[c] * sizeof(TriangleCandidate));
    total += found[c];
  }
  out.resize(total);
}

// A candidate's pixel range clipped to a tile, inclusive (empty where
// i0 > i1 or j0 > j1): the pixel centres tile_hits tests.
struct PixelRange {
  int i0, i1, j0, j1;
  uint64_t centres() const { return uint64_t(std::max(0, i1 - i0 + 1)) * uint64_t(std::max(0, j1 - j0 + 1)); }
};
PixelRange clipped(const TriangleCandidate& c, const simd::TileRect& r) {
  return {std::max(c.i0, r.x0), std::min(c.i1, r.x1 - 1), std::max(c.j0, r.y0), std::min(c.j1, r.y1 - 1)};
}

// Candidates per tile: counts, prefix sums and one array; and the most
// hits each tile can have (its candidates' pixel centres in the tile),
// summed over the tiles before it: room_start[t] .. room_start[t + 1] is
// where tile t writes its lists.
struct TileBins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<uint32_t> offset;
  std::vector<uint32_t> items;  // indices into the candidate array
  std::vector<uint64_t> room_start;
};

// A tile's item takes 4 bytes, an entry 16: the items count against the
// entries' limit at a quarter of an entry each.
constexpr uint64_t kItemsPerEntry = sizeof(PixelEntry) / sizeof(uint32_t);

// Each tile's items in candidate order. The candidates are cut into a fixed
// number of blocks (not one per thread, so nothing depends on threads),
// counted per block and tile in parallel (with the tiles' room, while the
// candidates are in cache), then filled in parallel, each block from where
// the blocks before it end in each tile. More items than `max_entries`
// allows (as above) are refused before they are allocated.
TileBins bin_to_tiles(std::span<const TriangleCandidate> cands, int width, int height, uint64_t max_entries) {
  TileBins bins;
  bins.tiles_x = simd::tiles_across(width);
  bins.tiles_y = simd::tiles_across(height);
  const size_t tiles = size_t(bins.tiles_x) * bins.tiles_y;
  const size_t blocks = std::clamp<size_t>(cands.size() / 2048, 1, 16);
  auto block_range = [&](size_t b) {
    return std::pair{cands.size() * b / blocks, cands.size() * (b + 1) / blocks};
  };
  auto for_tiles = [&](const TriangleCandidate& c, auto&& fn) {
    for (int ty = c.j0 / kTileSize; ty <= c.j1 / kTileSize; ++ty)
      for (int tx = c.i0 / kTileSize; tx <= c.i1 / kTileSize; ++tx) fn(tx, ty, size_t(ty) * bins.tiles_x + tx);
  };
  // cursor[b * tiles + t]: first a count, then where block b writes in tile t.
  std::vector<uint32_t> cursor(blocks * tiles, 0);
  std::vector<uint64_t> room(blocks * tiles, 0);
  tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
    uint32_t* count = &cursor[b * tiles];
    uint64_t* block_room = &room[b * tiles];
    const auto [begin, end] = block_range(b);
    for (size_t k = begin; k < end; ++k)
      for_tiles(cands[k], [&](int tx, int ty, size_t t) {
        ++count[t];
        block_room[t] += clipped(cands[k], simd::tile_rect(tx, ty, width, height)).centres();
      });
  });
  bins.offset.assign(tiles + 1, 0);
  bins.room_start.assign(tiles + 1, 0);
  for (size_t t = 0; t < tiles; ++t) {
    uint32_t at = bins.offset[t];
    uint64_t tile_room = 0;
    for (size_t b = 0; b < blocks; ++b) {
      const uint32_t n = cursor[b * tiles + t];
      cursor[b * tiles + t] = at;
      at += n;
      tile_room += room[b * tiles + t];
    }
    bins.offset[t + 1] = at;
    bins.room_start[t + 1] = bins.room_start[t] + tile_room;
  }
  // (Every item has a pixel centre of its tile, so the items are never
  // more than the room; but many faces across many tiles are many items.)
  if (max_entries < UINT64_MAX / kItemsPerEntry && bins.offset.back() > max_entries * kItemsPerEntry)
    throw PixelListsTooLarge(bins.offset.back() / kItemsPerEntry, max_entries);
  bins.items.resize(bins.offset.back());
  tbb::parallel_for(size_t(0), blocks, [&](size_t b) {
    uint32_t* at = &cursor[b * tiles];
    const auto [begin, end] = block_range(b);
    for (size_t k = begin; k < end; ++k)
      for_tiles(cands[k], [&](int, int, size_t t) { bins.items[at[t]++] = uint32_t(k); });
  });
  return bins;
}

// The scalar reference of PacketKernels::tile_hits: the same contract,
// one pixel at a time in double precision.
uint32_t scalar_tile_hits(const ScreenPoints& sp, const simd::VisibilityTile& tile, PixelEntry* entries,
                          uint16_t* pixels) {
  const simd::TileRect& r = tile.rect;
  uint32_t appended = 0;
  for (uint32_t n = 0; n < tile.count; ++n) {
    const TriangleCandidate& c = tile.candidates[tile.items[n]];
    const PixelRange p = clipped(c, r);
    for (int j = p.j0; j <= p.j1; ++j)
      for (int i = p.i0; i <= p.i1; ++i) {
        simd::TriangleTest t =
            simd::triangle_test(sp.x.data(), sp.y.data(), c.u, c.v, c.w, i + 0.5, j + 0.5);
        if (t.side() != -1) continue;
        entries[appended] = {t.interpolate(sp.z[c.u], sp.z[c.v], sp.z[c.w]), c.face};
        pixels[appended++] = uint16_t((j - r.y0) * kTileSize + (i - r.x0));
      }
  }
  return appended;
}

// A pixel's list by depth, the face handle breaking ties so the order is
// fixed. Most lists hold one to three entries: insertion sort.
void sort_by_depth(PixelEntry* first, PixelEntry* last) {
  for (PixelEntry* a = first + (first != last); a < last; ++a) {
    const PixelEntry e = *a;
    PixelEntry* b = a;
    for (; b > first && (e.depth < b[-1].depth || (e.depth == b[-1].depth && e.face < b[-1].face)); --b)
      *b = b[-1];
    *b = e;
  }
}

// A thread's room for one batch of a tile's hits as the tests find them,
// reused from tile to tile (so it stays in cache) and frame to frame (kept
// for the thread's lifetime: made afresh each frame, its pages were faulted
// in by both threads at once, and Blunt Fin's lists took 1.17 ms instead of
// 1.09 to build on two threads), grown without being filled first. A batch
// has room for at most kBatchRoom hits, so the scratch stays small however
// many faces overlap in one tile.
constexpr uint64_t kBatchRoom = uint64_t(1) << 16;
struct HitScratch {
  std::unique_ptr<PixelEntry[]> entries;
  std::unique_ptr<uint16_t[]> pixels;
  size_t capacity = 0;
  void reserve(size_t n) {
    if (n <= capacity) return;
    capacity = std::max(n, 2 * capacity);
    entries.reset(new PixelEntry[capacity]);
    pixels.reset(new uint16_t[capacity]);
  }
};

// The entry array and what the tiles have claimed of it: a tile claims its
// range once it knows its hits, so nothing is written beyond `capacity`.
struct EntryClaims {
  PixelEntry* entries;
  uint64_t capacity;     // entries the array has
  uint64_t max_entries;  // the caller's limit
  uint64_t taken;        // of it, what the tiles' items took (in entries)
  std::atomic<uint64_t> claimed{0};

  uint32_t claim(uint32_t n) {
    const uint64_t first = claimed.fetch_add(n);
    if (first + n > capacity) {
      if (taken + first + n > max_entries) throw PixelListsTooLarge(taken + first + n, max_entries);
      throw Error("visibility: the pixel lists have more than 2^32 entries; render a smaller image");
    }
    return uint32_t(first);
  }
};

// A tile's items cut into batches of at most kBatchRoom pixel centres: the
// items [ends[b-1], ends[b]).
void cut_batches(const simd::VisibilityTile& tile, std::vector<uint32_t>& ends) {
  ends.clear();
  uint64_t room = 0;
  for (uint32_t n = 0; n < tile.count; ++n) {
    const uint64_t centres = clipped(tile.candidates[tile.items[n]], tile.rect).centres();
    if (room + centres > kBatchRoom && n > 0) ends.push_back(n), room = 0;
    room += centres;
  }
  ends.push_back(tile.count);
}

simd::VisibilityTile batch_of(const simd::VisibilityTile& tile, uint32_t begin, uint32_t end) {
  return {tile.rect, tile.candidates, tile.items + begin, end - begin};
}

// One tile's lists: the hits in the order found, put in pixel order by a
// counting sort (which keeps the order found within a pixel), then each
// pixel's list sorted by depth. `offset` gets the tile's kTileSlots
// offsets. A tile with room for more than kBatchRoom hits is tested in
// batches twice: once to count its hits per pixel, once to place them
// (the tests are deterministic, so both passes find the same hits).
template <class TileHits, class T>
void tile_lists(const ScreenArrays<T>& sp, const simd::VisibilityTile& tile, TileHits& tile_hits,
                HitScratch& scratch, uint64_t room, EntryClaims& out, uint32_t* offset) {
  const bool batched = room > kBatchRoom;
  scratch.reserve(std::min(room, kBatchRoom) + simd::kTileHitSlack);
  uint32_t hits[simd::kTilePixels] = {}, cursor[simd::kTilePixels];
  thread_local std::vector<uint32_t> ends;
  uint32_t found = 0;
  if (!batched) {
    found = tile_hits(sp, tile, scratch.entries.get(), scratch.pixels.get());
    for (uint32_t n = 0; n < found; ++n) ++hits[scratch.pixels[n]];
  } else {
    cut_batches(tile, ends);
    uint32_t begin = 0;
    for (const uint32_t end : ends) {
      const uint32_t n = tile_hits(sp, batch_of(tile, begin, end), scratch.entries.get(), scratch.pixels.get());
      for (uint32_t k = 0; k < n; ++k) ++hits[scratch.pixels[k]];
      found += n;
      begin = end;
    }
  }
  const uint32_t first = out.claim(found);
  PixelEntry* const lists = out.entries + first;
  uint32_t at = 0;
  for (int local = 0; local < simd::kTilePixels; ++local) {
    offset[local] = first + at;
    cursor[local] = at;
    at += hits[local];
  }
  offset[simd::kTilePixels] = first + at;
  if (!batched) {
    for (uint32_t n = 0; n < found; ++n) lists[cursor[scratch.pixels[n]]++] = scratch.entries[n];
  } else {
    uint32_t begin = 0;
    for (const uint32_t end : ends) {
      const uint32_t n = tile_hits(sp, batch_of(tile, begin, end), scratch.entries.get(), scratch.pixels.get());
      for (uint32_t k = 0; k < n; ++k) lists[cursor[scratch.pixels[k]]++] = scratch.entries[k];
      begin = end;
    }
  }
  for (int local = 0; local < simd::kTilePixels; ++local)
    if (hits[local] > 1) sort_by_depth(lists + cursor[local] - hits[local], lists + cursor[local]);
}

// One pass over the tiles, in parallel, with `tile_hits` doing the
// point-in-triangle tests. The entry array has room for the most hits the
// tiles can have (added up over the tiles first), or for `max_entries` if
// that is less; each tile claims its range in it and writes its lists and
// offsets there.
template <class T, class TileHits>
void build_lists(const PreparedMesh& pm, const ScreenArrays<T>& sp, int width, int height,
                 TileHits&& tile_hits, PixelLists& lists, std::span<const uint8_t> left_out,
                 uint64_t max_entries) {
  lists.width = width;
  lists.height = height;
  front_candidates(pm, sp, width, height, left_out, lists.candidates);
  const auto& cands = lists.candidates;
  const TileBins bins = bin_to_tiles({cands.data(), cands.size()}, width, height, max_entries);
  const int tiles = bins.tiles_x * bins.tiles_y;
  auto tile_at = [&](int t) {
    return simd::VisibilityTile{simd::tile_rect(t % bins.tiles_x, t / bins.tiles_x, width, height), cands.data(),
                                bins.items.data() + bins.offset[t], bins.offset[t + 1] - bins.offset[t]};
  };
  const std::vector<uint64_t>& room_start = bins.room_start;
  // What the items took is not left for the entries.
  const uint64_t items_taken = (bins.items.size() + kItemsPerEntry - 1) / kItemsPerEntry;
  const uint64_t entries_left = max_entries == UINT64_MAX ? max_entries : max_entries - std::min(max_entries, items_taken);
  const uint64_t capacity = std::min({room_start.back(), entries_left, uint64_t(std::numeric_limits<uint32_t>::max())});
  // Not filled first: only what the tiles write is paged in.
  // (Room kept from an earlier frame is cleared first, so growing it copies
  // nothing and allocates only this frame's room.)
  lists.entries.clear();
  lists.entries.resize(capacity);
  lists.offset.clear();
  lists.offset.resize(size_t(tiles) * simd::kTileSlots);

  EntryClaims claims{lists.entries.data(), capacity, max_entries, max_entries - entries_left};
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](auto range) {
    thread_local HitScratch scratch;
    for (int t = range.begin(); t != range.end(); ++t)
      tile_lists(sp, tile_at(t), tile_hits, scratch, room_start[t + 1] - room_start[t], claims,
                 &lists.offset[size_t(t) * simd::kTileSlots]);
  });
  lists.used = claims.claimed.load();
}

}  // namespace

void build_pixel_lists(const PreparedMesh& pm, const ScreenPoints& sp, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out, uint64_t max_entries) {
  build_lists(pm, sp, width, height, scalar_tile_hits, lists, left_out, max_entries);
}

void build_pixel_lists(const PreparedMesh& pm, const ScreenPointsF& sp,
                       const simd::PacketKernels& kernels, int width, int height,
                       PixelLists& lists, std::span<const uint8_t> left_out, uint64_t max_entries) {
  const simd::ScreenF screen{sp.x.data(), sp.y.data(), sp.z.data(), sp.s.data()};
  build_lists(pm, sp, width, height,
              [&](const ScreenPointsF&, const simd::VisibilityTile& tile, PixelEntry* entries,
                  uint16_t* pixels) {
                return kernels.tile_hits(screen, tile, entries, pixels);
              },
              lists, left_out, max_entries);
}

void hand_over_lists(const PixelLists& lists, std::span<const uint8_t> marks, uint8_t take,
                     std::span<const PixelEntry> handover, PixelLists& out) {
  const int w = lists.width, h = lists.height;
  const size_t pixels = size_t(w) * h;
  auto beyond = [](const PixelEntry& e, const PixelEntry& from) {
    return e.depth > from.depth && e.face != from.face;
  };
  out.width = w;
  out.height = h;
  out.offset.assign(out.slots() + 1, 0);
  for (size_t p = 0; p < pixels; ++p) {
    if (marks[p] != take) continue;
    uint32_t n = 1;
    for (const PixelEntry& e : lists.at(int(p % w), int(p / w))) n += beyond(e, handover[p]);
    out.offset[simd::list_slot(int(p % w), int(p / w), w) + 1] = n;
  }
  std::partial_sum(out.offset.begin(), out.offset.end(), out.offset.begin());
  out.entries.resize(out.offset.back());
  out.used = out.offset.back();
  for (size_t p = 0; p < pixels; ++p) {
    if (marks[p] != take) continue;
    PixelEntry* next = &out.entries[out.offset[simd::list_slot(int(p % w), int(p / w), w)]];
    *next++ = handover[p];
    for (const PixelEntry& e : lists.at(int(p % w), int(p / w)))
      if (beyond(e, handover[p])) *next++ = e;
  }
}

}  // namespace tetcast
