#include "memory/memory_limit.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include "tetcast/error.hpp"

namespace tetcast::memory {

namespace {

thread_local ReadLimitScope* t_read = nullptr;

// Saturating arithmetic: header counts can be anything up to 2^64.
uint64_t add(uint64_t a, uint64_t b) { return a > UINT64_MAX - b ? UINT64_MAX : a + b; }
uint64_t mul(uint64_t a, uint64_t b) { return b && a > UINT64_MAX / b ? UINT64_MAX : a * b; }

}  // namespace

uint64_t available_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  uint64_t value = 0, available = 0, swap_free = 0;
  bool found = false;
  while (in >> key >> value) {
    if (key == "MemAvailable:") available = value, found = true;
    else if (key == "SwapFree:") swap_free = value;
    in.ignore(1 << 10, '\n');
  }
  return found ? mul(add(available, swap_free), 1024) : 0;
}

std::string format_bytes(uint64_t bytes) {
  static const char* const units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  if (bytes < 1024) return std::to_string(bytes) + " bytes";
  double v = double(bytes) / 1024;
  int u = 0;
  while (v >= 1024 && u < 5) v /= 1024, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, v < 10 ? "%.1f %s" : "%.0f %s", v, units[u]);
  return buf;
}

uint64_t effective_limit(uint64_t limit) {
  if (limit) return limit;
  const uint64_t available = available_bytes();
  return available ? available : UINT64_MAX;
}

void require_within(const std::string& what, uint64_t estimate, const std::string& why, const Limit& limit) {
  if (estimate <= limit.bytes) return;
  throw Error(what + ": needs about " + format_bytes(estimate) + " (" + why + "); the limit is " +
              format_bytes(limit.bytes) + (limit.given ? " (max memory)" : " (the memory this machine has available)"));
}

Limit limit_now(uint64_t limit) { return {effective_limit(limit), limit != 0}; }

void require(const std::string& what, uint64_t estimate, const std::string& why, uint64_t limit) {
  require_within(what, estimate, why, limit_now(limit));
}

namespace {

// Per tet: 4 indices, the source cell, 8 words of links (4 bytes each; the
// faces' buckets live in the links' room while they are matched); a lower
// bound (Prep.I's own temporaries come on top). Per point: x, y, z as read
// and as tets (moved, not copied) and a scalar.
uint64_t tets_and_points(uint64_t tets, uint64_t points) { return add(mul(tets, 52), mul(points, 32)); }

}  // namespace

uint64_t mesh_estimate(uint64_t points, uint64_t cells, uint64_t connectivity) {
  // Cells as read: a type, an offset, the connectivity (4 bytes each).
  const uint64_t cells_read = add(mul(cells, 9), mul(connectivity, 4));
  // Tetrahedra: a hexahedron (8 points) gives 5 or 6, a tetrahedron 1; about
  // 3/4 of the connectivity is a fair upper figure, never below the cells.
  uint64_t tets = connectivity / 4 * 3;
  if (tets < cells) tets = cells;
  return add(cells_read, tets_and_points(tets, points));
}

uint64_t grid_estimate(uint64_t points, uint64_t hexes) { return tets_and_points(mul(hexes, 5), points); }

ReadLimitScope::ReadLimitScope(uint64_t limit)
    : limit_(effective_limit(limit)), given_(limit != 0), previous_(t_read) {
  t_read = this;
}
ReadLimitScope::~ReadLimitScope() { t_read = previous_; }

namespace {

void check_estimate(const std::string& path, uint64_t estimate, const std::string& why) {
  // The read's limit as it was fixed when the read started (the user's
  // max memory, or what the machine had then), not what is left of it.
  require_within(path, estimate, why, t_read ? Limit{t_read->limit(), t_read->given()} : limit_now(0));
}

}  // namespace

void check_file(const std::string& path, uint64_t points, uint64_t cells, uint64_t connectivity) {
  check_estimate(path, mesh_estimate(points, cells, connectivity),
                 "the header declares " + std::to_string(points) + " points" +
                     (cells ? " and " + std::to_string(cells) + " cells" : std::string()) +
                     ": the cells as read, their tetrahedra with neighbours and the point arrays");
}

void check_grid(const std::string& path, uint64_t points, uint64_t hexes) {
  check_estimate(path, grid_estimate(points, hexes),
                 "the header declares a grid of " + std::to_string(points) + " points and " + std::to_string(hexes) +
                     " cells: their tetrahedra with neighbours and the point arrays");
}

void ReadLimitScope::charge(const std::string& what, uint64_t bytes, const std::string& why) {
  const uint64_t total = add(used_, bytes);
  if (total > limit_)
    throw Error(what + ": needs about " + format_bytes(total) + " (" + why + ": " + format_bytes(bytes) +
                (used_ ? ", besides " + format_bytes(used_) + " the read has taken so far" : std::string()) +
                "); the limit is " + format_bytes(limit_) +
                (given_ ? " (max memory)" : " (the memory this machine has available)"));
  used_ = total;
}

void charge(const std::string& what, uint64_t bytes, const std::string& why) {
  if (t_read) t_read->charge(what, bytes, why);
  else require(what, bytes, why, 0);
}

void release(uint64_t bytes) {
  if (t_read) t_read->release(bytes);
}

void check_room(const std::string& what, uint64_t bytes, const std::string& why) {
  charge(what, bytes, why);
  release(bytes);
}

uint64_t read_bytes_used() { return t_read ? t_read->used() : 0; }
uint64_t read_bytes_left() { return t_read ? t_read->left() : effective_limit(0); }

}  // namespace tetcast::memory
