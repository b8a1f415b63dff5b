// The walk with and without the curve order (order_along_curve), the two
// prepared meshes rendered in turn in one process so that the machine's load
// drifts over both alike. Usage: tetcast_curve_order_ab XYZ Q SIZE THREADS REPEATS
#include <chrono>
#include <cstdio>
#include <tbb/task_arena.h>
#include "tetcast/io.hpp"
#include "tetcast/cells.hpp"
#include "tetcast/render.hpp"
#include "scene/prepared_mesh.hpp"
using namespace tetcast;
static double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
int main(int argc, char** argv) {
  LoadOptions lo; lo.q_file = argv[2];
  int size = atoi(argv[3]), threads = atoi(argv[4]), reps = atoi(argv[5]);
  PreparedMesh plain;
  plain.mesh = load_mesh(argv[1], lo);
  plain.bounds = mesh_bounds(plain.mesh);
  tbb::task_arena arena(2);
  arena.execute([&] { plain.connectivity = build_connectivity(plain.mesh); });
  PreparedMesh ordered = plain;
  double t = now();
  arena.execute([&] { order_along_curve(ordered.mesh, ordered.connectivity); });
  printf("order %.3f s, %zu tets\n", now() - t, ordered.mesh.tet_count());
  RenderOptions o; o.threads = threads; o.camera.width = o.camera.height = size;
  for (int r = 0; r < reps; ++r)
    for (int k = 0; k < 2; ++k) {
      RenderResult res = render(k ? ordered : plain, o);
      printf("%s raycast %.3f vis %.3f prep2 %.3f ns/sample %.2f samples %llu\n", k ? "curve" : "plain", res.stats.raycast_s,
             res.stats.visibility_s, res.stats.prep2_s, 1e9 * res.stats.raycast_s / res.stats.samples,
             (unsigned long long)res.stats.samples);
    }
}
