// The public entry points: prepare (Prep.I) and render (Prep.II,
// visibility, ray casting), each stage timed.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <new>
#include <numeric>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "memory/memory_limit.hpp"
#include "render/ray_params.hpp"
#include "scene/prepared_mesh.hpp"
#include "simd/packet_kernels.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "traversal/packet_walk.hpp"
#include "traversal/walk.hpp"
#include "traversal/world_walk.hpp"
#include "view/near_zone.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// One arena per calling thread and thread count, kept for the thread's
// lifetime: oneTBB (2021.8) does not give back all of an arena's memory when
// it is destroyed, so an arena per render grew a long-running program by
// about 7 KiB a render (tests/test_stress.cpp).
tbb::task_arena& make_arena(int threads) {
  if (threads < 0) throw Error("thread count must be 0 (all cores) or positive");
  const int concurrency = threads == 0 ? tbb::info::default_concurrency() : threads;
  thread_local std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::unique_ptr<tbb::task_arena>& arena = arenas[concurrency];
  if (!arena) arena = std::make_unique<tbb::task_arena>(concurrency);
  return *arena;
}

template <class T, class A>
uint64_t vector_bytes(const std::vector<T, A>& v) {
  return v.capacity() * sizeof(T);
}

// RenderOptions::cancel, polled between tiles.
bool cancelled(const RenderOptions& o) { return o.cancel && o.cancel->load(std::memory_order_relaxed); }

// Per-tile counters, summed in tile order after the parallel loop.
struct TileCounts {
  uint64_t active = 0, samples = 0, degenerate = 0, fallback = 0, lost = 0, overlapped = 0;
  uint64_t lane_steps = 0;  // packet path: steps x lanes
};

void add_counts(const std::vector<TileCounts>& counts, RenderStats& stats) {
  for (const TileCounts& c : counts) {
    stats.active_pixels += c.active;
    stats.samples += c.samples;
    stats.degenerate_pixels += c.degenerate;
    stats.fallback_pixels += c.fallback;
    stats.lost_pixels += c.lost;
    stats.overlapping_pixels += c.overlapped;
  }
}

}  // namespace

// The paper's last resort: a pixel whose ray could not be followed takes
// the mean of its 8 neighbours that could (premultiplied, so colour and
// opacity average consistently). Lost pixels are rare enough that this
// runs serially after the parallel loop.
void fill_lost_pixels(Image& image, const std::vector<uint8_t>& lost) {
  const int w = image.width, h = image.height;
  std::vector<float> filled = image.rgba;
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      if (!lost[size_t(j) * w + i]) continue;
      double sum[4] = {0, 0, 0, 0};
      int n = 0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          int x = i + di, y = j + dj;
          if ((di == 0 && dj == 0) || x < 0 || y < 0 || x >= w || y >= h || lost[size_t(y) * w + x])
            continue;
          for (int k = 0; k < 4; ++k) sum[k] += image.pixel(x, y)[k];
          ++n;
        }
      if (n == 0) continue;
      for (int k = 0; k < 4; ++k) filled[4 * (size_t(j) * w + i) + k] = float(sum[k] / n);
    }
  image.rgba.swap(filled);
}

RayParams ray_params(const RenderOptions& options) {
  return {&options.transfer, options.integrator, 1 / options.unit_distance, options.max_alpha};
}

