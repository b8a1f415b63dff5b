// The packet kernels, one set of benchmarks per instruction set this CPU
// has (registered at start-up): the point-in-triangle test, the
// visibility stage, and the walk with each integrator, all on one thread
// at the fixed 512^2 view, in cycles per test, per active pixel and per
// sample. Compare with BM_point_in_triangle, BM_pixel_lists and BM_walk
// (the scalar reference path).
#include <algorithm>
#include <cmath>

#include <tbb/task_arena.h>

#include "bench_common.hpp"
#include "render/ray_params.hpp"
#include "traversal/packet_walk.hpp"

#ifdef TETCAST_HAVE_HIGHWAY
#include "highway_edge_test.hpp"
#endif

namespace tetcast::bench {
namespace {

// Every pixel centre in the bounding box of every front-facing boundary
// triangle, grouped by triangle: the work of the visibility stage.
struct TriangleTests {
  std::vector<uint32_t> u, v, w, first;  // first: prefix sums into px, py
  std::vector<float> px, py;
};

TriangleTests triangle_tests(const PreparedMesh& pm, const PacketView& view) {
  const ScreenPointsF& sp = view.screen;
  TriangleTests t;
  t.first.push_back(0);
  for (uint32_t h : pm.connectivity.boundary_faces) {
    const uint32_t* tet = &pm.mesh.tets[4 * handle_tet(h)];
    const int* fv = kFaceVertices[handle_face(h)];
    const uint32_t a = tet[fv[0]], b = tet[fv[1]], c = tet[fv[2]];
    const double area = (double(sp.x[b]) - sp.x[a]) * (double(sp.y[c]) - sp.y[a]) -
                        (double(sp.y[b]) - sp.y[a]) * (double(sp.x[c]) - sp.x[a]);
    if (area >= 0) continue;
    auto [x0, x1] = std::minmax({sp.x[a], sp.x[b], sp.x[c]});
    auto [y0, y1] = std::minmax({sp.y[a], sp.y[b], sp.y[c]});
    const int i0 = std::max(0, int(std::ceil(x0 - 0.5f))), i1 = std::min(view.width - 1, int(std::floor(x1 - 0.5f)));
    const int j0 = std::max(0, int(std::ceil(y0 - 0.5f))), j1 = std::min(view.height - 1, int(std::floor(y1 - 0.5f)));
    if (i0 > i1 || j0 > j1) continue;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        t.px.push_back(i + 0.5f);
        t.py.push_back(j + 0.5f);
      }
    t.u.push_back(a);
    t.v.push_back(b);
    t.w.push_back(c);
    t.first.push_back(uint32_t(t.px.size()));
  }
  return t;
}

// The tests of Blunt Fin's view (the demo's when the data is missing).
struct TriangleCase {
  std::string name;
  TriangleTests tests;
  simd::ScreenF screen;
};

const TriangleCase& triangle_case() {
  static const TriangleCase c = [] {
    const std::string name = mesh("bluntfin") ? "bluntfin" : "demo";
    const PacketView& view = packet_view(name);
    return TriangleCase{name, triangle_tests(*mesh(name), view), view.screen_f()};
  }();
  return c;
}

// Runs test(u, v, w, px, py, n, inside) on every triangle's points.
template <class Test>
void test_all(const TriangleTests& t, std::vector<uint8_t>& inside, Test&& test) {
  for (size_t n = 0; n + 1 < t.first.size(); ++n)
    test(t.u[n], t.v[n], t.w[n], &t.px[t.first[n]], &t.py[t.first[n]], t.first[n + 1] - t.first[n],
         &inside[t.first[n]]);
}

// Times `test` over the case, cycles per test.
template <class Test>
std::vector<uint8_t> time_tests(benchmark::State& state, const TriangleCase& c, Test&& test) {
  std::vector<uint8_t> inside(c.tests.px.size());
  CostCounter cost;
  for (auto _ : state) {
    cost.start();
    test_all(c.tests, inside, test);
    benchmark::DoNotOptimize(inside.data());
    cost.stop(c.tests.px.size());
  }
  cost.report(state, "test");
  state.SetLabel(c.name);
  return inside;
}

auto kernel_test(const simd::PacketKernels* k, const simd::ScreenF& sp) {
  return [k, &sp](uint32_t u, uint32_t v, uint32_t w, const float* px, const float* py, uint32_t n,
                  uint8_t* inside) { k->points_in_triangle(sp, u, v, w, px, py, n, inside); };
}

void BM_packet_point_in_triangle(benchmark::State& state, const simd::PacketKernels* k) {
  const TriangleCase& c = triangle_case();
  const std::vector<uint8_t> inside = time_tests(state, c, kernel_test(k, c.screen));
  state.counters["inside_frac"] =
      double(std::count(inside.begin(), inside.end(), 1)) / double(std::max<size_t>(1, inside.size()));
}

#ifdef TETCAST_HAVE_HIGHWAY
// The same test and data written with Highway; `disagree` counts points
// where it answers differently from tetcast's kernel of the same width.
void BM_highway_point_in_triangle(benchmark::State& state, const simd::PacketKernels* k) {
  const TriangleCase& c = triangle_case();
  if (!highway_select(k->name)) {
    state.SkipWithError("Highway lacks this target here");
    return;
  }
  const simd::ScreenF& sp = c.screen;
  const std::vector<uint8_t> inside = time_tests(
      state, c, [&](uint32_t u, uint32_t v, uint32_t w, const float* px, const float* py, uint32_t n,
                    uint8_t* out) { highway_points_in_triangle(sp.x, sp.y, u, v, w, px, py, n, out); });
  std::vector<uint8_t> ours(inside.size());
  test_all(c.tests, ours, kernel_test(k, sp));
  size_t disagree = 0;
  for (size_t i = 0; i < inside.size(); ++i) disagree += inside[i] != ours[i];
  state.counters["disagree"] = double(disagree);
}
#endif

// threads: 1, or 0 for all cores (the stage's scaling).
void BM_packet_visibility(benchmark::State& state, const std::string& name,
                          const simd::PacketKernels* k, int threads) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const PacketView& v = packet_view(name);
  tbb::task_arena arena(threads ? threads : tbb::task_arena::automatic);
  CostCounter cost;
  size_t entries = 0;
  for (auto _ : state) {
    PixelLists lists;
    cost.start();
    arena.execute([&] { build_pixel_lists(*pm, v.screen, *k, v.width, v.height, lists); });
    cost.stop(v.active);
    entries = lists.used;
    benchmark::DoNotOptimize(lists.entries.data());
  }
  cost.report(state, "active_px");
  state.counters["entries"] = double(entries);  // covered pixels, one per entry
}

