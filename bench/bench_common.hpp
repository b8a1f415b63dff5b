#pragma once
// What the benchmarks share: the meshes, one fixed view of each, and a
// cycle counter. Benchmarks run one after another on the main thread, so
// the caches below need no lock.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "scene/prepared_mesh.hpp"
#include "tetcast/render.hpp"
#include "view/view_transform.hpp"
#include "visibility/visibility.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

namespace tetcast::bench {

// The view of every benchmark and of scripts/table2.sh (keep them equal):
// the command line's default, a three-quarter view that shows the whole of
// each NASA grid and covers about 30% of the image, as in the paper.
inline constexpr double kViewDir[3] = {-1, -1, -1};
inline constexpr int kImageSize = 512;

// TETCAST_DATA, else ../shared/data beside the source tree.
std::filesystem::path data_dir();

// "bluntfin", "combustion" (NASA PLOT3D grids, density) or "demo", prepared
// once; nullptr when the dataset's files are missing or cannot be read or
// prepared, with the reason in *why.
std::shared_ptr<const PreparedMesh> mesh(const std::string& name, std::string* why = nullptr);

// The render options of the fixed view at size x size, default transfer function.
RenderOptions view_options(int size = kImageSize, int threads = 0);

// The per-frame data of the fixed view (Prep.II and visibility), made once.
struct View {
  ViewFrame frame;
  ScreenPoints screen;
  PixelLists lists;
  std::vector<std::pair<int, int>> active;  // pixels whose list is not empty
};
const View& view(const std::string& name);

// The same view for the packet kernels: float screen points and the
// pixel lists the widest kernels build.
struct PacketView {
  int width = 0, height = 0;
  ScreenPointsF screen;
  PixelLists lists;
  uint64_t active = 0;  // pixels whose list is not empty
  simd::ScreenF screen_f() const { return {screen.x.data(), screen.y.data(), screen.z.data(), screen.s.data()}; }
};
const PacketView& packet_view(const std::string& name);

// Registers the benchmarks of every packet kernel set this CPU can run.
void register_packet_benchmarks();

// Time-stamp counter: reference cycles at the constant TSC rate (not
// core clock cycles when the core runs faster or slower than that rate).
inline uint64_t cycles() {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return 0;
#endif
}

// Accumulates the wall time and TSC cycles of the timed regions of one
// benchmark run, and reports them per unit of work (a test, a sample, a ray).
class CostCounter {
 public:
  void start();
  void stop(uint64_t work);
  // Sets "<unit>s" (work per iteration), "ns/<unit>" and "cyc/<unit>".
  void report(benchmark::State& state, const std::string& unit) const;

 private:
  uint64_t c0_ = 0, cycles_ = 0, work_ = 0;
  int64_t t0_ = 0, ns_ = 0;
};

// Skips the benchmark, with the reason, when the mesh is not available.
std::shared_ptr<const PreparedMesh> mesh_or_skip(benchmark::State& state, const std::string& name);

}  // namespace tetcast::bench
