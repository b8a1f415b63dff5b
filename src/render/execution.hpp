#pragma once
// How prepare() and render() run: their worker threads, stage timers and
// the bytes their arrays hold.
#include <chrono>
#include <cstdint>
#include <vector>

#include <tbb/task_arena.h>

namespace tetcast {

// An arena of `threads` workers (0: all cores) for the calling thread,
// kept for the thread's lifetime: oneTBB (2021.8) does not give back all
// of an arena's memory when it is destroyed, so an arena per render grew a
// long-running program by about 7 KiB a render (tests/test_stress.cpp).
tbb::task_arena& make_arena(int threads);

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

template <class T, class A>
uint64_t vector_bytes(const std::vector<T, A>& v) {
  return v.capacity() * sizeof(T);
}

}  // namespace tetcast