// A whole frame with these kernels (render(), as the command line runs it).
void BM_packet_frame(benchmark::State& state, const std::string& name, Isa isa, int threads) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  RenderOptions opt = view_options(kImageSize, threads);
  opt.isa = isa;
  double frame = 0;
  for (auto _ : state) {
    RenderResult r = render(*pm, opt);
    benchmark::DoNotOptimize(r.image.rgba.data());
    frame += r.stats.prep2_s + r.stats.visibility_s + r.stats.raycast_s;
  }
  state.counters["frame_ms"] = benchmark::Counter(frame * 1e3, benchmark::Counter::kAvgIterations);
}

// automatic: the first image's transfer function (`tetcast render`
// without --tf: cool-to-warm colours, opacity from the histogram), else
// the library's default one.
void BM_packet_walk(benchmark::State& state, const std::string& name, const simd::PacketKernels* k,
                    Integrator integrator, bool automatic) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const PacketView& v = packet_view(name);
  RenderOptions opt = view_options();
  opt.integrator = integrator;
  if (automatic) {
    opt.transfer = mesh_transfer_function(*pm, builtin_colormap("cool-to-warm"));
    opt.unit_distance = mesh_unit_distance(*pm);
  }
  const RayParams params = ray_params(opt);
  const PacketWalk walk(*pm, v.screen, v.lists, params);
  std::vector<float> rgba(4 * simd::kTilePixels);
  std::vector<uint8_t> flags(simd::kTilePixels);
  CostCounter cost;
  uint64_t samples = 0, steps = 0, redo = 0;
  for (auto _ : state) {
    samples = steps = redo = 0;
    cost.start();
    for (int y = 0; y < v.height; y += simd::kTileSize)
      for (int x = 0; x < v.width; x += simd::kTileSize) {
        simd::WalkTileOutput out{rgba.data(), flags.data(), 0, 0};
        k->walk_tile(walk.inputs(), simd::tile_rect(x / simd::kTileSize, y / simd::kTileSize, v.width, v.height), out);
        samples += out.samples;
        steps += out.lane_steps;
        for (uint8_t f : flags) redo += (f & simd::kPixelRedo) != 0;
      }
    cost.stop(samples);
  }
  cost.report(state, "sample");
  state.counters["lane_use"] = steps ? double(samples) / double(steps) : 0;
  state.counters["redone"] = double(redo);
  state.counters["tf_points"] = double(opt.transfer.points().size());
}

}  // namespace

void register_packet_benchmarks() {
  const char* meshes[] = {"bluntfin", "combustion", "demo"};
  for (Isa isa : packet_isas()) {
    const simd::PacketKernels* k = simd::packet_kernels(isa);
    if (!k) continue;
    const std::string tag = k->name;
    benchmark::RegisterBenchmark(("BM_packet_point_in_triangle/" + tag).c_str(),
                                 BM_packet_point_in_triangle, k)
        ->Unit(benchmark::kMillisecond);
#ifdef TETCAST_HAVE_HIGHWAY
    benchmark::RegisterBenchmark(("BM_highway_point_in_triangle/" + tag).c_str(),
                                 BM_highway_point_in_triangle, k)
        ->Unit(benchmark::kMillisecond);
#endif
    for (const char* m : meshes) {
      const std::string mesh_name = m;
        for (int threads : {1, 0})
        benchmark::RegisterBenchmark(
            ("BM_packet_visibility/" + mesh_name + "_" + tag + (threads ? "" : "_all_threads")).c_str(),
            BM_packet_visibility, mesh_name, k, threads)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      for (int threads : {1, 0})
        benchmark::RegisterBenchmark(
            ("BM_packet_frame/" + mesh_name + "_" + tag + (threads ? "_1_thread" : "_all_threads")).c_str(),
            BM_packet_frame, mesh_name, isa, threads)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      for (bool automatic : {false, true})
        for (Integrator integ : {Integrator::paper, Integrator::exact})
          benchmark::RegisterBenchmark(("BM_packet_walk/" + mesh_name + "_" + tag +
                                        (integ == Integrator::paper ? "_paper" : "_exact") +
                                        (automatic ? "_auto_tf" : ""))
                                           .c_str(),
                                       BM_packet_walk, mesh_name, k, integ, automatic)
              ->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace tetcast::bench
