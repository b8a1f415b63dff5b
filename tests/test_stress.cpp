// Long-running embedding: many renders of random views from 8 threads on
// one prepared mesh. Every image must equal the one a single call gives
// for the same options, and the resident memory must not grow once the
// threads have warmed up. The suite runs a short version; set
// TETCAST_STRESS_RENDERS for a longer one (e.g. 10000).
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "reference/meshes.hpp"
#include "tetcast/render.hpp"
#include "test_util.hpp"

namespace tetcast {
namespace {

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

void run_stress(bool serial) {
  const char* env = std::getenv("TETCAST_STRESS_RENDERS");
  const int renders = env ? std::max(80, std::atoi(env)) : 400;
  constexpr int kViews = 16, kThreads = 8;
  auto pm = prepare(test::cavity_grid());
  std::vector<RenderResult> expected;
  for (int k = 0; k < kViews; ++k) expected.push_back(render(*pm, view(k, serial)));

  std::atomic<int> next{0}, mismatches{0};
  long rss_after_warmup = 0;
  auto work = [&] {
    for (int k; (k = next++) < renders;) {
      const RenderResult r = render(*pm, view(k % kViews, serial));
      if (r.image.rgba != expected[k % kViews].image.rgba || r.stats.samples != expected[k % kViews].stats.samples)
        ++mismatches;
    }
  };
  // Warm-up: every thread once through the views, then measure.
  const int warmup = kViews * kThreads;
  {
    std::atomic<int> done{0};
    std::vector<std::thread> pool;
    for (int t = 0; t < kThreads; ++t)
      pool.emplace_back([&] {
        for (int k; (k = done++) < warmup;) (void)render(*pm, view(k % kViews, serial));
      });
    for (auto& t : pool) t.join();
  }
  rss_after_warmup = resident_kib();
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  const long rss_end = resident_kib();
  std::cout << "[stress] " << (serial ? "serial " : "") << renders << " renders from " << kThreads << " threads: " << mismatches
            << " mismatches, RSS after warm-up " << rss_after_warmup << " KiB, at the end " << rss_end << " KiB\n";
  EXPECT_EQ(mismatches, 0);
  // Allocator caches may settle a little; memory kept per render would not
  // (an arena per render once kept about 7 KiB each: 1.4 MiB over the
  // suite's 400). Under the sanitizers the quarantine of freed memory grows
  // the resident set by design; LeakSanitizer checks for leaks there.
#ifndef TETCAST_TEST_SANITIZED
  EXPECT_LT(rss_end, rss_after_warmup + 1024);
#endif
}

TEST(Stress, ManyRendersFromEightThreadsOnOnePreparedMesh) { run_stress(false); }

// The same with no pool thread involved, for ThreadSanitizer without
// suppressions (scripts/check.sh tsan): every access it sees.
TEST(Stress, ManySerialRendersFromEightThreadsOnOnePreparedMesh) { run_stress(true); }

}  // namespace
}  // namespace tetcast
