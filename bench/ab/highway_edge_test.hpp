#pragma once
// The Highway version of the packet point-in-triangle test
// (highway_edge_test.cpp), for the comparison with tetcast's wrappers.
#include <cstdint>
#include <string>

namespace tetcast::bench {
// Restricts Highway's dispatch to "sse4", "avx2" or "avx512"; false when
// the CPU lacks it.
bool highway_select(const char* isa);
void highway_points_in_triangle(const float* sx, const float* sy, uint32_t u, uint32_t v, uint32_t w,
                                const float* px, const float* py, uint32_t n, uint8_t* inside);
}  // namespace tetcast::bench
