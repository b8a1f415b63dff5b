#pragma once
// The counting behind a Progress callback (include/tetcast/progress.hpp)
// for one stage of one library call: work is counted from any thread, but
// the callback runs only on the thread that made the meter, when a
// hundredth more of the stage is done, so it never runs twice at once,
// needs no lock and costs an atomic add per chunk of work, not per tet.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <string_view>
#include <thread>

#include "tetcast/progress.hpp"

namespace tetcast::progress {

class Meter {
 public:
  // Reports 0 at once. `report` empty (or null): nothing is counted or
  // called. Not owned: it must outlive the meter.
  Meter(const Progress* report, std::string_view stage)
      : report_(report && *report ? report : nullptr), stage_(stage), caller_(std::this_thread::get_id()) {
    emit(0);
  }
  Meter(const Meter&) = delete;
  Meter& operator=(const Meter&) = delete;

  bool active() const { return report_ != nullptr; }

  // The next part of the stage: from `lo` to `hi` of it, `units` of work
  // (cells, tets, values, tiles). Called on the meter's thread, between
  // parallel loops.
  void phase(double lo, double hi, uint64_t units) {
    if (!report_) return;
    lo_ = lo;
    hi_ = hi;
    units_ = std::max<uint64_t>(units, 1);
    done_.store(0, std::memory_order_relaxed);
    report_due();
  }

  // `units` more of the phase done, on any thread.
  void add(uint64_t units) {
    if (!report_) return;
    done_.fetch_add(units, std::memory_order_relaxed);
    if (std::this_thread::get_id() == caller_) report_due();
  }

  // The stage is complete: reports 1 (once).
  void finish() { emit(1); }

 private:
  void report_due() {
    const double part = std::min(1.0, double(done_.load(std::memory_order_relaxed)) / double(units_));
    const double f = lo_ + (hi_ - lo_) * part;
    if (f >= last_ + kStep) emit(f);
  }
  void emit(double f) {
    if (!report_ || f <= last_) return;
    last_ = f;
    (*report_)(stage_, f);
  }

  static constexpr double kStep = 0.01;  // about 100 calls per stage
  const Progress* report_;
  std::string_view stage_;
  std::thread::id caller_;
  double lo_ = 0, hi_ = 1;
  uint64_t units_ = 1;
  std::atomic<uint64_t> done_{0};
  double last_ = -1;  // the last fraction reported (the meter's thread only)
};

}  // namespace tetcast::progress
