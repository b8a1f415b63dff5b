// Splitting a structured grid into tetrahedra, 5 per hexahedron.
#include "tetrahedralize/structured_grid.hpp"

#include <array>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tetcast/error.hpp"
#include "tetcast/huge_pages.hpp"

namespace tetcast {

namespace {

// A corner of the unit cell as bits: i offset in bit 0, j in bit 1, k in bit 2.
using Corner = int;
using TetCorners = std::array<Corner, 4>;

int offset(Corner c, int axis) { return (c >> axis) & 1; }

// Signed volume (times 6) of a tet of unit-cube corners.
int corner_volume(const TetCorners& t) {
  int e[3][3];
  for (int r = 0; r < 3; ++r)
    for (int a = 0; a < 3; ++a) e[r][a] = offset(t[r + 1], a) - offset(t[0], a);
  return e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
         e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
         e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
}

// The 5 tets of a cell whose corner (0,0,0) has the given parity: the
// central tet of the 4 "even" corners (even global i+j+k), and one tet per
// odd corner with its three edge neighbours. Splitting along the even
// diagonals makes every shared quad face of two cells split the same way.
// Each tet is ordered to have positive volume in a right-handed grid.
std::array<TetCorners, 5> cell_template(int parity) {
  std::array<TetCorners, 5> tets{};
  TetCorners central{};
  int n_central = 0;
  int n_tets = 1;
  for (Corner c = 0; c < 8; ++c) {
    const bool even = (offset(c, 0) + offset(c, 1) + offset(c, 2) + parity) % 2 == 0;
    if (even) {
      central[n_central++] = c;
    } else {
      tets[n_tets++] = {c, c ^ 1, c ^ 2, c ^ 4};
    }
  }
  tets[0] = central;
  for (TetCorners& t : tets)
    if (corner_volume(t) < 0) std::swap(t[2], t[3]);
  return tets;
}

}  // namespace

std::vector<uint32_t> split_structured_grid(int ni, int nj, int nk, bool periodic_i) {
  if (ni < 2 || nj < 2 || nk < 2)
    throw Error("structured grid " + std::to_string(ni) + " x " + std::to_string(nj) + " x " +
                std::to_string(nk) + ": at least 2 points are needed in each direction");
  if (periodic_i && ni % 2 != 0)
    throw Error("structured grid: a periodic i direction needs an even point count, not " + std::to_string(ni));
  const uint64_t points = uint64_t(ni) * uint64_t(nj) * uint64_t(nk);
  if (points > std::numeric_limits<uint32_t>::max())
    throw Error("structured grid: " + std::to_string(points) + " points are more than 2^32-1");

  const std::array<std::array<TetCorners, 5>, 2> templates = {cell_template(0), cell_template(1)};
  const int cells_i = periodic_i ? ni : ni - 1;
  // Row by row of cells in parallel, each row's tets at their place: the
  // split of a 50 M-tet grid is one pass over 800 MB, which one thread
  // writes at a fraction of the memory's speed.
  constexpr int kTetValues = 5 * 4;
  std::vector<uint32_t> tets;
  memory::resize_huge(tets, size_t(cells_i) * size_t(nj - 1) * size_t(nk - 1) * kTetValues);
  const size_t rows = size_t(nj - 1) * size_t(nk - 1);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rows, 16), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t row = range.begin(); row != range.end(); ++row) {
      const int j = int(row % size_t(nj - 1)), k = int(row / size_t(nj - 1));
      uint32_t* out = &tets[row * size_t(cells_i) * kTetValues];
      for (int i = 0; i < cells_i; ++i) {
        const uint32_t next_i = i + 1 == ni ? 0 : uint32_t(i + 1);  // wraps only when periodic
        uint32_t corner[8];
        for (Corner c = 0; c < 8; ++c) {
          const uint64_t pj = uint64_t(j + offset(c, 1)), pk = uint64_t(k + offset(c, 2));
          corner[c] = uint32_t((offset(c, 0) ? next_i : uint32_t(i)) + uint64_t(ni) * (pj + uint64_t(nj) * pk));
        }
        for (const TetCorners& t : templates[(i + j + k) % 2])
          for (Corner c : t) *out++ = corner[c];
      }
    }
  });
  return tets;
}

}  // namespace tetcast
