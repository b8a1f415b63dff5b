// The scalar point-in-triangle test (simd::triangle_test + side()) as the
// visibility stage runs it: every pixel centre in the bounding box of every
// front-facing boundary triangle of a real mesh, at the fixed 512^2 view.
#include <algorithm>
#include <cmath>

#include "bench_common.hpp"
#include "simd/edge_function.hpp"

namespace tetcast::bench {
namespace {

struct BoxedTriangle {
  uint32_t u, v, w;   // outward vertex order
  int i0, i1, j0, j1; // inclusive pixel range of the bounding box
};

// Front-facing boundary triangles (negative screen area, as visibility
// culls them) clipped to the image; the pixel loops are what is timed.
std::vector<BoxedTriangle> boxed_triangles(const PreparedMesh& pm, const View& view) {
  const ScreenPoints& sp = view.screen;
  std::vector<BoxedTriangle> out;
  for (uint32_t h : pm.connectivity.boundary_faces) {
    const uint32_t* t = &pm.mesh.tets[4 * handle_tet(h)];
    const int* fv = kFaceVertices[handle_face(h)];
    uint32_t u = t[fv[0]], v = t[fv[1]], w = t[fv[2]];
    if (simd::edge_value(sp.x[u], sp.y[u], sp.x[v], sp.y[v], sp.x[w], sp.y[w]) >= 0) continue;
    auto [x0, x1] = std::minmax({sp.x[u], sp.x[v], sp.x[w]});
    auto [y0, y1] = std::minmax({sp.y[u], sp.y[v], sp.y[w]});
    BoxedTriangle b{u, v, w, std::max(0, int(std::ceil(x0 - 0.5))),
                    std::min(view.frame.width - 1, int(std::floor(x1 - 0.5))),
                    std::max(0, int(std::ceil(y0 - 0.5))),
                    std::min(view.frame.height - 1, int(std::floor(y1 - 0.5)))};
    if (b.i0 <= b.i1 && b.j0 <= b.j1) out.push_back(b);
  }
  return out;
}

void BM_point_in_triangle(benchmark::State& state) {
  // Blunt Fin when the data is there; the demo mesh otherwise.
  std::string name = mesh("bluntfin") ? "bluntfin" : "demo";
  auto pm = mesh(name);
  const View& view = bench::view(name);
  const std::vector<BoxedTriangle> tris = boxed_triangles(*pm, view);
  const double* x = view.screen.x.data();
  const double* y = view.screen.y.data();
  CostCounter cost;
  uint64_t inside = 0, tests = 0;
  for (auto _ : state) {
    cost.start();
    uint64_t n = 0, hits = 0;
    for (const BoxedTriangle& b : tris)
      for (int j = b.j0; j <= b.j1; ++j)
        for (int i = b.i0; i <= b.i1; ++i) {
          hits += simd::triangle_test(x, y, b.u, b.v, b.w, i + 0.5, j + 0.5).side() == -1;
          ++n;
        }
    benchmark::DoNotOptimize(hits);
    cost.stop(n);
    inside += hits;
    tests += n;
  }
  cost.report(state, "test");
  state.counters["inside_frac"] = double(inside) / double(std::max<uint64_t>(tests, 1));
  state.counters["triangles"] = double(tris.size());
  state.SetLabel(name + " " + std::to_string(view.frame.width) + "^2");
}
BENCHMARK(BM_point_in_triangle)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tetcast::bench
