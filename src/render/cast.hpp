#pragma once
// Ray casting of one frame, after Prep.II and visibility: the scalar
// reference path (double precision, one ray at a time), the packet
// kernels, and the near zone's walk for rays that start inside the mesh.
// Every cast runs over one tile loop (for_each_tile) and records its rays
// in one FrameCast.
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "integration/integrator.hpp"
#include "progress/meter.hpp"
#include "integration/shading.hpp"
#include "render/execution.hpp"
#include "scene/prepared_mesh.hpp"
#include "simd/packet_kernels.hpp"
#include "tetcast/render.hpp"
#include "traversal/walk.hpp"
#include "view/near_zone.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {

struct TileGrid {
  int width, height, tiles_x, tiles_y;
  TileGrid(int w, int h)
      : width(w), height(h), tiles_x(simd::tiles_across(w)), tiles_y(simd::tiles_across(h)) {}
  int count() const { return tiles_x * tiles_y; }
  simd::TileRect rect(int t) const { return simd::tile_rect(t % tiles_x, t / tiles_x, width, height); }
};

// Per-tile counters, summed in tile order after the tile loop.
struct TileCounts {
  uint64_t active = 0, samples = 0, degenerate = 0, fallback = 0, lost = 0, overlapped = 0;
  uint64_t lane_steps = 0;  // packet path: steps x lanes
  // A ray of a scalar walk (the screen walk or the near zone's).
  void add(const RayOutcome& o) {
    samples += o.samples;
    degenerate += o.degenerate;
    fallback += o.fallback;
    lost += o.lost;
    overlapped += o.overlapped;
  }
};

// The scalar range mapped to [0,255]: the data's, or the options'.
struct ScalarRange {
  double lo, hi;
};
ScalarRange scalar_range(const PreparedMesh& mesh, const RenderOptions& options);

// Where each pixel's ray ends, in screen Z: the far plane, or the opaque
// geometry of options.depth_limit where that is nearer. Empty: nowhere.
struct RayEnds {
  std::vector<double> z;       // per pixel, or empty: `everywhere` for all
  std::vector<float> z_float;  // for the packet kernels, in the float frame's Z (ViewFrame::unit)
  double everywhere = std::numeric_limits<double>::infinity();
  double at(size_t p) const { return z.empty() ? everywhere : z[p]; }
  uint64_t bytes() const { return vector_bytes(z) + vector_bytes(z_float); }
};
RayEnds ray_ends(const ViewFrame& frame, const RenderOptions& options);

// Prep.II and visibility of one frame, the screen points and the pixel
// lists: float screen points for the packet kernels, double for the
// scalar path.
template <class T>
struct ScreenLists {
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

// Fills `out` (kernels null: the double-precision data of the scalar path);
// the near zone's boundary faces are left out of the lists, which may have
// at most `max_entries` entries (else visibility throws
// PixelListsTooLarge). With `timing`, the two stages' times go there.
template <class T>
void prepare_frame(const PreparedMesh& mesh, const ViewFrame& frame, const ScalarRange& range,
                   const simd::PacketKernels* kernels, const NearZone& zone, ScreenLists<T>& out,
                   uint64_t max_entries, RenderStats* timing = nullptr);
extern template void prepare_frame(const PreparedMesh&, const ViewFrame&, const ScalarRange&,
                                   const simd::PacketKernels*, const NearZone&, ScreenLists<float>&, uint64_t,
                                   RenderStats*);
extern template void prepare_frame(const PreparedMesh&, const ViewFrame&, const ScalarRange&,
                                   const simd::PacketKernels*, const NearZone&, ScreenLists<double>&, uint64_t,
                                   RenderStats*);

// The frame's memory, estimated before anything is allocated: the image
// (and output depth), the list offsets (one per slot) with about one entry
// per pixel (the room the lists leave unused is never paged in), and the
// projected points with their scalars. `entries`: with the one entry per
// pixel (else without any).
uint64_t frame_estimate(const PreparedMesh& mesh, const RenderOptions& options, bool entries);

// The entries the pixel lists may have: what the memory limit leaves beside
// the rest of the frame. Visibility stops at that many (PixelListsTooLarge)
// before writing more, so the lists of a mesh whose faces overlap
// thousands of times are refused within the limit, not after it.
uint64_t entry_budget(const PreparedMesh& mesh, const RenderOptions& options);

// Premultiplied colour over the background, clamped, into the image.
class Compositor {
 public:
  explicit Compositor(const glm::dvec4& background);
  void store(Image& image, int i, int j, const RayColor& c) const {
    const float rgba[4] = {float(c.r), float(c.g), float(c.b), float(c.a)};
    store_row(image, i, j, rgba, 1);
  }
  // n pixels from (i, j) rightwards, rgba four floats each.
  void store_row(Image& image, int i, int j, const float* rgba, int n) const;