namespace {

// Premultiplied colour over the background, clamped, into the image. In
// float, as the image is: a tile's row at a time, so the loop vectorises.
struct Compositor {
  float background[4];  // premultiplied
  explicit Compositor(const glm::dvec4& bg)
      : background{float(bg.r * bg.a), float(bg.g * bg.a), float(bg.b * bg.a), float(bg.a)} {}
  void store(Image& image, int i, int j, double r, double g, double b, double a) const {
    const float rgba[4] = {float(r), float(g), float(b), float(a)};
    store_row(image, i, j, rgba, 1);
  }
  // n pixels from (i, j) rightwards, rgba four floats each.
  void store_row(Image& image, int i, int j, const float* rgba, int n) const {
    using Float4 = float __attribute__((vector_size(16)));
    Float4 bg;
    std::memcpy(&bg, background, sizeof bg);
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
};

struct TileGrid {
  int width, height, tiles_x, tiles_y;
  TileGrid(int w, int h)
      : width(w), height(h), tiles_x(simd::tiles_across(w)), tiles_y(simd::tiles_across(h)) {}
  int count() const { return tiles_x * tiles_y; }
  simd::TileRect rect(int t) const { return simd::tile_rect(t % tiles_x, t / tiles_x, width, height); }
};

// The scalar range mapped to [0,255]: the data's, or the options'.
struct ScalarRange {
  double lo, hi;
};
ScalarRange scalar_range(const PreparedMesh& pm, const RenderOptions& opt) {
  if (opt.scalar_range) return {opt.scalar_range->first, opt.scalar_range->second};
  return {pm.scalar_min, pm.scalar_max};
}

// Where each pixel's ray ends, in screen Z: the far plane, or the opaque
// geometry of options.depth_limit where that is nearer. Empty: nowhere.
struct RayEnds {
  std::vector<double> z;       // per pixel, or empty: `everywhere` for all
  std::vector<float> z_float;  // for the packet kernels
  double everywhere = std::numeric_limits<double>::infinity();
  double at(size_t p) const { return z.empty() ? everywhere : z[p]; }
  uint64_t bytes() const { return vector_bytes(z) + vector_bytes(z_float); }
};

RayEnds ray_ends(const ViewFrame& f, const RenderOptions& o) {
  RayEnds ends;
  const size_t pixels = size_t(f.width) * f.height;
  ends.everywhere = f.far_z;
  if (o.depth_limit.empty()) return ends;
  if (!o.depth_limit.empty() && o.depth_limit.size() != pixels)
    throw Error("depth limit: " + std::to_string(o.depth_limit.size()) + " values for an image of " +
                std::to_string(pixels) + " pixels");
  ends.z.resize(pixels);
  ends.z_float.resize(pixels);
  tbb::parallel_for(0, f.height, [&](int j) {
    for (int i = 0; i < f.width; ++i) {
      const size_t p = size_t(j) * f.width + i;
      double z = f.far_z;
      if (!o.depth_limit.empty()) {
        const float d = o.depth_limit[p];
        // A z-buffer holds [0, 1]; anything else (NaN too) ends nothing.
        if (d >= 0 && d < 1) z = std::min(z, f.z_of_window_depth(i + 0.5, j + 0.5, d));
      }
      ends.z[p] = z;
      ends.z_float[p] = float(std::clamp(z, -1e30, 1e30));
    }
  });
  return ends;
}

// Prep.II and visibility of one frame: float screen points for the packet
// kernels, double for the scalar path (kernels null). The near zone's
// boundary faces are left out of the lists.
template <class T>
struct FrameData {
  ScreenArrays<T> screen;
  PixelLists lists;
  // What this frame's data takes (RenderStats::frame_bytes)...
  uint64_t bytes() const {
    return sizeof(T) * (screen.x.size() * 4 + screen.rows.size() + screen.cell_s.size()) + lists.bytes();
  }
  // ...and the room its arrays hold (FrameBuffers::bytes).
  uint64_t room() const {
    return vector_bytes(screen.x) * 4 + vector_bytes(screen.rows) + vector_bytes(screen.cell_s) + lists.room();
  }
};

template <class T>
void prepare_frame(const PreparedMesh& pm, const ViewFrame& frame, const ScalarRange& range,
                   const simd::PacketKernels* kernels, const NearZone& zone, FrameData<T>& out,
                   RenderStats* timing = nullptr) {
  auto t = Clock::now();
  transform_points(pm.mesh, frame, range.lo, range.hi, out.screen);
  if (timing) timing->prep2_s = seconds_since(t);
  t = Clock::now();
  if constexpr (std::is_same_v<T, float>)
    build_pixel_lists(pm, out.screen, *kernels, frame.width, frame.height, out.lists, zone.before_near);
  else
    build_pixel_lists(pm, out.screen, frame.width, frame.height, out.lists, zone.before_near);
  if (timing) timing->visibility_s = seconds_since(t);
}

// The per-pixel facts of one ray for the scalar walks.
RayDepth ray_depth(const ViewFrame& f, const RayEnds& ends, const RenderOptions& o, int i, int j) {
  RayDepth d;
  d.perspective = f.perspective;
  if (f.perspective) d.k = f.ray_scale(i + 0.5, j + 0.5);
  d.z_end = ends.at(size_t(j) * f.width + i);
  if (o.depth_opacity) d.depth_opacity = *o.depth_opacity;
  return d;
}

// Pixels whose ray was lost, filled from their neighbours once every walk
// of the frame has stored its pixels: a neighbour may be one that a later
// walk casts (the scalar redo, the near zone's).
struct LostPixels {
  std::vector<uint8_t> mask;  // empty: none
  void add(const std::vector<uint8_t>& lost) {
    if (mask.empty()) mask.assign(lost.size(), 0);
    for (size_t p = 0; p < lost.size(); ++p) mask[p] |= lost[p];
  }
};

// The output depth: screen Z of the opacity threshold, or infinity (never).
struct DepthOut {
  std::vector<double> z;  // empty: not wanted
  void set(size_t p, double value) {
    if (!z.empty()) z[p] = value;
  }
};

// The scalar reference: one ray at a time, in double precision. Casts the
// pixels for which `wanted(i, j)` holds, in parallel over tiles, adds their
// counts to the statistics and marks the rays it lost.
template <class Wanted>
void cast_scalar(const PreparedMesh& pm, const ScreenPoints& sp, const PixelLists& lists,
                 const RenderOptions& opt, const ViewFrame& frame, const RayEnds& ends,
                 Wanted&& wanted, Image& image, RenderStats& stats, DepthOut& depth,
                 LostPixels& lost_pixels) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> lost(size_t(lists.width) * lists.height, 0);
  const RayParams params = ray_params(opt);
  const Compositor compositor(opt.background);
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](auto range) {
    for (int t = range.begin(); t != range.end() && !cancelled(opt); ++t) {
      TileCounts& c = counts[t];
      const simd::TileRect r = grid.rect(t);
      for (int j = r.y0; j < r.y1; ++j)
        for (int i = r.x0; i < r.x1; ++i) {
          if (!wanted(i, j)) continue;
          auto entries = lists.at(i, j);
          RayColor col;
          depth.set(size_t(j) * lists.width + i, std::numeric_limits<double>::infinity());
          if (!entries.empty()) {
            RayOutcome o = cast_ray(pm, sp, i + 0.5, j + 0.5, entries, params,
                                    ray_depth(frame, ends, opt, i, j));
            depth.set(size_t(j) * lists.width + i, o.depth_z);
            col = o.color;
            ++c.active;
            c.samples += o.samples;
            c.degenerate += o.degenerate;
            c.fallback += o.fallback;
            c.overlapped += o.overlapped;
            lost[size_t(j) * lists.width + i] = o.lost;
            c.lost += o.lost;
          }
          compositor.store(image, i, j, col.r, col.g, col.b, col.a);
        }
    }
  });
  const uint64_t lost_before = stats.lost_pixels;
  add_counts(counts, stats);
  if (stats.lost_pixels > lost_before) lost_pixels.add(lost);
}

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

