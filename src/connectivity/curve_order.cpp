// Prep.I's last step: points and tets renumbered along a space-filling
// (Morton) curve, so that tets and points close in space are close in
// memory and a ray's steps, and those of its neighbours in a tile, stay
// within few pages and cache lines.
#include <algorithm>
#include <cmath>
#include <utility>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "connectivity/connectivity.hpp"
#include "tetcast/huge_pages.hpp"

namespace tetcast {
namespace {

// The 21 low bits of v, spread to every third bit.
uint64_t spread_bits(uint64_t v) {
  v &= 0x1FFFFF;
  v = (v | v << 32) & 0x1F00000000FFFFull;
  v = (v | v << 16) & 0x1F0000FF0000FFull;
  v = (v | v << 8) & 0x100F00F00F00F00Full;
  v = (v | v << 4) & 0x10C30C30C30C30C3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

template <class Body>
void parallel_range(size_t n, Body&& body) {
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](auto r) {
    for (size_t i = r.begin(); i != r.end(); ++i) body(i);
  });
}

// The points in Morton order of their position (ties, i.e. points in one
// cell of the 2^21 grid, by their old index): order[new] = old.
std::vector<uint32_t> point_order(const TetMesh& mesh) {
  const size_t n = mesh.point_count();
  const std::vector<double>* axis[3] = {&mesh.x, &mesh.y, &mesh.z};
  double lo[3], scale[3];
  for (int a = 0; a < 3; ++a) {
    const auto [mn, mx] = std::minmax_element(axis[a]->begin(), axis[a]->end());
    lo[a] = *mn;
    scale[a] = *mx > *mn ? double((1 << 21) - 1) / (*mx - *mn) : 0;
  }
  std::vector<std::pair<uint64_t, uint32_t>> keys;
  memory::resize_huge(keys, n);
  parallel_range(n, [&](size_t p) {
    uint64_t code = 0;
    for (int a = 0; a < 3; ++a) code |= spread_bits(uint64_t(((*axis[a])[p] - lo[a]) * scale[a])) << a;
    keys[p] = {code, uint32_t(p)};
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  std::vector<uint32_t> order;
  memory::resize_huge(order, n);
  parallel_range(n, [&](size_t r) { order[r] = keys[r].second; });
  return order;
}

// v becomes v[order[0]], v[order[1]], ...
template <class T>
void gather(std::vector<T>& v, const std::vector<uint32_t>& order) {
  std::vector<T> out;
  memory::resize_huge(out, v.size());
  parallel_range(v.size(), [&](size_t r) { out[r] = v[order[r]]; });
  v.swap(out);
}

// v becomes the array with v_new[rank[i]] = v[i].
template <class T>
void scatter(std::vector<T>& v, const std::vector<uint32_t>& rank) {
  if (v.empty()) return;
  std::vector<T> out;
  memory::resize_huge(out, v.size());
  parallel_range(v.size(), [&](size_t i) { out[rank[i]] = v[i]; });
  v.swap(out);
}

uint32_t smallest_point(const uint32_t* v) { return std::min(std::min(v[0], v[1]), std::min(v[2], v[3])); }

// Tets ordered by their smallest point (a counting sort; ties by old index,
// so the order does not depend on threads): rank[old] = new.
std::vector<uint32_t> tet_ranks(const TetMesh& mesh) {
  const size_t n = mesh.tet_count();
  std::vector<uint32_t> start;
  memory::assign_huge(start, mesh.point_count() + 1, 0u);
  for (size_t t = 0; t < n; ++t) ++start[smallest_point(&mesh.tets[4 * t]) + 1];
  for (size_t p = 1; p < start.size(); ++p) start[p] += start[p - 1];
  std::vector<uint32_t> rank;
  memory::resize_huge(rank, n);
  for (size_t t = 0; t < n; ++t) rank[t] = start[smallest_point(&mesh.tets[4 * t])]++;
  return rank;
}

}  // namespace

void order_along_curve(TetMesh& mesh, Connectivity& conn, std::vector<uint32_t>* point_source) {
  const size_t n = mesh.tet_count();
  if (n < 2) return;
  {
    std::vector<uint32_t> order = point_order(mesh);
    for (std::vector<double>* a : {&mesh.x, &mesh.y, &mesh.z, &mesh.scalar}) gather(*a, order);
    std::vector<uint32_t> rank;
    memory::resize_huge(rank, order.size());
    parallel_range(order.size(), [&](size_t r) { rank[order[r]] = uint32_t(r); });
    parallel_range(mesh.tets.size(), [&](size_t i) { mesh.tets[i] = rank[mesh.tets[i]]; });
    if (point_source) *point_source = std::move(order);
  }
  const std::vector<uint32_t> rank = tet_ranks(mesh);
  // The links' second halves (the points off the faces, made again at the
  // end) are the scratch space: first for the tets in their new order,
  // then for the new links, so that no second table is held.
  LinkTable& links = conn.links;
  parallel_range(n, [&](size_t t) { std::copy_n(&mesh.tets[4 * t], 4, &links[8 * size_t(rank[t]) + 4]); });
  parallel_range(n, [&](size_t t) { std::copy_n(&links[8 * t + 4], 4, &mesh.tets[4 * t]); });
  parallel_range(n, [&](size_t t) {
    for (int f = 0; f < 4; ++f) {
      const uint32_t other = conn.neighbor(face_handle(uint32_t(t), f));
      links[8 * size_t(rank[t]) + 4 + f] =
          other == kNoNeighbor ? kNoNeighbor : face_handle(rank[handle_tet(other)], handle_face(other));
    }
  });
  parallel_range(n, [&](size_t t) { std::copy_n(&links[8 * t + 4], 4, &links[8 * t]); });
  complete_links(mesh, conn);
  scatter(mesh.cell_scalar, rank);
  scatter(mesh.tet_cell, rank);
}

}  // namespace tetcast
