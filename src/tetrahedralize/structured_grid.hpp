#pragma once
// The tets of a curvilinear structured grid (src/io/structured_grid.cpp).
#include <cstdint>
#include <vector>

namespace tetcast {

// Tetrahedra of a structured (curvilinear) grid of ni*nj*nk points with
// Fortran order (i fastest): every hex is split into 5 tets with the
// checkerboard parity that makes faces of neighbouring hexes match.
// `periodic_i` joins the last i layer of cells to the first (ni even).
std::vector<uint32_t> split_structured_grid(int ni, int nj, int nk,
                                            bool periodic_i = false);

}  // namespace tetcast