// The packet path: tiles walked by the kernels, lanes refilled within the
// tile. Rays a kernel flags are redone afterwards on the scalar path (in
// double precision, with its fallback), which is also what they count as.
void cast_packets(const PreparedMesh& pm, const ScreenPointsF& sp, const PixelLists& lists,
                  const simd::PacketKernels& kernels, const RenderOptions& opt,
                  const ViewFrame& frame, const ScalarRange& range, const NearZone& zone,
                  const RayEnds& ends, Image& image, RenderStats& stats, DepthOut& depth,
                  LostPixels& lost_pixels) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> redo(size_t(grid.width) * grid.height, 0);
  const WalkFrame walk_frame{&frame, ends.z_float.empty() ? nullptr : ends.z_float.data(),
                             zone.pixel.empty() ? nullptr : zone.pixel.data(), ends.everywhere,
                             opt.depth_opacity};
  const RayParams params = ray_params(opt);
  const PacketWalk walk(pm, sp, lists, params, walk_frame);
  const Compositor compositor(opt.background);
  // Taken out of their vectors once (not zone.pixel and DepthOut::set in
  // the pixel loop): its byte stores may alias the vectors' pointers, so
  // GCC reloaded them for every pixel.
  const uint8_t* zone_pixel = zone.pixel.empty() ? nullptr : zone.pixel.data();
  double* depth_out = depth.z.empty() ? nullptr : depth.z.data();
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](auto range) {
    float rgba[4 * simd::kTilePixels];
    uint8_t flags[simd::kTilePixels];
    float tile_depth[simd::kTilePixels];
    for (int t = range.begin(); t != range.end() && !cancelled(opt); ++t) {
      const simd::TileRect r = grid.rect(t);
      simd::WalkTileOutput out{rgba, flags, 0, 0, depth.z.empty() ? nullptr : tile_depth};
      kernels.walk_tile(walk.inputs(), r, out);
      TileCounts& c = counts[t];
      c.samples = out.samples;
      c.lane_steps = out.lane_steps;
      for (int j = r.y0; j < r.y1; ++j) {
        // Every pixel of the row: those redone or on the near zone's walk
        // are stored again by that walk.
        compositor.store_row(image, r.x0, j, &rgba[4 * (j - r.y0) * kTileSize], r.x1 - r.x0);
        const bool any_redo = count_flags(&flags[(j - r.y0) * kTileSize], r.x1 - r.x0, c);
        if (!any_redo && !depth_out) continue;
        for (int i = r.x0; i < r.x1; ++i) {
          const int local = (j - r.y0) * kTileSize + (i - r.x0);
          if (flags[local] & simd::kPixelRedo) {
            redo[size_t(j) * grid.width + i] = 1;
            continue;
          }
          if (zone_pixel && zone_pixel[size_t(j) * grid.width + i]) continue;
          if (depth_out) depth_out[size_t(j) * grid.width + i] = tile_depth[local];
        }
      }
    }
  });
  uint64_t steps = 0;
  for (const TileCounts& c : counts) steps += c.lane_steps;
  add_counts(counts, stats);
  stats.lane_use = steps ? double(stats.samples) / double(steps) : 1;
  stats.redone_pixels = uint64_t(std::count(redo.begin(), redo.end(), 1));
  if (stats.redone_pixels) {
    // The reference path from the start: double screen points and their
    // own pixel lists (the float lists can disagree exactly where the
    // packet walk gave up).
    FrameData<double> redo_frame;
    prepare_frame(pm, frame, range, nullptr, zone, redo_frame);
    auto wanted = [&](int i, int j) { return redo[size_t(j) * grid.width + i] != 0; };
    cast_scalar(pm, redo_frame.screen, redo_frame.lists, opt, frame, ends, wanted, image, stats, depth,
                lost_pixels);
  }
}

