// The public entry points: prepare (Prep.I) and render (Prep.II,
// visibility, ray casting), each stage timed.
#include <algorithm>
#include <chrono>
#include <cmath>

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "render/prepared_mesh.hpp"
#include "tetcast/error.hpp"
#include "tetcast/render.hpp"
#include "traversal/walk.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

namespace tetcast {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

tbb::task_arena make_arena(int threads) {
  if (threads < 0) throw Error("thread count must be 0 (all cores) or positive");
  return tbb::task_arena(threads == 0 ? tbb::info::default_concurrency() : threads);
}

template <class T>
uint64_t vector_bytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

// Per-tile counters, summed in tile order after the parallel loop.
struct TileCounts {
  uint64_t active = 0, samples = 0, degenerate = 0, fallback = 0, lost = 0;
};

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

void cast_tiles(const PreparedMesh& pm, const ScreenPoints& sp, const PixelLists& lists,
                const RenderOptions& opt, Image& image, RenderStats& stats) {
  const int w = lists.width, h = lists.height;
  const int tiles_x = (w + kTileSize - 1) / kTileSize, tiles_y = (h + kTileSize - 1) / kTileSize;
  std::vector<TileCounts> counts(size_t(tiles_x) * tiles_y);
  std::vector<uint8_t> lost(size_t(w) * h, 0);
  RayParams params{&opt.transfer, opt.integrator, 1 / opt.unit_distance, opt.max_alpha};
  const glm::dvec4 bg = opt.background;
  const double bg_pre[4] = {bg.r * bg.a, bg.g * bg.a, bg.b * bg.a, bg.a};
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 1), [&](auto range) {
    for (int t = range.begin(); t != range.end(); ++t) {
      TileCounts& c = counts[t];
      int x0 = (t % tiles_x) * kTileSize, y0 = (t / tiles_x) * kTileSize;
      for (int j = y0; j < std::min(h, y0 + kTileSize); ++j)
        for (int i = x0; i < std::min(w, x0 + kTileSize); ++i) {
          auto entries = lists.at(i, j);
          RayColor col;
          if (!entries.empty()) {
            RayOutcome r = cast_ray(pm, sp, i + 0.5, j + 0.5, entries, params);
            col = r.color;
            ++c.active;
            c.samples += r.samples;
            c.degenerate += r.degenerate;
            c.fallback += r.fallback;
            lost[size_t(j) * w + i] = r.lost;
            c.lost += r.lost;
          }
          double a = std::clamp(col.a, 0.0, 1.0);
          double rgb[3] = {std::clamp(col.r, 0.0, 1.0), std::clamp(col.g, 0.0, 1.0),
                           std::clamp(col.b, 0.0, 1.0)};
          float* px = &image.rgba[4 * (size_t(j) * w + i)];
          for (int k = 0; k < 3; ++k) px[k] = float(rgb[k] + (1 - a) * bg_pre[k]);
          px[3] = float(a + (1 - a) * bg_pre[3]);
        }
    }
  });
  uint64_t lost_pixels = 0;
  for (const TileCounts& c : counts) {
    stats.active_pixels += c.active;
    stats.samples += c.samples;
    stats.degenerate_pixels += c.degenerate;
    stats.fallback_pixels += c.fallback;
    lost_pixels += c.lost;
  }
  stats.lost_pixels = lost_pixels;
  if (lost_pixels) fill_lost_pixels(image, lost);
}

void check_options(const RenderOptions& o) {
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

std::shared_ptr<const PreparedMesh> prepare(TetMesh mesh, int threads) {
  auto t0 = Clock::now();
  validate_mesh(mesh);
  auto pm = std::make_shared<PreparedMesh>();
  pm->bounds = mesh_bounds(mesh);
  if (!mesh.scalar.empty()) {
    auto [lo, hi] = std::minmax_element(mesh.scalar.begin(), mesh.scalar.end());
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
                      vector_bytes(c.neighbor) + vector_bytes(c.boundary_faces);
  info.warnings = c.warnings;
  return info;
}

RenderResult render(const PreparedMesh& pm, const RenderOptions& opt) {
  check_options(opt);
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
  double lo = pm.scalar_min, hi = pm.scalar_max;
  if (opt.scalar_range) std::tie(lo, hi) = *opt.scalar_range;

  ScreenPoints screen;
  PixelLists lists;
  make_arena(opt.threads).execute([&] {
    auto t = Clock::now();
    transform_points(pm.mesh, frame, lo, hi, screen);
    st.prep2_s = seconds_since(t);
    t = Clock::now();
    build_pixel_lists(pm, screen, frame.width, frame.height, lists);
    st.visibility_s = seconds_since(t);
    t = Clock::now();
    cast_tiles(pm, screen, lists, opt, image, st);
    st.raycast_s = seconds_since(t);
  });
  st.frame_bytes = vector_bytes(screen.x) * 4 + lists.bytes();
  st.total_s = seconds_since(t_total);
  return result;
}

}  // namespace tetcast
