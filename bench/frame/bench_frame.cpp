// A whole frame, render() at the fixed 512^2 view, on one thread and on
// all, with the packet kernels and with the scalar path; the time of each
// stage as counters (milliseconds per frame). BM_frame makes every frame's
// arrays afresh, as a single render does.
#include "bench_common.hpp"

#include <cmath>
#include <ctime>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <tbb/task_arena.h>

#include "integration/shading.hpp"

namespace tetcast::bench {
namespace {

void BM_frame(benchmark::State& state, const std::string& name, int threads, Isa isa) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  RenderOptions opt = view_options(kImageSize, threads);
  opt.isa = isa;
  double prep2 = 0, visibility = 0, raycast = 0;
  RenderStats last;
  for (auto _ : state) {
    RenderResult r = render(*pm, opt);
    benchmark::DoNotOptimize(r.image.rgba.data());
    prep2 += r.stats.prep2_s;
    visibility += r.stats.visibility_s;
    raycast += r.stats.raycast_s;
    last = r.stats;
  }
  using benchmark::Counter;
  state.counters["prep2_ms"] = Counter(prep2 * 1e3, Counter::kAvgIterations);
  state.counters["visibility_ms"] = Counter(visibility * 1e3, Counter::kAvgIterations);
  state.counters["raycast_ms"] = Counter(raycast * 1e3, Counter::kAvgIterations);
  state.counters["active_px"] = double(last.active_pixels);
  state.counters["samples"] = double(last.samples);
  state.counters["lost"] = double(last.lost_pixels);
  state.counters["frame_MB"] = double(last.frame_bytes) / (1 << 20);
  state.SetLabel(last.isa);
}

// The frame tetcast_vtk_compare times against VTK's ray caster: one thread,
// no early termination (VTK has none), attenuation per unit distance, so
// every ray goes through the whole mesh, and the arrays kept from frame to
// frame (as VTK's mapper and tetcast's keep theirs). Its stage times are
// tracked here without VTK installed.
void BM_frame_vtk_settings(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  RenderOptions opt = view_options(kImageSize, 1);
  opt.max_alpha = 1;
  opt.unit_distance = 1;
  double stage_s[3] = {};
  RenderStats last;
  FrameBuffers buffers;
  for (auto _ : state) {
    RenderResult r = render(*pm, opt, buffers);
    benchmark::DoNotOptimize(r.image.rgba.data());
    stage_s[0] += r.stats.prep2_s;
    stage_s[1] += r.stats.visibility_s;
    stage_s[2] += r.stats.raycast_s;
    last = r.stats;
  }
  auto per_frame_ms = [](double s) { return benchmark::Counter(s * 1e3, benchmark::Counter::kAvgIterations); };
  state.counters["frame_ms"] = per_frame_ms(stage_s[0] + stage_s[1] + stage_s[2]);
  state.counters["prep2_ms"] = per_frame_ms(stage_s[0]);
  state.counters["visibility_ms"] = per_frame_ms(stage_s[1]);
  state.counters["raycast_ms"] = per_frame_ms(stage_s[2]);
  state.counters["samples"] = double(last.samples);
  state.SetLabel(last.isa);
}

// All threads against one, stage by stage: every iteration renders the
// frame on one thread and then on all, so a machine whose speed drifts
// (another tenant on the host) slows both alike; the counters are each
// stage's milliseconds on one thread and on all, and their ratio.
// Each thread count renders in its own FrameBuffers, as a renderer drawing
// frame after frame does.
void BM_frame_scaling(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  double one[3] = {}, all[3] = {};
  FrameBuffers buffers[2];
  for (auto _ : state)
    for (int threads : {1, 0}) {
      RenderOptions opt = view_options(kImageSize, threads);
      RenderResult r = render(*pm, opt, buffers[threads ? 0 : 1]);
      benchmark::DoNotOptimize(r.image.rgba.data());
      double* sum = threads ? one : all;
      sum[0] += r.stats.prep2_s;
      sum[1] += r.stats.visibility_s;
      sum[2] += r.stats.raycast_s;
    }
  using benchmark::Counter;
  const char* stages[3] = {"prep2", "visibility", "raycast"};
  for (int k = 0; k < 3; ++k) {
    state.counters[std::string(stages[k]) + "_1_ms"] = Counter(one[k] * 1e3, Counter::kAvgIterations);
    state.counters[std::string(stages[k]) + "_all_ms"] = Counter(all[k] * 1e3, Counter::kAvgIterations);
    state.counters[std::string(stages[k]) + "_speedup"] = all[k] > 0 ? one[k] / all[k] : 0;
  }
}

// Shading's cost, one thread: every iteration renders the unshaded frame
// (packet kernels and scalar path) and the shaded ones (flat and smooth
// normals, on the kernels; headlight and VTK's
// default coefficients unless named), orthographic and perspective, in
// turn, so drift of the host slows all alike. Counters: each frame's
// milliseconds of this thread's CPU time (a one-thread render runs on the
// calling thread), which neighbours on a shared host disturb far less
// than the wall clock, and the shaded frames' ratios to the unshaded one
// of their projection.
double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// A perspective view along the benchmarks' direction, the mesh filling
// the image (30 degrees, the bounding sphere just inside).
Camera perspective_camera(const PreparedMesh& pm, int size) {
  const glm::dvec3 lo(pm.bounds.lo[0], pm.bounds.lo[1], pm.bounds.lo[2]);
  const glm::dvec3 hi(pm.bounds.hi[0], pm.bounds.hi[1], pm.bounds.hi[2]);
  const glm::dvec3 centre = 0.5 * (lo + hi), dir = glm::normalize(glm::dvec3(kViewDir[0], kViewDir[1], kViewDir[2]));
  const double r = 0.5 * glm::length(hi - lo);
  SceneCamera s;
  s.focal_point = centre;
  s.position = centre - dir * (r / std::sin(15 * M_PI / 180));
  s.view_up = std::abs(dir.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  s.view_angle = 30;
  Camera camera;
  camera.width = camera.height = size;
  camera.scene = s;
  return camera;
}

void BM_frame_shading(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  struct Variant {
    const char* name;
    Isa isa;
    bool shade, perspective;
    Normals normals = Normals::flat;
    double specular = 0;
    bool gradient_opacity = false;
  };
  const Variant variants[] = {{"composite_packets_ms", Isa::automatic, false, false},
                              {"composite_scalar_ms", Isa::scalar, false, false},
                              {"shade_flat_ms", Isa::automatic, true, false},
                              {"shade_smooth_ms", Isa::automatic, true, false, Normals::smooth},
                              {"perspective_composite_ms", Isa::automatic, false, true},
                              {"perspective_shade_flat_ms", Isa::automatic, true, true},
                              {"perspective_shade_specular_ms", Isa::automatic, true, true, Normals::flat, 0.4},
                              {"perspective_gradient_opacity_ms", Isa::automatic, false, true, Normals::flat, 0, true},
                              {"perspective_shade_smooth_ms", Isa::automatic, true, true, Normals::smooth}};
  constexpr size_t kVariants = std::size(variants);
  double seconds[kVariants] = {};
  FrameBuffers buffers;
  std::string isa;
  for (auto _ : state)
    for (size_t v = 0; v < kVariants; ++v) {
      const Variant& x = variants[v];
      RenderOptions opt = view_options(kImageSize, 1);
      if (x.perspective) opt.camera = perspective_camera(*pm, kImageSize);
      opt.isa = x.isa;
      opt.shading.shade = x.shade;
      opt.shading.normals = x.normals;
      opt.shading.specular = x.specular;
      opt.shading.specular_power = 20;
      if (x.gradient_opacity) opt.shading.gradient_opacity = {{0, 0.2}, {1, 1}};
      const double start = thread_cpu_seconds();
      RenderResult r = render(*pm, opt, buffers);
      seconds[v] += thread_cpu_seconds() - start;
      benchmark::DoNotOptimize(r.image.rgba.data());
      if (v == 5) isa = r.stats.isa;
    }
  using benchmark::Counter;
  for (size_t v = 0; v < kVariants; ++v)
    state.counters[variants[v].name] = Counter(seconds[v] * 1e3, Counter::kAvgIterations);
  state.counters["shade_flat_over_composite"] = seconds[2] / seconds[0];
  state.counters["perspective_shade_flat_ratio"] = seconds[5] / seconds[4];
  state.counters["perspective_shade_specular_ratio"] = seconds[6] / seconds[4];
  state.counters["perspective_gradient_opacity_ratio"] = seconds[7] / seconds[4];
  state.counters["shade_smooth_ratio"] = seconds[3] / seconds[0];
  state.counters["perspective_shade_smooth_ratio"] = seconds[8] / seconds[4];
  state.SetLabel("perspective shaded on " + isa);
}

// The per-frame part of shading alone, one thread: for flat normals each
// tet's light row made from the tet (the packets'); for smooth ones the
// points' gradients, which the first frame makes and the mesh keeps
// (PreparedMesh::kept_point_gradients).
void BM_shading_frame(benchmark::State& state, const std::string& name, Normals normals) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  Shading shading;
  shading.shade = true;
  shading.normals = normals;
  tbb::task_arena one(1);
  std::vector<float> rows;
  for (auto _ : state)
    one.execute([&] {
      const ShadingFrame frame(pm->mesh, pm->point_scalars(), shading, normals != Normals::flat);
      if (normals == Normals::flat) frame.tet_light_rows(glm::dvec3(-1, -1, -1) / std::sqrt(3.0), rows);
      benchmark::DoNotOptimize(rows.data());
    });
}

// The blend modes and isosurfaces against the composite frame, one
// thread: every iteration renders each mode in turn (so drift slows all
// alike), in its own FrameBuffers. Counters: each mode's milliseconds per
// frame and its ratio to composite. The isosurfaces lie at a quarter, half
// and three quarters of the data range.
void BM_frame_modes(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  struct Mode {
    const char* name;
    BlendMode blend;
    int iso_values;
  };
  const Mode modes[] = {{"composite", BlendMode::composite, 0},
                        {"iso3_with_volume", BlendMode::composite, 3},
                        {"isosurface", BlendMode::isosurface, 3},
                        {"maximum", BlendMode::maximum, 0}};
  constexpr size_t kModes = std::size(modes);
  double seconds[kModes] = {};
  FrameBuffers buffers[kModes];
  std::string isa;
  for (auto _ : state)
    for (size_t m = 0; m < kModes; ++m) {
      RenderOptions opt = view_options(kImageSize, 1);
      opt.blend = modes[m].blend;
      const double lo = pm->scalar_min, hi = pm->scalar_max;
      for (int k = 1; k <= modes[m].iso_values; ++k) opt.iso_values.push_back(lo + (hi - lo) * k / 4);
      opt.iso_opacity = modes[m].blend == BlendMode::isosurface ? 1.0 : 0.4;
      const RenderResult r = render(*pm, opt, buffers[m]);
      benchmark::DoNotOptimize(r.image.rgba.data());
      seconds[m] += r.stats.prep2_s + r.stats.visibility_s + r.stats.raycast_s;
      isa = r.stats.isa;
    }
  using benchmark::Counter;
  for (size_t m = 0; m < kModes; ++m) {
    state.counters[std::string(modes[m].name) + "_ms"] = Counter(seconds[m] * 1e3, Counter::kAvgIterations);
    if (m > 0) state.counters[std::string(modes[m].name) + "_ratio"] = seconds[0] > 0 ? seconds[m] / seconds[0] : 0;
  }
  state.SetLabel(isa);
}

// The packet kernels (the widest this CPU has) and the scalar reference.
#define TETCAST_FRAME_BENCH(dataset)                                              \
  BENCHMARK_CAPTURE(BM_frame, dataset##_1_thread, #dataset, 1, Isa::automatic)    \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame, dataset##_all_threads, #dataset, 0, Isa::automatic) \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame, dataset##_scalar_1_thread, #dataset, 1, Isa::scalar) \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame, dataset##_scalar_all_threads, #dataset, 0, Isa::scalar) \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame_scaling, dataset, #dataset)                          \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame_vtk_settings, dataset, #dataset)                     \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_frame_modes, dataset, #dataset)                            \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime()

TETCAST_FRAME_BENCH(bluntfin);
BENCHMARK_CAPTURE(BM_frame_shading, bluntfin, "bluntfin")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_shading_frame, bluntfin_flat, "bluntfin", Normals::flat)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_shading_frame, bluntfin_smooth, "bluntfin", Normals::smooth)->Unit(benchmark::kMillisecond)->UseRealTime();
TETCAST_FRAME_BENCH(combustion);
TETCAST_FRAME_BENCH(demo);

}  // namespace
}  // namespace tetcast::bench