WorldRayInputs world_inputs(const PreparedMesh& pm, const ViewFrame& frame, const NearZone& zone,
                            const ScreenPoints& screen, const ScalarRange& range) {
  return {&pm, &frame, &zone, &screen, range.lo, range.hi > range.lo ? 255 / (range.hi - range.lo) : 0};
}

// Near-zone rays for which wanted(p) holds, whole on the near zone's walk,
// in parallel over rows.
template <class Wanted>
void cast_near_zone(const PreparedMesh& pm, const ViewFrame& frame, const NearZone& zone,
                    const ScreenPoints& screen, const PixelLists& lists, const RenderOptions& opt,
                    const ScalarRange& range, const RayEnds& ends, Wanted&& wanted, Image& image,
                    RenderStats& stats, DepthOut& depth, LostPixels& lost_pixels) {
  const int w = frame.width, h = frame.height;
  const WorldRayInputs in = world_inputs(pm, frame, zone, screen, range);
  const RayParams params = ray_params(opt);
  const Compositor compositor(opt.background);
  std::vector<TileCounts> counts(h);
  std::vector<uint8_t> lost(size_t(w) * h, 0);
  tbb::parallel_for(0, h, [&](int j) {
    if (cancelled(opt)) return;
    TileCounts& c = counts[j];
    for (int i = 0; i < w; ++i) {
      const size_t p = size_t(j) * w + i;
      if (!wanted(p)) continue;
      RayOutcome o = cast_world_ray(in, i, j, lists.at(i, j), params, ray_depth(frame, ends, opt, i, j));
      c.active += o.samples > 0;
      c.samples += o.samples;
      c.fallback += o.fallback;
      c.lost += o.lost;
      c.overlapped += o.overlapped;
      lost[p] = o.lost;
      compositor.store(image, i, j, o.color.r, o.color.g, o.color.b, o.color.a);
      depth.set(p, o.depth_z);
    }
  });
  const uint64_t lost_before = stats.lost_pixels;
  add_counts(counts, stats);
  stats.near_zone_pixels = uint64_t(std::count(zone.pixel.begin(), zone.pixel.end(), 1));
  if (stats.lost_pixels > lost_before) lost_pixels.add(lost);
}

