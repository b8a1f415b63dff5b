// Long-running embedding: many renders of random views from 8 threads on
// one prepared mesh. Every image must equal the one a single call gives
// for the same options, and no memory may be kept per render. The suite
// runs a short version; set TETCAST_STRESS_RENDERS for a longer one (e.g.
// 10000).
//
// A leak is measured as growth between equal batches of renders from the
// same threads, not as growth since a warm-up: allocators settle for a
// while (caches fill, arenas split and merge, pages are touched for the
// first time), which once grew the resident set by 1040 KiB over the 400
// renders after the warm-up and failed a clean build. Settling shows in some
// batches; memory kept per render shows in every one, so the least growth
// between consecutive batches is what a render keeps. Two measures, because
// neither sees everything: the bytes malloc has handed out (exact, but
// oneTBB takes its own memory from its scalable allocator, which malloc does
// not see) and the resident set (which does see it).
#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <barrier>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "reference/meshes.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

constexpr int kViews = 16, kThreads = 8;
// What a render may keep before the test calls it a leak: the noise
// measured is below 15 bytes of heap and 0.2 KiB of resident set per render
// (least growth, 160 renders a batch); the arena oneTBB kept per render
// before make_arena (render.cpp) was 7 KiB of resident set.
constexpr double kHeapBytesPerRender = 32, kResidentKibPerRender = 1;

// Resident set size in KiB, from /proc/self/status.
long resident_kib() {
  std::ifstream in("/proc/self/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    in.ignore(1 << 12, '\n');
  }
  return 0;
}

// Bytes malloc has handed out and not had back: all its arenas, and the
// blocks it mapped on their own.
long long heap_in_use() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<long long>(m.uordblks + m.hblkhd);
}

struct Growth {
  double heap_bytes = 0;   // per call: the least growth between consecutive batches
  double resident_kib = 0;  // likewise
  std::string log;          // every batch's figures
};

// Calls work(k) for k = 0, 1, ... from kThreads threads (the same ones
// throughout): a warm-up batch of `warmup` calls, then `batches` batches of
// `per_batch`, measured after each while every thread waits.
Growth measure_growth(int warmup, int batches, int per_batch, const std::function<void(int)>& work) {
  std::vector<long long> heap;
  std::vector<long> resident;
  heap.reserve(batches + 1);
  resident.reserve(batches + 1);
  std::barrier sync(kThreads, [&]() noexcept {
    heap.push_back(heap_in_use());  // (first: reading the resident set allocates)
    resident.push_back(resident_kib());
  });
  std::vector<std::atomic<int>> next(batches + 1);
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t)
    pool.emplace_back([&] {
      for (int b = 0; b <= batches; ++b) {
        const int calls = b == 0 ? warmup : per_batch;
        for (int k; (k = next[b]++) < calls;) work(k);
        sync.arrive_and_wait();
      }
    });
  for (auto& t : pool) t.join();
  Growth g;
  g.heap_bytes = g.resident_kib = 1e300;
  for (int b = 2; b <= batches; ++b) {
    g.heap_bytes = std::min(g.heap_bytes, double(heap[b] - heap[b - 1]) / per_batch);
    g.resident_kib = std::min(g.resident_kib, double(resident[b] - resident[b - 1]) / per_batch);
  }
  for (int b = 0; b <= batches; ++b)
    g.log += " [" + std::to_string(heap[b]) + " B, " + std::to_string(resident[b]) + " KiB]";
  return g;
}

// View k of the run; `serial`: every render on its calling thread only
// (threads = 1), else alternately 1 and 2 of the pool's threads.
RenderOptions view(int k, bool serial) {
  RenderOptions o;
  std::mt19937 rng(uint32_t(1000 + k));
  std::uniform_real_distribution<double> u(-1, 1);
  do o.camera.view_dir = {u(rng), u(rng), u(rng)};
  while (glm::length(o.camera.view_dir) < 0.2);
  o.camera.width = 40 + int(rng() % 24);
  o.camera.height = 32 + int(rng() % 24);
  o.camera.zoom = 0.8 + 0.6 * (u(rng) + 1);
  o.isa = k % 3 == 0 ? Isa::scalar : Isa::automatic;
  o.integrator = k % 2 ? Integrator::paper : Integrator::exact;
  o.threads = serial ? 1 : 1 + k % 2;
  return o;
}

