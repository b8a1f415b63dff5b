// The screen-space casts of a frame: the scalar reference path and the
// packet kernels (the near zone's are in near_zone_cast.cpp).
#include "render/cast.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "memory/memory_limit.hpp"
#include "render/execution.hpp"
#include "render/ray_params.hpp"
#include "tetcast/error.hpp"
#include "traversal/packet_walk.hpp"
#include "view/view_transform.hpp"

namespace tetcast {

ScalarRange scalar_range(const PreparedMesh& pm, const RenderOptions& opt) {
  if (opt.scalar_range) return {opt.scalar_range->first, opt.scalar_range->second};
  return {pm.scalar_min, pm.scalar_max};
}

RayEnds ray_ends(const ViewFrame& f, const RenderOptions& o) {
  RayEnds ends;
  const size_t pixels = size_t(f.width) * f.height;
  ends.everywhere = f.far_z;
  if (o.depth_limit.empty()) return ends;
  if (o.depth_limit.size() != pixels)
    throw Error("depth limit: " + std::to_string(o.depth_limit.size()) + " values for an image of " +
                std::to_string(pixels) + " pixels");
  ends.z.resize(pixels);
  ends.z_float.resize(pixels);
  tbb::parallel_for(0, f.height, [&](int j) {
    for (int i = 0; i < f.width; ++i) {
      const size_t p = size_t(j) * f.width + i;
      double z = f.far_z;
      const float d = o.depth_limit[p];
      // A z-buffer holds [0, 1]; anything else (NaN too) ends nothing.
      if (d >= 0 && d < 1) z = std::min(z, f.z_of_window_depth(i + 0.5, j + 0.5, d));
      ends.z[p] = z;
      ends.z_float[p] = float(clamp_to_float_screen(z * f.float_z_scale()));  // (the kernels' unit)
    }
  });
  return ends;
}

template <class T>
void prepare_frame(const PreparedMesh& pm, const ViewFrame& frame, const ScalarRange& range,
                   const simd::PacketKernels* kernels, const NearZone& zone, ScreenLists<T>& out,
                   uint64_t max_entries, RenderStats* timing) {
  auto t = Clock::now();
  transform_points(pm.mesh, pm.point_scalars(), pm.cell_scalars(), frame, range.lo, range.hi, out.screen);
  if (timing) timing->prep2_s = seconds_since(t);
  t = Clock::now();
  if constexpr (std::is_same_v<T, float>)
    build_pixel_lists(pm, out.screen, *kernels, frame.width, frame.height, out.lists, zone.before_near, max_entries);
  else
    build_pixel_lists(pm, out.screen, frame.width, frame.height, out.lists, zone.before_near, max_entries);
  if (timing) timing->visibility_s = seconds_since(t);
}
template void prepare_frame(const PreparedMesh&, const ViewFrame&, const ScalarRange&, const simd::PacketKernels*,
                            const NearZone&, ScreenLists<float>&, uint64_t, RenderStats*);
template void prepare_frame(const PreparedMesh&, const ViewFrame&, const ScalarRange&, const simd::PacketKernels*,
                            const NearZone&, ScreenLists<double>&, uint64_t, RenderStats*);

uint64_t frame_estimate(const PreparedMesh& pm, const RenderOptions& opt, bool entries) {
  const uint64_t pixels = uint64_t(std::max(opt.camera.width, 0)) * uint64_t(std::max(opt.camera.height, 0));
  // (+1: binning's cursors and rooms, at most 16 blocks x 12 bytes per
  // 256-pixel tile)
  const uint64_t per_pixel = 16 + (entries ? sizeof(PixelEntry) : 0) + 1 + (opt.depth_opacity ? 4 : 0);
  // The offsets are per list slot: whole tiles.
  auto whole_tiles = [](int n) { return (uint64_t(std::max(n, 0)) + kTileSize - 1) / kTileSize * kTileSize; };
  const uint64_t slots = whole_tiles(opt.camera.width) * whole_tiles(opt.camera.height) / simd::kTilePixels * simd::kTileSlots;
  const uint64_t points = pm.mesh.point_count();
  // Shading's gradients: 3 doubles per tet, and per point for smooth normals.
  const uint64_t gradients = opt.shading.active()
      ? 3 * sizeof(double) * (pm.mesh.tet_count() + (opt.shading.normals == Normals::smooth ? 2 * points : 0))
      : 0;
  return (pixels > UINT64_MAX / 64 ? UINT64_MAX : pixels * per_pixel + slots * 4) + points * 4 * sizeof(double) +
         gradients;
}

uint64_t entry_budget(const PreparedMesh& pm, const RenderOptions& opt) {
  const uint64_t limit = memory::effective_limit(opt.max_memory);
  const uint64_t rest = frame_estimate(pm, opt, false);
  return limit > rest ? (limit - rest) / sizeof(PixelEntry) : 0;
}

Compositor::Compositor(const glm::dvec4& bg)
    : background_{float(bg.r * bg.a), float(bg.g * bg.a), float(bg.b * bg.a), float(bg.a)} {}

// In float, as the image is: a tile's row at a time, so the loop vectorises.
void Compositor::store_row(Image& image, int i, int j, const float* rgba, int n) const {
  using Float4 = float __attribute__((vector_size(16)));
  Float4 bg;
  std::memcpy(&bg, background_, sizeof bg);
  float* out = &image.rgba[4 * (size_t(j) * image.width + i)];
  for (int k = 0; k < n; ++k) {
    Float4 v;
    std::memcpy(&v, rgba + 4 * k, sizeof v);
    v = v < 0 ? Float4{} : v;  // (NaN stays NaN, as with std::clamp)
    v = v > 1 ? Float4{} + 1 : v;
    v += (1 - v[3]) * bg;
    std::memcpy(out + 4 * k, &v, sizeof v);
  }
}

void LostPixels::add(const std::vector<uint8_t>& lost) {
  if (mask.empty()) mask.assign(lost.size(), 0);
  for (size_t p = 0; p < lost.size(); ++p) mask[p] |= lost[p];
}

FrameCast::FrameCast(const PreparedMesh& pm, const RenderOptions& opt, const ViewFrame& f, const RayEnds& e,
                     Image& im, RenderStats& st, DepthOut& d, LostPixels& l, progress::Meter& m, bool packets)
    : mesh(pm),
      options(opt),
      frame(f),
      ends(e),
      range(scalar_range(pm, opt)),
      iso(iso_surfaces(opt, range.lo, range.hi)),
      shading(shading_frame(pm, opt, packets)),
      params(ray_params(opt, &iso, shading.get())),
      compositor(opt.background),
      image(im),
      stats(st),
      depth(d),
      lost(l),
      meter(m) {}

RayDepth FrameCast::ray_depth(int i, int j) const {
  RayDepth d;
  d.perspective = frame.perspective;
  if (frame.perspective) d.k = frame.ray_scale(i + 0.5, j + 0.5);
  d.z_end = ends.at(size_t(j) * frame.width + i);
  if (options.depth_opacity) d.depth_opacity = *options.depth_opacity;
  if (shading) {
    const WorldRay ray = frame.ray(i + 0.5, j + 0.5);
    d.line = {ray.origin, ray.direction};
  }
  return d;
}

void FrameCast::add(const std::vector<TileCounts>& counts, const std::vector<uint8_t>& lost_mask) {
  uint64_t lost_here = 0;
  for (const TileCounts& c : counts) {
    stats.active_pixels += c.active;
    stats.samples += c.samples;
    stats.degenerate_pixels += c.degenerate;
    stats.fallback_pixels += c.fallback;
    stats.lost_pixels += c.lost;
    stats.overlapping_pixels += c.overlapped;
    lost_here += c.lost;
  }
  if (lost_here && !lost_mask.empty()) lost.add(lost_mask);
}

void cast_scalar(FrameCast& cast, const ScreenPoints& sp, const PixelLists& lists, PixelSelection wanted) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> lost(size_t(lists.width) * lists.height, 0);
  cast.for_each_tile(grid, [&](int t, const simd::TileRect& r) {
    TileCounts& c = counts[t];
    for (int j = r.y0; j < r.y1; ++j)
      for (int i = r.x0; i < r.x1; ++i) {
        const size_t p = size_t(j) * lists.width + i;
        if (!wanted(p)) continue;
        auto entries = lists.at(i, j);
        RayColor color;
        cast.depth.set(p, std::numeric_limits<double>::infinity());
        if (!entries.empty()) {
          const RayOutcome o = cast_ray(cast.mesh, sp, i + 0.5, j + 0.5, entries, cast.params, cast.ray_depth(i, j));
          cast.depth.set(p, o.depth_z);
          color = o.color;
          ++c.active;
          c.add(o);
          lost[p] = o.lost;
        }
        cast.compositor.store(cast.image, i, j, color);
      }
  });
  cast.add(counts, lost);
}

