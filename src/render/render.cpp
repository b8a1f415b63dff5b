// The public entry points: prepare (Prep.I) and render (Prep.II,
// visibility, ray casting), each stage timed.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <new>
#include <stdexcept>
#include <type_traits>

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "memory/memory_limit.hpp"
#include "render/prepared_mesh.hpp"
#include "simd/packet_kernels.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "traversal/packet_walk.hpp"
#include "traversal/walk.hpp"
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

template <class T>
uint64_t vector_bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

// Per-tile counters, summed in tile order after the parallel loop.
struct TileCounts {
  uint64_t active = 0, samples = 0, degenerate = 0, fallback = 0, lost = 0;
  uint64_t lane_steps = 0;  // packet path: steps x lanes
};

void add_counts(const std::vector<TileCounts>& counts, RenderStats& stats) {
  for (const TileCounts& c : counts) {
    stats.active_pixels += c.active;
    stats.samples += c.samples;
    stats.degenerate_pixels += c.degenerate;
    stats.fallback_pixels += c.fallback;
    stats.lost_pixels += c.lost;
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

namespace {

// Premultiplied colour over the background, clamped, into the image.
struct Compositor {
  double background[4];  // premultiplied
  explicit Compositor(const glm::dvec4& bg)
      : background{bg.r * bg.a, bg.g * bg.a, bg.b * bg.a, bg.a} {}
  void store(Image& image, int i, int j, double r, double g, double b, double a) const {
    a = std::clamp(a, 0.0, 1.0);
    const double rgb[3] = {std::clamp(r, 0.0, 1.0), std::clamp(g, 0.0, 1.0), std::clamp(b, 0.0, 1.0)};
    float* px = &image.rgba[4 * (size_t(j) * image.width + i)];
    for (int k = 0; k < 3; ++k) px[k] = float(rgb[k] + (1 - a) * background[k]);
    px[3] = float(a + (1 - a) * background[3]);
  }
};

struct TileGrid {
  int width, height, tiles_x, tiles_y;
  TileGrid(int w, int h)
      : width(w), height(h), tiles_x((w + kTileSize - 1) / kTileSize),
        tiles_y((h + kTileSize - 1) / kTileSize) {}
  int count() const { return tiles_x * tiles_y; }
  simd::TileRect rect(int t) const {
    const int x0 = (t % tiles_x) * kTileSize, y0 = (t / tiles_x) * kTileSize;
    return {x0, y0, std::min(width, x0 + kTileSize), std::min(height, y0 + kTileSize)};
  }
};

// The scalar range mapped to [0,255]: the data's, or the options'.
struct ScalarRange {
  double lo, hi;
};
ScalarRange scalar_range(const PreparedMesh& pm, const RenderOptions& opt) {
  if (opt.scalar_range) return {opt.scalar_range->first, opt.scalar_range->second};
  return {pm.scalar_min, pm.scalar_max};
}

// Prep.II and visibility of one frame: float screen points for the packet
// kernels, double for the scalar path (kernels null).
template <class T>
struct FrameData {
  ScreenArrays<T> screen;
  PixelLists lists;
  uint64_t bytes() const { return vector_bytes(screen.x) * 4 + vector_bytes(screen.cell_s) + lists.bytes(); }
};

template <class T>
void prepare_frame(const PreparedMesh& pm, const ViewFrame& frame, const ScalarRange& range,
                   const simd::PacketKernels* kernels, FrameData<T>& out,
                   RenderStats* timing = nullptr) {
  auto t = Clock::now();
  transform_points(pm.mesh, frame, range.lo, range.hi, out.screen);
  if (timing) timing->prep2_s = seconds_since(t);
  t = Clock::now();
  if constexpr (std::is_same_v<T, float>)
    build_pixel_lists(pm, out.screen, *kernels, frame.width, frame.height, out.lists);
  else
    build_pixel_lists(pm, out.screen, frame.width, frame.height, out.lists);
  if (timing) timing->visibility_s = seconds_since(t);
}

// The scalar reference: one ray at a time, in double precision. Casts the
// pixels for which `wanted(i, j)` holds, in parallel over tiles, adds their
// counts to the statistics and fills the rays it lost.
template <class Wanted>
void cast_scalar(const PreparedMesh& pm, const ScreenPoints& sp, const PixelLists& lists,
                 const RenderOptions& opt, Wanted&& wanted, Image& image, RenderStats& stats) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> lost(size_t(lists.width) * lists.height, 0);
  const RayParams params{&opt.transfer, opt.integrator, 1 / opt.unit_distance, opt.max_alpha};
  const Compositor compositor(opt.background);
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](auto range) {
    for (int t = range.begin(); t != range.end(); ++t) {
      TileCounts& c = counts[t];
      const simd::TileRect r = grid.rect(t);
      for (int j = r.y0; j < r.y1; ++j)
        for (int i = r.x0; i < r.x1; ++i) {
          if (!wanted(i, j)) continue;
          auto entries = lists.at(i, j);
          RayColor col;
          if (!entries.empty()) {
            RayOutcome o = cast_ray(pm, sp, i + 0.5, j + 0.5, entries, params);
            col = o.color;
            ++c.active;
            c.samples += o.samples;
            c.degenerate += o.degenerate;
            c.fallback += o.fallback;
            lost[size_t(j) * lists.width + i] = o.lost;
            c.lost += o.lost;
          }
          compositor.store(image, i, j, col.r, col.g, col.b, col.a);
        }
    }
  });
  const uint64_t lost_before = stats.lost_pixels;
  add_counts(counts, stats);
  if (stats.lost_pixels > lost_before) fill_lost_pixels(image, lost);
}

