// The near zone's casts (docs/design.md, "The near zone"): rays that start
// at the near plane inside the mesh, on the world-space walk alone, or on
// it until the packet kernels can take over.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "render/cast.hpp"
#include "traversal/packet_walk.hpp"
#include "traversal/world_walk.hpp"

namespace tetcast {
namespace {

// `list_z_scale`: the depths of the pixel lists the walk is given are screen
// Z times it (the float frame's lists, ScreenArrays::z_scale).
WorldRayInputs world_inputs(const FrameCast& cast, const NearZone& zone, const ScreenPoints& screen,
                            double list_z_scale) {
  return {&cast.mesh, &cast.frame, &zone, &screen, ScalarNormalisation(cast.range.lo, cast.range.hi), list_z_scale};
}

// Per pixel of the near zone on the packet path.
enum NearMode : uint8_t {
  kNotHere = 0,  // not a near-zone pixel, or done on the world-space walk
  kKernels = 1,  // the kernels go on from the hand-over entry
  kWhole = 2     // cast whole on the world-space walk
};

}  // namespace

void cast_near_zone(FrameCast& cast, const NearZone& zone, const ScreenPoints& screen, const PixelLists& lists,
                    double list_z_scale, PixelSelection wanted) {
  const int w = cast.frame.width;
  const WorldRayInputs in = world_inputs(cast, zone, screen, list_z_scale);
  const TileGrid grid(w, cast.frame.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> lost(size_t(w) * cast.frame.height, 0);
  cast.for_each_tile(grid, [&](int t, const simd::TileRect& r) {
    TileCounts& c = counts[t];
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) {
        const size_t p = size_t(j) * w + i;
        if (!wanted(p)) continue;
        const RayOutcome o = cast_world_ray(in, i, j, lists.at(i, j), cast.params, cast.ray_depth(i, j));
        c.active += o.samples > 0;
        c.add(o);
        lost[p] = o.lost;
        cast.compositor.store(cast.image, i, j, o.color);
        cast.depth.set(p, o.depth_z);
      }
  });
  cast.add(counts, lost);
  cast.stats.near_zone_pixels = uint64_t(std::count(zone.pixel.begin(), zone.pixel.end(), 1));
}

// Each ray's start (in near tets) on the world-space walk, the rest by the
// kernels from the hand-over entry and the pixel list beyond it; rays the
// kernels hand back (a near tet ahead) and rays that meet a cut boundary
// face later are cast whole on the near zone's walk.
void cast_near_zone_packets(FrameCast& cast, const NearZone& zone, const ScreenPoints& screen,
                            const ScreenPointsF& screen_f, const PixelLists& lists,
                            const simd::PacketKernels& kernels) {
  const int w = cast.frame.width, h = cast.frame.height;
  const size_t pixels = size_t(w) * h;
  // The lists are the float frame's: the near zone's walk takes and gives
  // their depths in its unit.
  const WorldRayInputs in = world_inputs(cast, zone, screen, screen_f.z_scale);
  const TileGrid grid(w, h);
  std::vector<uint8_t> mode(pixels, kNotHere);
  std::vector<PixelEntry> handover(pixels);
  std::vector<float> initial(4 * pixels, 0.0f);
  std::vector<uint32_t> start_samples(pixels, 0);
  std::vector<uint8_t> start_overlapped(pixels, 0);
  std::vector<TileCounts> start_counts(grid.count());
  cast.for_each_tile(grid, [&](int t, const simd::TileRect& r) {
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) {
        const size_t p = size_t(j) * w + i;
        if (!zone.pixel[p]) continue;
        const RayStart s = start_world_ray(in, i, j, lists.at(i, j), cast.params, cast.ray_depth(i, j));
        if (s.kind == RayStart::whole) {
          mode[p] = kWhole;
          continue;
        }
        const RayColor& c = s.outcome.color;
        if (s.kind == RayStart::done) {
          start_counts[t].overlapped += s.outcome.overlapped;
          start_counts[t].samples += s.outcome.samples;
          start_counts[t].active += s.outcome.samples > 0;
          cast.compositor.store(cast.image, i, j, c);
          cast.depth.set(p, s.outcome.depth_z);
          continue;
        }
        mode[p] = kKernels;
        handover[p] = s.entry;
        start_samples[p] = uint32_t(s.outcome.samples);
        start_overlapped[p] = s.outcome.overlapped;
        const float rgba[4] = {float(c.r), float(c.g), float(c.b), float(c.a)};
        std::copy(rgba, rgba + 4, &initial[4 * p]);
      }
  });
  PixelLists rest;
  hand_over_lists(lists, mode, kKernels, handover, rest);
  std::vector<uint8_t> skip(pixels);
  for (size_t p = 0; p < pixels; ++p) skip[p] = mode[p] != kKernels;
  const size_t tets = cast.mesh.mesh.tet_count();
  std::vector<uint32_t> near_tets((tets + 31) / 32, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, near_tets.size(), 1024), [&](auto r) {
    for (size_t word = r.begin(); word != r.end(); ++word)
      for (size_t t = 32 * word; t < std::min(tets, 32 * word + 32); ++t)
        if (zone.near_tet(&cast.mesh.mesh.tets[4 * t])) near_tets[word] |= 1u << (t % 32);
  });

  const RayEnds& ends = cast.ends;
  const WalkRays walk_frame{&cast.frame, ends.z_float.empty() ? nullptr : ends.z_float.data(), skip.data(),
                             ends.everywhere, cast.options.depth_opacity};
  const PacketWalk walk(cast.mesh, screen_f, rest, cast.params, walk_frame);
  simd::WalkInputs inputs = walk.inputs();
  inputs.initial_rgba = initial.data();
  inputs.near_tets = near_tets.data();
  std::vector<TileCounts> tile_counts(grid.count());
  cast.walk_packet_tiles(kernels, inputs, grid, [&](int t, const PacketTile& tile) {
    const simd::TileRect& r = tile.rect;
    TileCounts& c = tile_counts[t];
    c.samples = tile.samples;
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) {
        const size_t p = size_t(j) * w + i;
        const int local = tile.local(i, j);
        if (mode[p] != kKernels) continue;
        const uint8_t flags = tile.flags[local];
        if (flags & simd::kPixelRedo) {
          mode[p] = kWhole;
          continue;
        }
        c.degenerate += (flags & simd::kPixelDegenerate) != 0;
        c.overlapped += (flags & simd::kPixelOverlap) != 0 || start_overlapped[p];
        c.samples += start_samples[p];
        ++c.active;
        cast.compositor.store_row(cast.image, i, j, &tile.rgba[4 * local], 1);
        cast.depth.set(p, tile.depth[local] / screen_f.z_scale);
      }
  });
  cast.add(start_counts);
  cast.add(tile_counts);
  // Rays the kernels handed back count once, when cast whole.
  cast_near_zone(cast, zone, screen, lists, screen_f.z_scale, PixelSelection{mode.data(), kWhole});
}

}  // namespace tetcast
