// Stage by stage in one fresh process, as the command line runs them:
// read_cells, from_cells, prepare, render; wall and CPU time and the peak
// resident size of each stage (VmHWM, reset between stages).
// Then Prep.II of the first frame (fresh arrays) and of the next (the
// same FrameBuffers) against a copy of the bytes it reads (the points and
// the scalar, 32 per point) into as many fresh bytes, and again into the
// same ones, on as many threads (the bound issue 27 sets: within 2x).
// Usage: tetcast_prep_stages MESH Q|- [SIZE (0: no render)] [THREADS]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <memory>
#include <vector>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include "tetcast/io.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/render.hpp"
#include "scene/prepared_mesh.hpp"
using namespace tetcast;
static long field(const char* key) {
  std::ifstream f("/proc/self/status"); std::string line;
  while (std::getline(f, line)) if (line.rfind(key, 0) == 0) return std::stol(line.substr(strlen(key)));
  return 0;
}
static void reset_hwm() { std::ofstream("/proc/self/clear_refs") << "5"; }
static double cpu() { timespec ts; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
static double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
// Copies the points and the scalar (4 x 8 bytes a point) into `out`, in
// parallel chunks; the seconds it took.
static double copy_points(const TetMesh& m, double* out) {
  const size_t n = m.point_count();
  const double* from[4] = {m.x.data(), m.y.data(), m.z.data(), m.scalar.data()};
  const double t = now();
  tbb::parallel_for(size_t(0), (n + 65535) / 65536, [&](size_t chunk) {
    const size_t a = chunk * 65536, count = std::min(n, a + 65536) - a;
    for (int k = 0; k < 4; ++k) std::memcpy(out + k * n + a, from[k] + a, count * sizeof(double));
  });
  return now() - t;
}
static void prep2_against_copy(const PreparedMesh& pm, RenderOptions o, double first_prep2, int threads) {
  FrameBuffers buffers;
  render(pm, o, buffers);
  const double warm = render(pm, o, buffers).stats.prep2_s;
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads > 0 ? threads : 256);
  const size_t n = pm.mesh.point_count();
  std::unique_ptr<double[]> fresh(new double[4 * n]);  // (untouched: its pages come with the copy)
  const double copy_cold = copy_points(pm.mesh, fresh.get()), copy_warm = copy_points(pm.mesh, fresh.get());
  printf("prep2      first frame %.3f s, next %.3f s; copy of its %.0f MB of input: fresh %.3f s, again %.3f s "
         "(ratios %.2f, %.2f)\n", first_prep2, warm, 32e-6 * double(n), copy_cold, copy_warm, first_prep2 / copy_cold,
         warm / copy_warm);
}

int main(int argc, char** argv) {
  LoadOptions lo; if (argc > 2 && std::string(argv[2]) != "-") lo.q_file = argv[2];
  int size = argc > 3 ? atoi(argv[3]) : 512;
  double t = now();
  CellMesh c = read_cells(argv[1], lo);
  printf("read       %.3f s  HWM %ld MB  RSS %ld MB\n", now() - t, field("VmHWM:") / 1024, field("VmRSS:") / 1024);
  reset_hwm(); t = now();
  TetMesh m = TetMesh::from_cells(std::move(c), {lo.scalar, lo.cell_data});
  { CellMesh dead = std::move(c); }
  printf("from_cells %.3f s  HWM %ld MB  RSS %ld MB  tets %zu\n", now() - t, field("VmHWM:") / 1024, field("VmRSS:") / 1024, m.tet_count());
  reset_hwm(); t = now();
  size_t n = m.tet_count();
  double c0 = cpu();
  int threads = argc > 4 ? atoi(argv[4]) : 0;
  auto pm = prepare(std::move(m), threads);
  double p = now() - t;
  printf("prepare    %.3f s  cpu %.3f s  HWM %ld MB  RSS %ld MB  %.2f M tets/s\n", p, cpu() - c0, field("VmHWM:") / 1024, field("VmRSS:") / 1024, n / p / 1e6);
  if (size > 0) {
    reset_hwm(); t = now();
    RenderOptions o; o.threads = threads; o.camera.width = o.camera.height = size;
    RenderResult r = render(*pm, o);
    printf("render     %.3f s  HWM %ld MB  RSS %ld MB raycast %.3f vis %.3f samples %llu\n", now() - t, field("VmHWM:") / 1024, field("VmRSS:") / 1024, r.stats.raycast_s, r.stats.visibility_s, (unsigned long long)r.stats.samples);
    prep2_against_copy(*pm, o, r.stats.prep2_s, threads);
  }
}
