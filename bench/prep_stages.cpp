// Stage by stage in one fresh process, as the command line runs them:
// read_cells, from_cells, prepare, render; wall and CPU time and the peak
// resident size of each stage (VmHWM, reset between stages).
// Usage: tetcast_prep_stages MESH Q|- [SIZE (0: no render)] [THREADS]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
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
  }
}