// The packet path: tiles walked by the kernels, lanes refilled within the
// tile. Rays a kernel flags are redone afterwards on the scalar path (in
// double precision, with its fallback), which is also what they count as.
void cast_packets(const PreparedMesh& pm, const ScreenPointsF& sp, const PixelLists& lists,
                  const simd::PacketKernels& kernels, const RenderOptions& opt,
                  const ViewFrame& frame, const ScalarRange& range, Image& image,
                  RenderStats& stats) {
  const TileGrid grid(lists.width, lists.height);
  std::vector<TileCounts> counts(grid.count());
  std::vector<uint8_t> redo(size_t(grid.width) * grid.height, 0);
  const PacketWalk walk(pm, sp, lists, opt);
  const Compositor compositor(opt.background);
  tbb::parallel_for(tbb::blocked_range<int>(0, grid.count(), 1), [&](auto range) {
    float rgba[4 * simd::kTilePixels];
    uint8_t flags[simd::kTilePixels];
    for (int t = range.begin(); t != range.end(); ++t) {
      const simd::TileRect r = grid.rect(t);
      simd::WalkTileOutput out{rgba, flags, 0, 0};
      kernels.walk_tile(walk.inputs(), r, out);
      TileCounts& c = counts[t];
      c.samples = out.samples;
      c.lane_steps = out.lane_steps;
      for (int j = r.y0; j < r.y1; ++j)
        for (int i = r.x0; i < r.x1; ++i) {
          const int local = (j - r.y0) * kTileSize + (i - r.x0);
          const uint8_t f = flags[local];
          if (f & simd::kPixelRedo) {
            redo[size_t(j) * grid.width + i] = 1;
            continue;
          }
          c.active += (f & simd::kPixelActive) != 0;
          c.degenerate += (f & simd::kPixelDegenerate) != 0;
          const float* p = &rgba[4 * local];
          compositor.store(image, i, j, p[0], p[1], p[2], p[3]);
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
    prepare_frame(pm, frame, range, nullptr, redo_frame);
    auto wanted = [&](int i, int j) { return redo[size_t(j) * grid.width + i] != 0; };
    cast_scalar(pm, redo_frame.screen, redo_frame.lists, opt, wanted, image, stats);
  }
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
  if (o.camera.scene || o.camera.matrices)
    throw Error("scene cameras and camera matrices are not implemented yet");
  if (!(o.unit_distance > 0) || !std::isfinite(o.unit_distance))
    throw Error("unit distance must be positive");
  if (!(o.max_alpha > 0 && o.max_alpha <= 1)) throw Error("max alpha must be in (0, 1]");
  for (int k = 0; k < 4; ++k)
    if (!(o.background[k] >= 0 && o.background[k] <= 1))
      throw Error("background components must be in [0, 1]");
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
  if (!scalar.empty()) {
    auto [lo, hi] = std::minmax_element(scalar.begin(), scalar.end());
    pm->scalar_min = *lo;
    pm->scalar_max = *hi;
  }
  pm->mesh = std::move(mesh);
  make_arena(threads).execute([&] { pm->connectivity = build_connectivity(pm->mesh); });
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
  info.dropped_inverted = c.dropped_inverted;
  info.reoriented = c.reoriented;
  info.bounds = pm.bounds;
  info.scalar_min = pm.scalar_min;
  info.scalar_max = pm.scalar_max;
  info.memory_bytes = vector_bytes(pm.mesh.x) + vector_bytes(pm.mesh.y) + vector_bytes(pm.mesh.z) +
                      vector_bytes(pm.mesh.scalar) + vector_bytes(pm.mesh.tets) +
                      vector_bytes(pm.mesh.cell_scalar) + vector_bytes(pm.mesh.tet_cell) +
                      vector_bytes(c.neighbor) + vector_bytes(c.boundary_faces);
  info.warnings = c.warnings;
  return info;
}

uint64_t frame_bytes(const PreparedMesh& pm, const RenderOptions& opt) {
  check_options(opt);
  const ViewFrame frame = make_view_frame(opt.camera, pm.bounds);
  const simd::PacketKernels* kernels = packet_kernels_for(opt.isa, pm);
  uint64_t bytes = 0;
  make_arena(opt.threads).execute([&] {
    auto measure = [&](auto& data) {
      prepare_frame(pm, frame, scalar_range(pm, opt), kernels, data);
      bytes = data.bytes();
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
// (and output depth), the per-pixel list offsets with about one entry per
// pixel, and the projected points with their scalars.
void check_frame_memory(const PreparedMesh& pm, const RenderOptions& opt) {
  const uint64_t pixels = uint64_t(std::max(opt.camera.width, 0)) * uint64_t(std::max(opt.camera.height, 0));
  const uint64_t per_pixel = 16 + 4 + sizeof(PixelEntry) + (opt.depth_opacity ? 4 : 0);
  const uint64_t points = pm.mesh.point_count();
  const uint64_t estimate = (pixels > UINT64_MAX / per_pixel ? UINT64_MAX : pixels * per_pixel) + points * 4 * sizeof(double);
  memory::require("render", estimate,
                  "a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                      " image, its pixel lists and " + std::to_string(points) + " projected points",
                  opt.max_memory);
}

RenderResult render_frame(const PreparedMesh& pm, const RenderOptions& opt);

}  // namespace

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt) {
  check_options(opt);
  check_frame_memory(pm, opt);
  // Nothing of the prepared mesh changes during a render: whatever it could
  // not allocate, the mesh stays as it was for the next call.
  try {
    return render_frame(pm, opt);
  } catch (const std::bad_alloc&) {
    throw Error("render: out of memory for a " + std::to_string(opt.camera.width) + " x " +
                std::to_string(opt.camera.height) + " frame");
  } catch (const std::length_error&) {
    throw Error("render: a " + std::to_string(opt.camera.width) + " x " + std::to_string(opt.camera.height) +
                " frame is larger than an array can be");
  }
}

namespace {

RenderResult render_frame(const PreparedMesh& pm, const RenderOptions& opt) {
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
  make_arena(opt.threads).execute([&] {
    // Prep.II and visibility (timed inside), then ray casting.
    auto run = [&](auto& data, auto&& cast) {
      prepare_frame(pm, frame, range, kernels, data, &st);
      const auto t = Clock::now();
      cast(data);
      st.raycast_s = seconds_since(t);
      st.frame_bytes = data.bytes();
    };
    if (kernels) {
      FrameData<float> data;
      run(data, [&](const FrameData<float>& d) {
        cast_packets(pm, d.screen, d.lists, *kernels, opt, frame, range, image, st);
      });
    } else {
      FrameData<double> data;
      run(data, [&](const FrameData<double>& d) {
        cast_scalar(pm, d.screen, d.lists, opt, [](int, int) { return true; }, image, st);
      });
    }
  });
  st.total_s = seconds_since(t_total);
  return result;
}

}  // namespace

}  // namespace tetcast
