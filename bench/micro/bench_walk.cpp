// The walk through the tets, one thread, over every active pixel of the
// fixed 512^2 view: cast_ray with each integrator (early ray termination
// as rendered), and walk_ray with a visitor that does nothing, so the
// difference is the cost of the integration.
#include "bench_common.hpp"
#include "render/ray_params.hpp"
#include "traversal/walk.hpp"

namespace tetcast::bench {
namespace {

enum class Mode { exact, paper, walk_only };

void BM_walk(benchmark::State& state, const std::string& name, Mode mode) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const View& v = view(name);
  RenderOptions opt = view_options();
  opt.integrator = mode == Mode::paper ? Integrator::paper : Integrator::exact;
  const RayParams params = ray_params(opt);
  CostCounter cost;
  uint64_t degenerate = 0, fallback = 0, lost = 0;
  for (auto _ : state) {
    cost.start();
    uint64_t samples = 0;
    degenerate = fallback = lost = 0;
    for (auto [i, j] : v.active) {
      auto entries = v.lists.at(i, j);
      RayOutcome r;
      if (mode == Mode::walk_only) {
        r = walk_ray(*pm, v.screen, i + 0.5, j + 0.5, entries, [](const Segment& s) {
          benchmark::DoNotOptimize(s.s_back);
          return true;
        });
      } else {
        r = cast_ray(*pm, v.screen, i + 0.5, j + 0.5, entries, params);
        benchmark::DoNotOptimize(r.color);
      }
      samples += r.samples;
      degenerate += r.degenerate;
      fallback += r.fallback;
      lost += r.lost;
    }
    cost.stop(samples);
  }
  cost.report(state, "sample");
  state.counters["rays"] = double(v.active.size());
  state.counters["degenerate"] = double(degenerate);
  state.counters["fallback"] = double(fallback);
  state.counters["lost"] = double(lost);
}

BENCHMARK_CAPTURE(BM_walk, bluntfin_exact, "bluntfin", Mode::exact)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, bluntfin_paper, "bluntfin", Mode::paper)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, bluntfin_walk_only, "bluntfin", Mode::walk_only)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, combustion_exact, "combustion", Mode::exact)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, combustion_paper, "combustion", Mode::paper)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, combustion_walk_only, "combustion", Mode::walk_only)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, demo_exact, "demo", Mode::exact)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, demo_paper, "demo", Mode::paper)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_walk, demo_walk_only, "demo", Mode::walk_only)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tetcast::bench