// The near zone on the packet path: each ray's start (in near tets) on
// the world-space walk, the rest by the kernels from the hand-over entry
// and the pixel list beyond it; rays the kernels hand back (a near tet
// ahead) and rays that meet a cut boundary face later are cast whole on
// the near zone's walk.
void cast_near_zone_packets(const PreparedMesh& pm, const ViewFrame& frame, const NearZone& zone,
                            const ScreenPoints& screen, const ScreenPointsF& screen_f,
                            const PixelLists& lists, const simd::PacketKernels& kernels,
                            const RenderOptions& opt, const ScalarRange& range, const RayEnds& ends,
                            Image& image, RenderStats& stats, DepthOut& depth, LostPixels& lost_pixels) {
  const int w = frame.width, h = frame.height;
  const size_t pixels = size_t(w) * h;
  const WorldRayInputs in = world_inputs(pm, frame, zone, screen, range);
  const RayParams params = ray_params(opt);
  const Compositor compositor(opt.background);
  // 0: not here, 1: the kernels go on, 2: cast whole on the near zone's walk.
  std::vector<uint8_t> mode(pixels, 0);
  std::vector<PixelEntry> handover(pixels);
  std::vector<float> initial(4 * pixels, 0.0f);
  std::vector<uint32_t> start_samples(pixels, 0);
  std::vector<uint8_t> start_overlapped(pixels, 0);
  std::vector<TileCounts> counts(h);
  tbb::parallel_for(0, h, [&](int j) {
    for (int i = 0; i < w; ++i) {
      const size_t p = size_t(j) * w + i;
      if (!zone.pixel[p]) continue;
      const RayStart r = start_world_ray(in, i, j, lists.at(i, j), params, ray_depth(frame, ends, opt, i, j));
      if (r.kind == RayStart::whole) {
        mode[p] = 2;
        continue;
      }
      const RayColor& c = r.outcome.color;
      if (r.kind == RayStart::done) {
        counts[j].overlapped += r.outcome.overlapped;
        counts[j].samples += r.outcome.samples;
        counts[j].active += r.outcome.samples > 0;
        compositor.store(image, i, j, c.r, c.g, c.b, c.a);
        depth.set(p, r.outcome.depth_z);
        continue;
      }
      mode[p] = 1;
      handover[p] = r.entry;
      start_samples[p] = uint32_t(r.outcome.samples);
      start_overlapped[p] = r.outcome.overlapped;
      const float rgba[4] = {float(c.r), float(c.g), float(c.b), float(c.a)};
      std::copy(rgba, rgba + 4, &initial[4 * p]);
    }
  });
  // The kernels' lists: the hand-over, then the pixel's entries beyond it.
  auto beyond = [](const PixelEntry& e, const PixelEntry& from) {
    return e.depth > from.depth && e.face != from.face;
  };
  PixelLists rest;
  rest.width = w;
  rest.height = h;
  rest.offset.assign(rest.slots() + 1, 0);
  for (size_t p = 0; p < pixels; ++p) {
    if (mode[p] != 1) continue;
    uint32_t n = 1;
    for (const PixelEntry& e : lists.at(int(p % w), int(p / w))) n += beyond(e, handover[p]);
    rest.offset[simd::list_slot(int(p % w), int(p / w), w) + 1] = n;
  }
  std::partial_sum(rest.offset.begin(), rest.offset.end(), rest.offset.begin());
  rest.entries.resize(rest.offset.back());
  rest.used = rest.offset.back();
  std::vector<uint8_t> skip(pixels, 1);
  for (size_t p = 0; p < pixels; ++p) {
    if (mode[p] != 1) continue;
    skip[p] = 0;
    PixelEntry* out = &rest.entries[rest.offset[simd::list_slot(int(p % w), int(p / w), w)]];
    *out++ = handover[p];
    for (const PixelEntry& e : lists.at(int(p % w), int(p / w)))
      if (beyond(e, handover[p])) *out++ = e;
  }
  const size_t tets = pm.mesh.tet_count();
  std::vector<uint32_t> near_tets((tets + 31) / 32, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, near_tets.size(), 1024), [&](auto r) {
    for (size_t word = r.begin(); word != r.end(); ++word)
      for (size_t t = 32 * word; t < std::min(tets, 32 * word + 32); ++t)
        if (zone.near_tet(&pm.mesh.tets[4 * t])) near_tets[word] |= 1u << (t % 32);
  });

  const WalkFrame walk_frame{&frame, ends.z_float.empty() ? nullptr : ends.z_float.data(), skip.data(),
                             ends.everywhere, opt.depth_opacity};
  PacketWalk walk(pm, screen_f, rest, params, walk_frame);
  simd::WalkInputs inputs = walk.inputs();
  inputs.initial_rgba = initial.data();
  inputs.near_tets = near_tets.data();
  const TileGrid grid(w, h);
  std::vector<TileCounts> tile_counts(grid.count());
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](auto range) {
    float rgba[4 * simd::kTilePixels];
    uint8_t flags[simd::kTilePixels];
    float tile_depth[simd::kTilePixels];
    for (int t = range.begin(); t != range.end() && !cancelled(opt); ++t) {
      const simd::TileRect r = grid.rect(t);
      simd::WalkTileOutput out{rgba, flags, 0, 0, depth.z.empty() ? nullptr : tile_depth};
      kernels.walk_tile(inputs, r, out);
      tile_counts[t].samples = out.samples;
      for (int j = r.y0; j < r.y1; ++j)
        for (int i = r.x0; i < r.x1; ++i) {
          const size_t p = size_t(j) * w + i;
          const int local = (j - r.y0) * kTileSize + (i - r.x0);
          if (mode[p] != 1) continue;
          if (flags[local] & simd::kPixelRedo) {
            mode[p] = 2;
            continue;
          }
          tile_counts[t].degenerate += (flags[local] & simd::kPixelDegenerate) != 0;
          tile_counts[t].overlapped += (flags[local] & simd::kPixelOverlap) != 0 || start_overlapped[p];
          tile_counts[t].samples += start_samples[p];
          ++tile_counts[t].active;
          const float* c = &rgba[4 * local];
          compositor.store(image, i, j, c[0], c[1], c[2], c[3]);
          depth.set(p, tile_depth[local]);
        }
    }
  });
  add_counts(counts, stats);
  add_counts(tile_counts, stats);
  // Rays the kernels handed back count once, when cast whole.
  cast_near_zone(pm, frame, zone, screen, lists, opt, range, ends, [&](size_t p) { return mode[p] == 2; }, image,
                 stats, depth, lost_pixels);
}

