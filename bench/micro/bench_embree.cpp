// What the visibility stage would cost with a ray tracer instead: Embree's
// first hit (rtcIntersect1, and rtcIntersect4/8/16 on pixel blocks) on the
// boundary triangles, placed in screen
// space, with rays along +Z through every pixel centre of the fixed 512^2
// view; beside it, build_pixel_lists, which finds all entries of every
// pixel (not only the first) and sorts them.
#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <limits>

#include "bench_common.hpp"

namespace tetcast::bench {
namespace {

// An Embree device and a scene of the mesh's boundary triangles in screen
// coordinates (float, as Embree stores them).
class BoundaryScene {
 public:
  BoundaryScene(const PreparedMesh& pm, const ScreenPoints& sp) {
    device_ = rtcNewDevice(nullptr);
    scene_ = rtcNewScene(device_);
    const auto& faces = pm.connectivity.boundary_faces;
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * faces.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), faces.size()));
    for (size_t f = 0; f < faces.size(); ++f) {
      const uint32_t* t = &pm.mesh.tets[4 * handle_tet(faces[f])];
      for (int k = 0; k < 3; ++k) {
        uint32_t p = t[kFaceVertices[handle_face(faces[f])][k]];
        float* out = vertices + 3 * (3 * f + k);
        out[0] = float(sp.x[p]);
        out[1] = float(sp.y[p]);
        out[2] = float(sp.z[p]);
        indices[3 * f + k] = unsigned(3 * f + k);
      }
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
  }
  ~BoundaryScene() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  BoundaryScene(const BoundaryScene&) = delete;
  BoundaryScene& operator=(const BoundaryScene&) = delete;

  void commit() { rtcCommitScene(scene_); }
  RTCScene scene() const { return scene_; }

 private:
  RTCDevice device_;
  RTCScene scene_;
};