 private:
  float background_[4];  // premultiplied
};

// The output depth: screen Z of the opacity threshold, or infinity (never).
struct DepthOut {
  std::vector<double> z;  // empty: not wanted
  void set(size_t p, double value) {
    if (!z.empty()) z[p] = value;
  }
};

// Pixels whose ray was lost, filled from their neighbours once every walk
// of the frame has stored its pixels: a neighbour may be one that a later
// walk casts (the scalar redo, the near zone's).
struct LostPixels {
  std::vector<uint8_t> mask;  // empty: none
  void add(const std::vector<uint8_t>& lost);
};

// The pixels a cast takes: those whose byte in `marks` equals `mark`, or
// every pixel when `marks` is null.
struct PixelSelection {
  const uint8_t* marks = nullptr;
  uint8_t mark = 0;
  bool operator()(size_t p) const { return !marks || marks[p] == mark; }
};

// One tile's results from the packet kernels, rows kTileSize apart.
struct PacketTile {
  simd::TileRect rect;
  const float* rgba;     // premultiplied, 4 per pixel
  const uint8_t* flags;  // simd::PixelFlag bits
  const float* depth;    // screen Z, when asked for
  uint64_t samples, lane_steps;
  int local(int i, int j) const { return (j - rect.y0) * kTileSize + (i - rect.x0); }
};

// What every cast of one frame reads, and where it puts its rays.
struct FrameCast {
  // `packets`: the packet kernels cast the frame (the scalar path only
  // its redone rays).
  FrameCast(const PreparedMesh& mesh, const RenderOptions& options, const ViewFrame& frame, const RayEnds& ends,
            Image& image, RenderStats& stats, DepthOut& depth, LostPixels& lost, progress::Meter& meter,
            bool packets);
  // The per-pixel facts of one ray for the scalar walks.
  RayDepth ray_depth(int i, int j) const;
  // Counts of a cast, in tile order, with the pixels it lost.
  void add(const std::vector<TileCounts>& counts, const std::vector<uint8_t>& lost_mask = {});
  // RenderOptions::cancel, polled between tiles.
  bool cancelled() const { return options.cancel && options.cancel->load(std::memory_order_relaxed); }

  // The frame's one tile loop: body(t, rect) for every tile, in parallel,
  // until the render is cancelled. Each tile is independent and its counts
  // are summed in tile order afterwards, so nothing depends on the thread
  // count. Every tile is counted on `meter`.
  template <class Body>
  void for_each_tile(const TileGrid& grid, Body&& body) const {
    tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](const tbb::blocked_range<int>& range) {
      for (int t = range.begin(); t != range.end() && !cancelled(); ++t) {
        body(t, grid.rect(t));
        meter.add(1);
      }
    });
  }

  // The packet kernels over every tile; done(t, tile) after each tile's walk.
  template <class Done>
  void walk_packet_tiles(const simd::PacketKernels& kernels, const simd::WalkInputs& inputs, const TileGrid& grid,
                         Done&& done) const {
    const bool want_depth = !depth.z.empty();
    for_each_tile(grid, [&](int t, const simd::TileRect& r) {
      float rgba[4 * simd::kTilePixels];
      uint8_t flags[simd::kTilePixels];
      float tile_depth[simd::kTilePixels];
      simd::WalkTileOutput out{rgba, flags, 0, 0, want_depth ? tile_depth : nullptr};
      kernels.walk_tile(inputs, r, out);
      done(t, PacketTile{r, rgba, flags, tile_depth, out.samples, out.lane_steps});
    });
  }

  const PreparedMesh& mesh;
  const RenderOptions& options;
  const ViewFrame& frame;
  const RayEnds& ends;
  const ScalarRange range;
  const IsoSurfaces iso;
  const std::unique_ptr<const ShadingFrame> shading;  // null: unshaded
  const RayParams params;
  const Compositor compositor;
  Image& image;
  RenderStats& stats;
  DepthOut& depth;
  LostPixels& lost;
  // The frame's progress (RenderOptions::progress), by tiles: render_frame
  // counts those of the first cast, over every pixel; the casts after it
  // (rays redone, the near zone) are few and stay below the end.
  progress::Meter& meter;
};

// The scalar reference path for the selected pixels.
void cast_scalar(FrameCast& cast, const ScreenPoints& screen, const PixelLists& lists, PixelSelection wanted);

// The packet path: tiles walked by the kernels, lanes refilled within the
// tile. Rays a kernel flags are redone afterwards on the scalar path (in
// double precision, with its fallback), which is also what they count as.
// The near zone's pixels are left to cast_near_zone_packets.
void cast_packets(FrameCast& cast, const ScreenPointsF& screen, const PixelLists& lists,
                  const simd::PacketKernels& kernels, const NearZone& zone);

// The near zone's rays (a camera close to or inside the mesh), whole on
// the near zone's world-space walk, for the selected pixels.
// The lists' depths are screen Z times list_z_scale.
void cast_near_zone(FrameCast& cast, const NearZone& zone, const ScreenPoints& screen, const PixelLists& lists,
                    double list_z_scale, PixelSelection wanted);

// The near zone on the packet path: each ray's start on the world-space
// walk, the rest by the kernels from the hand-over entry on.
void cast_near_zone_packets(FrameCast& cast, const NearZone& zone, const ScreenPoints& screen,
                            const ScreenPointsF& screen_f, const PixelLists& lists,
                            const simd::PacketKernels& kernels);

}  // namespace tetcast