// Screen Z of the output depth to window depth, 1 where never reached.
std::vector<float> window_depths(const ViewFrame& f, const DepthOut& depth) {
  std::vector<float> out(depth.z.size(), 1.0f);
  tbb::parallel_for(0, f.height, [&](int j) {
    for (int i = 0; i < f.width; ++i) {
      const size_t p = size_t(j) * f.width + i;
      const double z = depth.z[p];
      if (std::isfinite(z)) out[p] = float(std::clamp(f.window_depth(i + 0.5, j + 0.5, z), 0.0, 1.0));
    }
  });
  return out;
}

simd::Isa kernel_isa(Isa isa) {
  switch (isa) {
    case Isa::sse4: return simd::Isa::sse4;
    case Isa::avx2: return simd::Isa::avx2;
    case Isa::avx512: return simd::Isa::avx512;
    case Isa::automatic: return simd::best_isa();
    default: return simd::Isa::scalar;
  }
}

// The kernels to use, or null for the scalar path. The packet walk's
// gathers take 32-bit signed indices, so larger meshes use the scalar path.
const simd::PacketKernels* packet_kernels_for(Isa isa, const PreparedMesh& pm) {
  if (!isa_supported(isa))
    throw Error(std::string("instruction set ") + isa_name(isa) + " is not supported by this CPU");
  if (pm.mesh.tet_count() >= (uint64_t(1) << 29) || pm.mesh.point_count() >= (uint64_t(1) << 31)) {
    if (isa == Isa::automatic || isa == Isa::scalar) return nullptr;
    throw Error(std::string("instruction set ") + isa_name(isa) +
                ": the packet kernels take at most 2^29 tets; use scalar or auto");
  }
  return simd::packet_kernels(kernel_isa(isa));
}

void check_options(const RenderOptions& o) {
  if (!(o.unit_distance > 0) || !std::isfinite(o.unit_distance))
    throw Error("unit distance must be positive");
  if (!(o.max_alpha > 0 && o.max_alpha <= 1)) throw Error("max alpha must be in (0, 1]");
  for (int k = 0; k < 4; ++k)
    if (!(o.background[k] >= 0 && o.background[k] <= 1))
      throw Error("background components must be in [0, 1]");
  if (o.depth_opacity && !(*o.depth_opacity >= 0 && *o.depth_opacity <= 1))
    throw Error("depth opacity must be in [0, 1]");
  if (o.scalar_range && !(o.scalar_range->first < o.scalar_range->second))
    throw Error("scalar range must have LO < HI");
}

}  // namespace

bool isa_supported(Isa isa) {
  return isa == Isa::automatic || isa == Isa::scalar || simd::cpu_supports(kernel_isa(isa));
}

Isa best_isa() {
  switch (simd::best_isa()) {
    case simd::Isa::avx512: return Isa::avx512;
    case simd::Isa::avx2: return Isa::avx2;
    case simd::Isa::sse4: return Isa::sse4;
    default: return Isa::scalar;
  }
}

const char* isa_name(Isa isa) {
  return isa == Isa::automatic ? "auto" : simd::isa_name(kernel_isa(isa));
}

