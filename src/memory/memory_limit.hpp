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

// Throws Error("WHAT: needs about X (WHY); the limit is Y (SOURCE)") when
// `estimate` is above the effective limit.
void require(const std::string& what, uint64_t estimate, const std::string& why, uint64_t limit);

// What reading a mesh and rendering it takes at least: the cells as read,
// the tetrahedra made from them, their links (neighbours) and the per-point
// arrays (structured: cells come from the grid, connectivity is implicit).
uint64_t mesh_estimate(uint64_t points, uint64_t cells, uint64_t connectivity);

// The limit of the read in progress on this thread (read_cells sets it from
// LoadOptions::max_memory for the time of the read, so that every reader can
// check its header's counts without a new parameter).
class ReadLimitScope {
 public:
  explicit ReadLimitScope(uint64_t limit);
  ~ReadLimitScope();
  ReadLimitScope(const ReadLimitScope&) = delete;
  ReadLimitScope& operator=(const ReadLimitScope&) = delete;

 private:
  uint64_t previous_;
};

// For the readers: refuses the file when the counts its header declares
// need more than the read's limit. Returns quietly otherwise.
void check_file(const std::string& path, uint64_t points, uint64_t cells, uint64_t connectivity);

}  // namespace tetcast::memory