// Renders in the measured batches (three of them).
int measured_renders() {
  const char* env = std::getenv("TETCAST_STRESS_RENDERS");
  return env ? std::max(3 * kViews, std::atoi(env)) : 480;
}

// The stress workload, with `keep(k)` called after each render (nothing,
// or a deliberate leak).
Growth stress(bool serial, const std::function<void(int)>& keep, int* mismatches) {
  auto pm = prepare(test::cavity_grid());
  std::vector<RenderResult> expected;
  for (int k = 0; k < kViews; ++k) expected.push_back(render(*pm, view(k, serial)));
  std::atomic<int> wrong{0};
  const Growth g = measure_growth(kViews * kThreads, 3, measured_renders() / 3, [&](int k) {
    const RenderResult r = render(*pm, view(k % kViews, serial));
    if (r.image.rgba != expected[k % kViews].image.rgba || r.stats.samples != expected[k % kViews].stats.samples)
      ++wrong;
    keep(k);
  });
  if (mismatches) *mismatches = wrong;
  return g;
}

void run_stress(bool serial) {
  int mismatches = 0;
  const Growth g = stress(serial, [](int) {}, &mismatches);
  std::cout << "[stress] " << (serial ? "serial " : "") << measured_renders() << " renders from " << kThreads
            << " threads: " << mismatches << " mismatches; kept per render " << g.heap_bytes << " B of heap, "
            << g.resident_kib << " KiB resident; after warm-up and each batch:" << g.log << "\n";
  EXPECT_EQ(mismatches, 0);
  // Under the sanitizers the quarantine of freed memory grows the resident
  // set by design, and malloc is theirs; LeakSanitizer checks for leaks
  // there.
#ifndef TETCAST_TEST_SANITIZED
  EXPECT_LT(g.heap_bytes, kHeapBytesPerRender);
  EXPECT_LT(g.resident_kib, kResidentKibPerRender);
#endif
}

TEST(Stress, ManyRendersFromEightThreadsOnOnePreparedMesh) { run_stress(false); }

// The same with no pool thread involved, for ThreadSanitizer without
// suppressions (scripts/check.sh tsan): every access it sees.
TEST(Stress, ManySerialRendersFromEightThreadsOnOnePreparedMesh) { run_stress(true); }

// The measures catch what they are for: the same workload keeping 64 bytes
// of heap per render (a small leak through malloc), or 8 KiB of pages that
// malloc does not see (as oneTBB's arenas were kept), is called a leak.
// The memory is kept, not lost, and given back at the end.
TEST(Stress, MemoryKeptPerRenderIsCaught) {
#ifdef TETCAST_TEST_SANITIZED
  GTEST_SKIP() << "the measures mean nothing under the sanitizers";
#endif
  std::mutex mutex;
  std::vector<void*> heap_kept;
  const Growth heap = stress(true, [&](int) {
    void* p = std::malloc(64);
    const std::lock_guard lock(mutex);
    heap_kept.push_back(p);
  }, nullptr);
  for (void* p : heap_kept) std::free(p);
  EXPECT_GE(heap.heap_bytes, kHeapBytesPerRender) << heap.log;
  constexpr size_t kPages = 8192;
  std::vector<void*> pages_kept;
  const Growth pages = stress(true, [&](int) {
    void* p = mmap(nullptr, kPages, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ASSERT_NE(p, MAP_FAILED);
    std::memset(p, 1, kPages);  // (resident once touched)
    const std::lock_guard lock(mutex);
    pages_kept.push_back(p);
  }, nullptr);
  for (void* p : pages_kept) munmap(p, kPages);
  EXPECT_GE(pages.resident_kib, kResidentKibPerRender) << pages.log;
  std::cout << "[stress] kept on purpose: 64 B of heap per render measured as " << heap.heap_bytes
            << " B; 8 KiB of pages as " << pages.resident_kib << " KiB\n";
}

}  // namespace
}  // namespace tetcast