std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, int threads) {
  auto t0 = Clock::now();
  validate_mesh(mesh);
  auto pm = std::make_shared<PreparedMesh>();
  pm->bounds = mesh_bounds(mesh);
  // Cell data rendered exactly spans the range of its cells' values.
  const std::vector<double>& scalar = mesh.cell_scalar.empty() ? mesh.scalar : mesh.cell_scalar;
  // NaN (no value: those tets are not rendered) is left out.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : scalar)
    if (!std::isnan(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (lo <= hi) {
    pm->scalar_min = lo;
    pm->scalar_max = hi;
  }
  pm->mesh = std::move(mesh);
  // The source cells only name cells in messages about cell data: for point
  // data they are dead weight in every later stage.
  if (pm->mesh.cell_scalar.empty()) pm->mesh.tet_cell = {};
  make_arena(threads).execute([&] {
    pm->connectivity = build_connectivity(pm->mesh);
    if (pm->mesh.tet_count() >= kCurveOrderTets) order_along_curve(pm->mesh, pm->connectivity);
  });
  // Tets given as they are (no cells to split) leave the mean cell size to
  // Prep.I, whose orientation pass has every tet's volume anyway.
  MeshOrigin& origin = pm->mesh.origin;
  if (origin.mean_cell_size == 0 && origin.cells > origin.skipped_cells)
    origin.mean_cell_size = std::cbrt(pm->connectivity.input_volume / double(origin.cells - origin.skipped_cells));
  pm->prep1_seconds = seconds_since(t0);
  return pm;
}

double prepare_seconds(const PreparedMesh& pm) { return pm.prep1_seconds; }

MeshInfo mesh_info(const PreparedMesh& pm) {
  const Connectivity& c = pm.connectivity;
  MeshInfo info;
  info.points = pm.mesh.point_count();
  info.tets = c.input_tets;
  info.triangles = c.triangles;
  info.boundary_triangles = c.input_boundary;
  info.render_tets = pm.mesh.tet_count();
  info.render_boundary_triangles = c.boundary_faces.size();
  info.components = c.components;
  info.dropped_degenerate = c.dropped_degenerate;
  info.dropped_no_value = c.dropped_no_value;
  info.folded_faces = c.folded_faces;
  info.reoriented = c.reoriented;
  info.bounds = pm.bounds;
  info.scalar_min = pm.scalar_min;
  info.scalar_max = pm.scalar_max;
  info.memory_bytes = vector_bytes(pm.mesh.x) + vector_bytes(pm.mesh.y) + vector_bytes(pm.mesh.z) +
                      vector_bytes(pm.mesh.scalar) + vector_bytes(pm.mesh.tets) +
                      vector_bytes(pm.mesh.cell_scalar) + vector_bytes(pm.mesh.tet_cell) +
                      vector_bytes(c.links) + vector_bytes(c.boundary_faces) +
                      vector_bytes(c.boundary_points);
  info.warnings = c.warnings;
  return info;
}

// One frame's arrays for each path, and whether a render is using them.
struct FrameBuffers::Arrays {
  FrameData<float> packets;
  FrameData<double> scalar;
  std::atomic<bool> busy{false};
  uint64_t room() const { return packets.room() + scalar.room(); }
};

FrameBuffers::FrameBuffers() : arrays_(std::make_unique<Arrays>()) {}
FrameBuffers::~FrameBuffers() = default;
FrameBuffers::FrameBuffers(FrameBuffers&&) noexcept = default;
FrameBuffers& FrameBuffers::operator=(FrameBuffers&&) noexcept = default;

namespace {

// The arrays for one user at a time: `arrays` is null where there are none
// or another holds them.
struct ArraysClaim {
  FrameBuffers::Arrays* arrays;
  explicit ArraysClaim(FrameBuffers::Arrays* a) : arrays(a && !a->busy.exchange(true) ? a : nullptr) {}
  ~ArraysClaim() {
    if (arrays) arrays->busy = false;
  }
  ArraysClaim(const ArraysClaim&) = delete;
  ArraysClaim& operator=(const ArraysClaim&) = delete;
};

}  // namespace

uint64_t FrameBuffers::bytes() const {
  const ArraysClaim claim(arrays_.get());
  return claim.arrays ? claim.arrays->room() : 0;
}

bool FrameBuffers::release() {
  const ArraysClaim claim(arrays_.get());
  if (!claim.arrays) return false;
  claim.arrays->packets = {};
  claim.arrays->scalar = {};
  return true;
}

uint64_t frame_bytes(const PreparedMesh& pm, const RenderOptions& opt) {
  check_options(opt);
  const ViewFrame frame = make_view_frame(opt.camera, pm.bounds);
  const simd::PacketKernels* kernels = packet_kernels_for(opt.isa, pm);
  uint64_t bytes = 0;
  make_arena(opt.threads).execute([&] {
    const NearZone zone = build_near_zone(pm, frame);
    auto measure = [&](auto& data) {
      prepare_frame(pm, frame, scalar_range(pm, opt), kernels, zone, data);
      bytes = data.bytes() + zone.bytes() + ray_ends(frame, opt).bytes();
    };
    if (kernels) {
      FrameData<float> data;
      measure(data);
    } else {
      FrameData<double> data;
      measure(data);
    }
  });
  return bytes;
}

namespace {

// The frame's memory, estimated before anything is allocated: the image
// (and output depth), the list offsets (one per slot) with about one entry
// per pixel (the room the lists leave unused is never paged in), and the
// projected points with their scalars.
void check_frame_memory(const PreparedMesh& pm, const RenderOptions& opt) {
  const uint64_t pixels = uint64_t(std::max(opt.camera.width, 0)) * uint64_t(std::max(opt.camera.height, 0));
  // (+1: binning's cursors and rooms, at most 16 blocks x 12 bytes per
  // 256-pixel tile)
  const uint64_t per_pixel = 16 + sizeof(PixelEntry) + 1 + (opt.depth_opacity ? 4 : 0);
  // The offsets are per list slot: whole tiles.
  auto whole_tiles = [](int n) { return (uint64_t(std::max(n, 0)) + kTileSize - 1) / kTileSize * kTileSize; };
  const uint64_t slots = whole_tiles(opt.camera.width) * whole_tiles(opt.camera.height) / simd::kTilePixels * simd::kTileSlots;
  const uint64_t points = pm.mesh.point_count();
  const uint64_t estimate = (pixels > UINT64_MAX / 64 ? UINT64_MAX : pixels * per_pixel + slots * 4) + points * 4 * sizeof(double);
  memory::require("render", estimate,
                  "a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                      " image, its pixel lists and " + std::to_string(points) + " projected points",
                  opt.max_memory);
}

RenderResult render_frame(const PreparedMesh& pm, const RenderOptions& opt, FrameBuffers::Arrays* reuse);

}  // namespace

namespace {

RenderResult render_checked(const PreparedMesh& pm, const RenderOptions& opt, FrameBuffers::Arrays* reuse) {
  check_options(opt);
  check_frame_memory(pm, opt);
  // Nothing of the prepared mesh changes during a render: whatever it could
  // not allocate, the mesh stays as it was for the next call.
  try {
    return render_frame(pm, opt, reuse);
  } catch (const std::bad_alloc&) {
    throw Error("render: out of memory for a " + std::to_string(opt.camera.width) + " x " +
                std::to_string(opt.camera.height) + " frame");
  } catch (const std::length_error&) {
    throw Error("render: a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                " frame is larger than an array can be");
  }
}

}  // namespace

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt) { return render_checked(pm, opt, nullptr); }

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt, FrameBuffers& buffers) {
  const ArraysClaim claim(buffers.arrays_.get());
  return render_checked(pm, opt, claim.arrays);  // (in use elsewhere: null, the frame's own arrays)
}

namespace {

RenderResult render_frame(const PreparedMesh& pm, const RenderOptions& opt, FrameBuffers::Arrays* reuse) {
  auto t_total = Clock::now();
  ViewFrame frame = make_view_frame(opt.camera, pm.bounds);
  RenderResult result;
  RenderStats& st = result.stats;
  st.width = frame.width;
  st.height = frame.height;
  st.prep1_s = pm.prep1_seconds;
  Image& image = result.image;
  image.width = frame.width;
  image.height = frame.height;
  image.rgba.assign(size_t(frame.width) * frame.height * 4, 0.0f);
  const ScalarRange range = scalar_range(pm, opt);
  const simd::PacketKernels* kernels = packet_kernels_for(opt.isa, pm);
  st.isa = kernels ? kernels->name : "scalar";
  st.lanes = kernels ? kernels->lanes : 1;
  DepthOut depth;
  if (opt.depth_opacity) depth.z.assign(size_t(frame.width) * frame.height, std::numeric_limits<double>::infinity());
  LostPixels lost;
  make_arena(opt.threads).execute([&] {
    // Prep.II (with the near zone and the rays' ends) and visibility
    // (timed inside), then ray casting.
    const auto t2 = Clock::now();
    const NearZone zone = build_near_zone(pm, frame);
    const RayEnds ends = ray_ends(frame, opt);
    const double extra_prep2 = seconds_since(t2);
    auto run = [&](auto& data, auto&& cast) {
      prepare_frame(pm, frame, range, kernels, zone, data, &st);
      st.prep2_s += extra_prep2;
      const auto t = Clock::now();
      cast(data);
      if (zone.active()) {
        // The near zone's walk is in double precision: the scalar path's
        // screen points, made here for the packet path.
        if constexpr (std::is_same_v<std::decay_t<decltype(data.screen)>, ScreenPoints>) {
          cast_near_zone(pm, frame, zone, data.screen, data.lists, opt, range, ends,
                         [&](size_t p) { return zone.pixel[p] != 0; }, image, st, depth, lost);
        } else {
          ScreenPoints screen;
          transform_points(pm.mesh, frame, range.lo, range.hi, screen);
          cast_near_zone_packets(pm, frame, zone, screen, data.screen, data.lists, *kernels, opt, range, ends,
                                 image, st, depth, lost);
        }
      }
      st.raycast_s = seconds_since(t);
      st.frame_bytes = data.bytes() + zone.bytes() + ends.bytes() + vector_bytes(depth.z);
    };
    // (Arrays kept from an earlier frame are resized, not refilled: every
    // value a frame reads is written by it first.)
    FrameData<float> packets;
    FrameData<double> scalar;
    if (kernels) {
      FrameData<float>& data = reuse ? reuse->packets : packets;
      run(data, [&](const FrameData<float>& d) {
        cast_packets(pm, d.screen, d.lists, *kernels, opt, frame, range, zone, ends, image, st, depth, lost);
      });
    } else {
      FrameData<double>& data = reuse ? reuse->scalar : scalar;
      run(data, [&](const FrameData<double>& d) {
        auto wanted = [&](int i, int j) { return zone.pixel.empty() || !zone.pixel[size_t(j) * frame.width + i]; };
        cast_scalar(pm, d.screen, d.lists, opt, frame, ends, wanted, image, st, depth, lost);
      });
    }
  });
  if (cancelled(opt)) throw Error("render: cancelled");
  if (!lost.mask.empty()) fill_lost_pixels(image, lost.mask);
  if (opt.depth_opacity) result.depth = window_depths(frame, depth);
  st.total_s = seconds_since(t_total);
  return result;
}

}  // namespace

}  // namespace tetcast