void BM_embree_first_hit(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const View& v = view(name);
  BoundaryScene bs(*pm, v.screen);
  bs.commit();
  // Rays start in front of every point: the screen z range is the view box.
  double zmin = *std::min_element(v.screen.z.begin(), v.screen.z.end());
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  CostCounter cost;
  uint64_t hits = 0;
  for (auto _ : state) {
    cost.start();
    hits = 0;
    for (int j = 0; j < v.frame.height; ++j)
      for (int i = 0; i < v.frame.width; ++i) {
        RTCRayHit rh{};
        rh.ray.org_x = float(i + 0.5);
        rh.ray.org_y = float(j + 0.5);
        rh.ray.org_z = float(zmin - 1);
        rh.ray.dir_z = 1;
        rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(bs.scene(), &context, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      }
    cost.stop(uint64_t(v.frame.width) * v.frame.height);
  }
  cost.report(state, "ray");
  state.counters["hits"] = double(hits);
  state.counters["active_px"] = double(v.active.size());
}

// Embree's packet first hit, rtcIntersect4/8/16, on blocks of pixel
// centres (2x2, 4x2, 4x4: the shapes of the visibility kernels' packets).
template <int N, class RayHitN>
void intersect_n(const int* valid, RTCScene scene, RTCIntersectContext* context, RayHitN* rh) {
  if constexpr (N == 4) rtcIntersect4(valid, scene, context, rh);
  else if constexpr (N == 8) rtcIntersect8(valid, scene, context, rh);
  else rtcIntersect16(valid, scene, context, rh);
}

template <int N, class RayHitN>
void BM_embree_first_hit_packet(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const View& v = view(name);
  BoundaryScene bs(*pm, v.screen);
  bs.commit();
  const float zmin = float(*std::min_element(v.screen.z.begin(), v.screen.z.end()) - 1);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  constexpr int bw = N == 4 ? 2 : 4, bh = N / bw;
  CostCounter cost;
  uint64_t hits = 0;
  alignas(64) int valid[N];
  for (auto _ : state) {
    cost.start();
    hits = 0;
    for (int j = 0; j < v.frame.height; j += bh)
      for (int i = 0; i < v.frame.width; i += bw) {
        alignas(64) RayHitN rh{};
        for (int k = 0; k < N; ++k) {
          const int x = i + k % bw, y = j + k / bw;
          valid[k] = x < v.frame.width && y < v.frame.height ? -1 : 0;
          rh.ray.org_x[k] = x + 0.5f;
          rh.ray.org_y[k] = y + 0.5f;
          rh.ray.org_z[k] = zmin;
          rh.ray.dir_z[k] = 1;
          rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
          rh.ray.mask[k] = ~0u;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        intersect_n<N>(valid, bs.scene(), &context, &rh);
        for (int k = 0; k < N; ++k) hits += valid[k] && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      }
    cost.stop(uint64_t(v.frame.width) * v.frame.height);
  }
  cost.report(state, "ray");
  state.counters["hits"] = double(hits);
  state.counters["active_px"] = double(v.active.size());
}

void BM_embree_first_hit4(benchmark::State& s, const std::string& n) { BM_embree_first_hit_packet<4, RTCRayHit4>(s, n); }
void BM_embree_first_hit8(benchmark::State& s, const std::string& n) { BM_embree_first_hit_packet<8, RTCRayHit8>(s, n); }
void BM_embree_first_hit16(benchmark::State& s, const std::string& n) { BM_embree_first_hit_packet<16, RTCRayHit16>(s, n); }

void BM_embree_build(benchmark::State& state, const std::string& name) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const View& v = view(name);
  for (auto _ : state) {
    BoundaryScene bs(*pm, v.screen);  // filling the buffers is not timed
    auto t0 = std::chrono::steady_clock::now();
    bs.commit();
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.counters["triangles"] = double(pm->connectivity.boundary_faces.size());
}

// build_pixel_lists at the fixed view, on `threads` threads (0 = all).
void BM_pixel_lists(benchmark::State& state, const std::string& name, int threads) {
  auto pm = mesh_or_skip(state, name);
  if (!pm) return;
  const View& v = view(name);
  tbb::task_arena arena(threads == 0 ? tbb::task_arena::automatic : threads);
  CostCounter cost;
  for (auto _ : state) {
    PixelLists lists;
    cost.start();
    arena.execute([&] { build_pixel_lists(*pm, v.screen, v.frame.width, v.frame.height, lists); });
    cost.stop(v.active.size());
    benchmark::DoNotOptimize(lists.entries.data());
  }
  cost.report(state, "active_px");
  state.counters["entries"] = double(v.lists.used);
}

#define TETCAST_VISIBILITY_BENCH(dataset)                                         \
  BENCHMARK_CAPTURE(BM_embree_first_hit, dataset, #dataset)                       \
      ->Unit(benchmark::kMillisecond);                                            \
  BENCHMARK_CAPTURE(BM_embree_first_hit4, dataset, #dataset) \
      ->Unit(benchmark::kMillisecond);                                            \
  BENCHMARK_CAPTURE(BM_embree_first_hit8, dataset, #dataset) \
      ->Unit(benchmark::kMillisecond);                                            \
  BENCHMARK_CAPTURE(BM_embree_first_hit16, dataset, #dataset) \
      ->Unit(benchmark::kMillisecond);                                            \
  BENCHMARK_CAPTURE(BM_embree_build, dataset, #dataset)                           \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseManualTime();                                                          \
  BENCHMARK_CAPTURE(BM_pixel_lists, dataset##_1_thread, #dataset, 1)              \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime();                                                            \
  BENCHMARK_CAPTURE(BM_pixel_lists, dataset##_all_threads, #dataset, 0)           \
      ->Unit(benchmark::kMillisecond)                                             \
      ->UseRealTime()

TETCAST_VISIBILITY_BENCH(bluntfin);
TETCAST_VISIBILITY_BENCH(combustion);
TETCAST_VISIBILITY_BENCH(demo);

}  // namespace
}  // namespace tetcast::bench