namespace {

// Adds a row of a tile's pixels to the counts, eight flags to a word (the
// near zone's pixels are not walked here: their flags are 0; the pixels
// redone are counted by the scalar path). Returns whether any is redone.
bool count_flags(const uint8_t* flags, int n, TileCounts& c) {
  static_assert(simd::kPixelActive == 1 && simd::kPixelDegenerate == 2 && simd::kPixelRedo == 4 &&
                simd::kPixelOverlap == 8);
  constexpr uint64_t kBytes = 0x0101010101010101u;  // bit 0 of each byte
  uint64_t redo = 0;
  for (int first = 0; first < n; first += 8) {
    uint64_t w = 0;
    std::memcpy(&w, flags + first, size_t(std::min(8, n - first)));
    const uint64_t kept = ~(w >> 2) & kBytes;
    redo |= w & (kBytes << 2);
    // Bytes of 0 or 1 summed by a multiply into the top byte (the build
    // has no popcount instruction).
    auto ones = [&](uint64_t bits) { return ((bits & kept) * kBytes) >> 56; };
    c.active += ones(w);
    c.degenerate += ones(w >> 1);
    c.overlapped += ones(w >> 3);
  }
  return redo != 0;
}

}  // namespace

void cast_packets(FrameCast& cast, const ScreenPointsF& sp, const PixelLists& lists,
                  const simd::PacketKernels& kernels, const NearZone& zone) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> redo(size_t(grid.width) * grid.height, 0);
  const RayEnds& ends = cast.ends;
  const WalkRays walk_frame{&cast.frame, ends.z_float.empty() ? nullptr : ends.z_float.data(),
                             zone.pixel.empty() ? nullptr : zone.pixel.data(), ends.everywhere,
                             cast.options.depth_opacity};
  const PacketWalk walk(cast.mesh, sp, lists, cast.params, walk_frame);
  // Taken out of their vectors once (not zone.pixel and DepthOut::set in
  // the pixel loop): its byte stores may alias the vectors' pointers, so
  // GCC reloaded them for every pixel.
  const uint8_t* zone_pixel = zone.pixel.empty() ? nullptr : zone.pixel.data();
  double* depth_out = cast.depth.z.empty() ? nullptr : cast.depth.z.data();
  const double z_unscale = 1 / sp.z_scale;  // the kernels' depths to screen Z (exact)
  cast.walk_packet_tiles(kernels, walk.inputs(), grid, [&](int t, const PacketTile& tile) {
    const simd::TileRect& r = tile.rect;
    TileCounts& c = counts[t];
    c.samples = tile.samples;
    c.lane_steps = tile.lane_steps;
    for (int j = r.y0; j < r.y1; ++j) {
      // Every pixel of the row: those redone or on the near zone's walk
      // are stored again by that walk.
      cast.compositor.store_row(cast.image, r.x0, j, &tile.rgba[4 * tile.local(r.x0, j)], r.x1 - r.x0);
      const bool any_redo = count_flags(&tile.flags[tile.local(r.x0, j)], r.x1 - r.x0, c);
      if (!any_redo && !depth_out) continue;
      for (int i = r.x0; i < r.x1; ++i) {
        const size_t p = size_t(j) * grid.width + i;
        const int local = tile.local(i, j);
        if (tile.flags[local] & simd::kPixelRedo) {
          redo[p] = 1;
          continue;
        }
        if (zone_pixel && zone_pixel[p]) continue;
        if (depth_out) depth_out[p] = tile.depth[local] * z_unscale;
      }
    }
  });
  uint64_t steps = 0;
  for (const TileCounts& c : counts) steps += c.lane_steps;
  cast.add(counts);
  RenderStats& stats = cast.stats;
  stats.lane_use = steps ? double(stats.samples) / double(steps) : 1;
  stats.redone_pixels = uint64_t(std::count(redo.begin(), redo.end(), 1));
  if (stats.redone_pixels) {
    // The reference path from the start: double screen points and their
    // own pixel lists (the float lists can disagree exactly where the
    // packet walk gave up).
    // (Its lists come beside the float ones: the budget is what those left.)
    ScreenLists<double> redo_frame;
    const uint64_t budget = entry_budget(cast.mesh, cast.options);
    prepare_frame(cast.mesh, cast.frame, cast.range, nullptr, zone, redo_frame,
                  budget > lists.used ? budget - lists.used : 0);
    cast_scalar(cast, redo_frame.screen, redo_frame.lists, PixelSelection{redo.data(), 1});
  }
}

}  // namespace tetcast
