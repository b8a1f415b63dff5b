#pragma once
// Memory estimates made before allocating: a file whose header asks for more
// memory than the limit (LoadOptions::max_memory / RenderOptions::max_memory,
// or what the machine has available) is refused with the estimate in the
// message, instead of being killed by the system half-way through.
#include <cstdint>
#include <string>

namespace tetcast::memory {

// MemAvailable of /proc/meminfo plus free swap (what a new allocation can
// still get without the system killing someone); 0 if unknown.
uint64_t available_bytes();

// "1.5 GiB", "320 MiB", "12 KiB", "800 bytes".
std::string format_bytes(uint64_t bytes);

// The limit in force: `limit` if non-zero, else available_bytes() (no limit
// when that is unknown).
uint64_t effective_limit(uint64_t limit);

// A limit in bytes, and whether it was given (max memory) rather than
// what the machine had available when it was taken.
struct Limit {
  uint64_t bytes;
  bool given;
};
// The limit in force now: `limit` if non-zero, else what is available.
Limit limit_now(uint64_t limit);

// Throws Error("WHAT: needs about X (WHY); the limit is Y (SOURCE)") when
// `estimate` is above the limit.
void require_within(const std::string& what, uint64_t estimate, const std::string& why, const Limit& limit);
// require_within(limit_now(limit)).
void require(const std::string& what, uint64_t estimate, const std::string& why, uint64_t limit);

// What reading a mesh and rendering it takes at least: the cells as read,
// the tetrahedra made from them, their links (neighbours) and the per-point
// arrays (structured: cells come from the grid, connectivity is implicit).
uint64_t mesh_estimate(uint64_t points, uint64_t cells, uint64_t connectivity);
// The same for a structured grid of `hexes` cells: none read, 5 tets each.
uint64_t grid_estimate(uint64_t points, uint64_t hexes);
// For the readers of structured grids: check_file with grid_estimate.
void check_grid(const std::string& path, uint64_t points, uint64_t hexes);

// The read in progress on this thread (read_cells opens one for the time of
// the read, so that every reader can count what it allocates without a new
// parameter): its limit, fixed when the read starts (LoadOptions::max_memory,
// else what the machine has available then), and the bytes its arrays have
// taken so far. Scopes nest; a forked child keeps its parent's.
class ReadLimitScope {
 public:
  explicit ReadLimitScope(uint64_t limit);
  ~ReadLimitScope();
  ReadLimitScope(const ReadLimitScope&) = delete;
  ReadLimitScope& operator=(const ReadLimitScope&) = delete;

  uint64_t limit() const { return limit_; }
  bool given() const { return given_; }
  uint64_t used() const { return used_; }
  uint64_t left() const { return limit_ - (used_ < limit_ ? used_ : limit_); }
  void charge(const std::string& what, uint64_t bytes, const std::string& why);
  void release(uint64_t bytes) { used_ -= bytes < used_ ? bytes : used_; }

 private:
  uint64_t limit_;
  bool given_;  // the limit was given (max memory), not the machine's
  uint64_t used_ = 0;
  ReadLimitScope* previous_;
};

// For the readers: refuses the file when the counts its header declares
// need more than the read's limit. Returns quietly otherwise.
void check_file(const std::string& path, uint64_t points, uint64_t cells, uint64_t connectivity);

// For the readers, before allocating an array, a decompressed block or any
// buffer whose size the file decides: counts `bytes` against the read's
// limit together with everything counted before, and throws
// Error("WHAT: needs about X (WHY, besides Y taken so far); the limit is Z
// (...)") when the sum is above it. `what` names the file (and the array).
// Without a read in progress, `bytes` alone is checked.
void charge(const std::string& what, uint64_t bytes, const std::string& why);
// Gives back what charge() counted, for a buffer that is freed.
void release(uint64_t bytes);
// charge() and release() at once: whether `bytes` more would still fit.
void check_room(const std::string& what, uint64_t bytes, const std::string& why);

// charge() for a temporary buffer, released when the scope ends.
class TemporaryCharge {
 public:
  TemporaryCharge(const std::string& what, uint64_t bytes, const std::string& why) : bytes_(bytes) {
    charge(what, bytes, why);
  }
  ~TemporaryCharge() { release(bytes_); }
  TemporaryCharge(const TemporaryCharge&) = delete;
  TemporaryCharge& operator=(const TemporaryCharge&) = delete;

 private:
  uint64_t bytes_;
};

// The bytes the read in progress has counted so far (0 without one), and
// what its limit leaves (the machine's available memory without one).
uint64_t read_bytes_used();
uint64_t read_bytes_left();

}  // namespace tetcast::memory
