#include "bench_common.hpp"

#include <chrono>
#include <cstdlib>
#include <map>

#include "tetcast/io.hpp"

namespace tetcast::bench {
namespace {

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

TetMesh load(const std::string& name) {
  if (name == "demo") return make_demo_mesh();
  const std::filesystem::path d = data_dir();
  if (name == "bluntfin")
    return load_mesh((d / "bluntfin/bluntfinxyz.bin").string(),
                     LoadOptions{"", (d / "bluntfin/bluntfinq.bin").string()});
  return load_mesh((d / "combustion/combxyz.bin").string(),
                   LoadOptions{"", (d / "combustion/combq.bin").string()});
}

bool available(const std::string& name) {
  const std::filesystem::path d = data_dir();
  if (name == "bluntfin") return std::filesystem::exists(d / "bluntfin/bluntfinq.bin");
  if (name == "combustion") return std::filesystem::exists(d / "combustion/combq.bin");
  return name == "demo";
}

}  // namespace

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("TETCAST_DATA")) return env;
  return std::filesystem::path(TETCAST_SOURCE_DIR) / ".." / "shared" / "data";
}

std::shared_ptr<const PreparedMesh> mesh(const std::string& name, std::string* why) {
  struct Entry {
    std::shared_ptr<const PreparedMesh> pm;
    std::string error;
  };
  static std::map<std::string, Entry> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    Entry e;
    if (!available(name)) {
      e.error = "no dataset '" + name + "' in " + data_dir().string();
    } else {
      try {
        e.pm = prepare(load(name));
      } catch (const std::exception& ex) {
        e.error = name + ": " + ex.what();
      }
    }
    it = cache.emplace(name, std::move(e)).first;
  }
  if (why) *why = it->second.error;
  return it->second.pm;
}

RenderOptions view_options(int size, int threads) {
  RenderOptions o;
  o.camera.view_dir = {kViewDir[0], kViewDir[1], kViewDir[2]};
  o.camera.width = o.camera.height = size;
  o.threads = threads;
  return o;
}

const View& view(const std::string& name) {
  static std::map<std::string, std::unique_ptr<View>> cache;
  std::unique_ptr<View>& v = cache[name];
  if (v) return *v;
  auto pm = mesh(name);
  v = std::make_unique<View>();
  const RenderOptions o = view_options();
  v->frame = make_view_frame(o.camera, pm->bounds);
  transform_points(pm->mesh, v->frame, pm->scalar_min, pm->scalar_max, v->screen);
  build_pixel_lists(*pm, v->screen, v->frame.width, v->frame.height, v->lists);
  for (int j = 0; j < v->frame.height; ++j)
    for (int i = 0; i < v->frame.width; ++i)
      if (!v->lists.at(i, j).empty()) v->active.emplace_back(i, j);
  return *v;
}

const PacketView& packet_view(const std::string& name) {
  static std::map<std::string, std::unique_ptr<PacketView>> cache;
  std::unique_ptr<PacketView>& v = cache[name];
  if (v) return *v;
  auto pm = mesh(name);
  v = std::make_unique<PacketView>();
  if (!pm) return *v;
  const View& scalar = view(name);
  v->width = scalar.frame.width;
  v->height = scalar.frame.height;
  transform_points(pm->mesh, scalar.frame, pm->scalar_min, pm->scalar_max, v->screen);
  build_pixel_lists(*pm, v->screen, *simd::packet_kernels(best_isa()), v->width, v->height, v->lists);
  for (int j = 0; j < v->height; ++j)
    for (int i = 0; i < v->width; ++i) v->active += !v->lists.at(i, j).empty();
  return *v;
}

std::shared_ptr<const PreparedMesh> mesh_or_skip(benchmark::State& state, const std::string& name) {
  std::string why;
  auto pm = mesh(name, &why);
  if (!pm) state.SkipWithError(why.c_str());
  return pm;
}

void CostCounter::start() {
  t0_ = now_ns();
  c0_ = cycles();
}

void CostCounter::stop(uint64_t work) {
  cycles_ += cycles() - c0_;
  ns_ += now_ns() - t0_;
  work_ += work;
}

void CostCounter::report(benchmark::State& state, const std::string& unit) const {
  if (work_ == 0) return;
  using benchmark::Counter;
  state.counters[unit + "s"] = Counter(double(work_), Counter::kAvgIterations);
  state.counters["ns/" + unit] = double(ns_) / double(work_);
  if (cycles_ != 0) state.counters["cyc/" + unit] = double(cycles_) / double(work_);
}

}  // namespace tetcast::bench
