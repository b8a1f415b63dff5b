// The tetrahedralisation stage (see tetrahedralize.hpp): two parallel
// passes over the cells, one counting each cell's tets, one writing them
// at the offsets the prefix sum of the counts gives.
#include "tetrahedralize/tetrahedralize.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "tetrahedralize/structured_grid.hpp"
#include "tetcast/huge_pages.hpp"
#include "progress/meter.hpp"
#include "simd/link_encoding.hpp"
#include "tetcast/error.hpp"
#include "tetcast/io.hpp"
#include "tetrahedralize/cell_shapes.hpp"

namespace tetcast::split {
namespace {

constexpr size_t kGrain = 4096;  // cells per parallel task

[[noreturn]] void cell_error(const CellMesh& m, size_t c, const std::string& what) {
  const char* name = cell_type_name(m.types[c]);
  throw Error(m.source + ": cell " + std::to_string(c) + " (" + (name ? name : "type " + std::to_string(m.types[c])) +
              "): " + what);
}

bool distinct(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  return a != b && a != c && a != d && b != c && b != d && c != d;
}

// Fans the polygon p[0..n) from its smallest id: emit(a, b, c) per triangle.
template <class Emit>
void fan(const uint32_t* p, int n, Emit&& emit) {
  int k = 0;
  for (int i = 1; i < n; ++i)
    if (p[i] < p[k]) k = i;
  for (int i = 1; i + 1 < n; ++i) emit(p[k], p[(k + i) % n], p[(k + i + 1) % n]);
}

// The tets of a cell with a shape table: the cone from its smallest corner.
template <class Emit>
void split_shape(const Shape& s, const uint32_t* points, Emit&& emit) {
  uint32_t corner[12];
  for (int k = 0; k < s.corners; ++k) corner[k] = points[s.corner_of[k]];
  if (s.corners == 4) {  // a tet is itself
    emit(corner[0], corner[1], corner[2], corner[3]);
    return;
  }
  int apex = 0;
  for (int k = 1; k < s.corners; ++k)
    if (corner[k] < corner[apex]) apex = k;
  const uint32_t m = corner[apex];
  for (int f = 0; f < s.faces; ++f) {
    const Face& face = s.face[f];
    uint32_t p[kMaxFacePoints];
    bool has_apex = false;
    for (int i = 0; i < face.count; ++i) {
      p[i] = corner[face.corner[i]];
      has_apex |= face.corner[i] == apex;
    }
    // A collapsed cell may repeat the apex's id at another corner.
    for (int i = 0; i < face.count; ++i) has_apex |= p[i] == m;
    if (has_apex) continue;
    fan(p, face.count, [&](uint32_t a, uint32_t b, uint32_t c) { emit(m, a, b, c); });
  }
}

// A polyhedron's faces, checked to close: every edge in exactly two faces.
void check_closed(const CellMesh& m, size_t c, const uint32_t* stream, uint64_t size) {
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  uint64_t k = 0;
  size_t faces = 0;
  while (k < size) {
    const uint32_t n = stream[k++];
    if (n < 3) cell_error(m, c, "face " + std::to_string(faces) + " has " + std::to_string(n) + " points (fewer than 3)");
    if (n > size - k) cell_error(m, c, "its face stream ends inside face " + std::to_string(faces));
    for (uint32_t i = 0; i < n; ++i) {
      uint32_t a = stream[k + i], b = stream[k + (i + 1) % n];
      if (a >= m.point_count() || b >= m.point_count())
        cell_error(m, c, "face " + std::to_string(faces) + " has a point id out of range");
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
    k += n;
    ++faces;
  }
  if (faces < 4) cell_error(m, c, "a polyhedron needs at least 4 faces, it has " + std::to_string(faces));
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2)
      cell_error(m, c, "its faces do not close: edge " + std::to_string(edges[i].first) + "-" +
                           std::to_string(edges[i].second) + " is in " + std::to_string(j - i) +
                           " faces, not 2");
    i = j;
  }
}

// Splits a polygon of more than kMaxFacePoints points (only polyhedra
// have them, so no shape's cone has to meet it) into n - 2 triangles whose
// sizes halve level by level: ears (q0 q1 q2), (q2 q3 q4), ... cut off
// round the polygon, then the same on what is left (q0 q2 q4 ...), until a
// triangle remains. A fan from one point would make n - 2 slivers that all
// reach across the polygon, so that every ray through it crossed a
// fraction of them and the pixel lists' room grew with n times the face's
// area; here a ray crosses about two triangles per level, log2 n in all,
// and the triangles' areas add up to little more than the polygon's.
// The split depends only on the face's point ids (q0 is its smallest id,
// q1 the smaller of that point's two neighbours), so two cells that
// share the face, listing it in opposite directions, split it alike.
template <class Emit>
void halving_split(const uint32_t* p, size_t n, std::vector<uint32_t>& ring, std::vector<uint32_t>& next,
                   Emit&& emit) {
  size_t k = 0;
  for (size_t i = 1; i < n; ++i)
    if (p[i] < p[k]) k = i;
  const bool forward = p[(k + 1) % n] <= p[(k + n - 1) % n];
  ring.resize(n);
  for (size_t i = 0; i < n; ++i) ring[i] = p[forward ? (k + i) % n : (k + n - i) % n];
  while (ring.size() > 3) {
    next.clear();
    size_t i = 0;
    for (; i + 2 < ring.size(); i += 2) {
      emit(ring[i], ring[i + 1], ring[i + 2]);
      next.push_back(ring[i]);
    }
    for (; i < ring.size(); ++i) next.push_back(ring[i]);
    ring.swap(next);
  }
  emit(ring[0], ring[1], ring[2]);
}

// A polyhedron: the cone from its centre point `centre` over its faces.
// Faces of up to kMaxFacePoints points are fanned from their smallest id,
// as the faces of the shapes are (a polyhedron may share such a face with
// a hexahedron or a prism); larger ones are split by halving_split.
template <class Emit>
void split_polyhedron(const uint32_t* stream, uint64_t size, uint32_t centre, Emit&& emit) {
  std::vector<uint32_t> ring, next;
  auto cone = [&](uint32_t a, uint32_t b, uint32_t c) { emit(centre, a, b, c); };
  for (uint64_t k = 0; k < size;) {
    const uint32_t n = stream[k++];
    if (n <= uint32_t(kMaxFacePoints)) fan(stream + k, int(n), cone);
    else halving_split(stream + k, n, ring, next, cone);
    k += n;
  }
}

struct CellCount {
  uint32_t tets = 0, generated = 0;
  bool polyhedron = false;
};

class Splitter {
 public:
  Splitter(const CellMesh& m, progress::Meter* meter) : m_(m), meter_(meter) {}

  TetSplit run() {
    const size_t cells = m_.cell_count();
    std::vector<CellCount> count;
    memory::resize_huge(count, cells);
    // Counting and filling are the split's two passes over the cells.
    if (meter_) meter_->phase(0, 0.4, cells);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, cells, kGrain), [&](auto r) {
      for (size_t c = r.begin(); c != r.end(); ++c) count[c] = count_cell(c);
      if (meter_) meter_->add(r.size());
    });
    // Prefix sums: each cell's first tet and its centre point's number.
    std::vector<uint64_t> first_tet;
    memory::resize_huge(first_tet, cells + 1);
    std::vector<uint32_t> centre;
    memory::resize_huge(centre, cells);
    uint32_t polyhedra = 0;
    uint64_t generated = 0;
    TetSplit out;
    std::array<uint64_t, 256> of_type{};
    for (size_t c = 0; c < cells; ++c) {
      first_tet[c + 1] = first_tet[c] + count[c].tets;
      generated += count[c].generated;
      if (count[c].polyhedron) centre[c] = uint32_t(m_.point_count()) + polyhedra++;
      ++of_type[m_.types[c]];
    }
    std::map<int, uint64_t> by_type;
    for (int type = 0; type < 256; ++type) {
      if (!of_type[type]) continue;
      by_type[type] = of_type[type];
      const int dim = cell_dimension(type);
      if (dim < 3) out.skipped_cells += of_type[type];
      bool higher_order = false;
      if (dim == 3 && shape_of(type, &higher_order) && higher_order) out.higher_order_cells += of_type[type];
    }
    if (uint64_t(m_.point_count()) + polyhedra > 0xFFFFFFFFull)
      throw Error(m_.source + ": the split needs more than 2^32-1 points");
    const uint64_t tets = first_tet[cells];
    if (cells - out.skipped_cells == 0) throw no_volume(by_type);
    // Face handles (4 * tet + face) are 32-bit.
    if (tets > kMaxTets)
      throw Error(m_.source + ": the split makes " + std::to_string(tets) + " tets, more than " +
                  std::to_string(kMaxTets));
    memory::resize_huge(out.tets, 4 * tets);
    memory::resize_huge(out.tet_cell, tets);
    if (meter_) meter_->phase(0.45, 0.9, cells);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, cells, kGrain), [&](auto r) {
      for (size_t c = r.begin(); c != r.end(); ++c) {
        if (count[c].tets == 0) continue;  // points, lines, surfaces, collapsed cells
        uint64_t t = first_tet[c];
        for_each_tet(c, centre[c], [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {
          uint32_t* v = &out.tets[4 * t];
          v[0] = a, v[1] = b, v[2] = cc, v[3] = d;
          out.tet_cell[t++] = uint32_t(c);
        });
      }
      if (meter_) meter_->add(r.size());
    });
    out.dropped_tets = generated - tets;
    for (size_t c = 0; c < cells; ++c) {
      if (!count[c].polyhedron) continue;
      double s[3] = {0, 0, 0};
      const uint64_t b = m_.offsets[c], e = m_.offsets[c + 1];
      for (uint64_t k = b; k < e; ++k) {
        s[0] += m_.x[m_.connectivity[k]];
        s[1] += m_.y[m_.connectivity[k]];
        s[2] += m_.z[m_.connectivity[k]];
      }
      const double n = double(e - b);
      out.added_x.push_back(s[0] / n);
      out.added_y.push_back(s[1] / n);
      out.added_z.push_back(s[2] / n);
      out.added_cell.push_back(uint32_t(c));
    }
    out.cell_types.assign(by_type.begin(), by_type.end());
    return out;
  }

 private:
  const CellMesh& m_;
  progress::Meter* meter_;

  Error no_volume(const std::map<int, uint64_t>& by_type) const {
    std::string what;
    for (const auto& [type, n] : by_type) {
      const char* name = cell_type_name(type);
      what += (what.empty() ? "" : ", ") + std::to_string(n) + " " + (name ? name : "type " + std::to_string(type));
    }
    return Error(m_.source + ": no 3D cells to render (the file has " +
                 (what.empty() ? std::string("no cells") : what) +
                 "); tetcast renders volumes: tetrahedra, hexahedra, wedges, pyramids, prisms, polyhedra");
  }

  CellCount count_cell(size_t c) const {
    CellCount n;
    const int type = m_.types[c];
    if (cell_dimension(type) < 3) return n;
    n.polyhedron = type == kPolyhedron;
    check_cell(c);
    for_each_generated(c, uint32_t(m_.point_count()), [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {
      ++n.generated;
      n.tets += distinct(a, b, cc, d);
    });
    return n;
  }

  template <class Emit>
  void for_each_tet(size_t c, uint32_t centre, Emit&& emit) const {
    for_each_generated(c, centre, [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {
      if (distinct(a, b, cc, d)) emit(a, b, cc, d);
    });
  }

  // What the split needs of a 3D cell, checked once, in the counting pass.
  void check_cell(size_t c) const {
    const int type = m_.types[c];
    if (type == kPolyhedron) {
      if (m_.face_offsets.empty()) cell_error(m_, c, "a polyhedron without faces");
      const uint64_t fb = m_.face_offsets[c];
      check_closed(m_, c, m_.face_stream.data() + fb, m_.face_offsets[c + 1] - fb);
      return;
    }
    const Shape* s = shape_of(type);
    if (!s) cell_error(m_, c, "this cell type is not supported");
    const uint64_t size = m_.offsets[c + 1] - m_.offsets[c];
    if (size < uint64_t(s->corners))
      cell_error(m_, c, "it has " + std::to_string(size) + " points, fewer than its " +
                            std::to_string(int(s->corners)) + " corners");
  }

  // Every tet of checked cell c, including those a collapsed cell makes flat.
  template <class Emit>
  void for_each_generated(size_t c, uint32_t centre, Emit&& emit) const {
    if (m_.types[c] == kPolyhedron) {
      const uint64_t fb = m_.face_offsets[c];
      split_polyhedron(m_.face_stream.data() + fb, m_.face_offsets[c + 1] - fb, centre, emit);
      return;
    }
    split_shape(*shape_of(m_.types[c]), m_.connectivity.data() + m_.offsets[c], emit);
  }

};

}  // namespace

bool tets_as_they_are(const CellMesh& cells) {
  if (cells.structured() || !cells.face_offsets.empty()) return false;
  const size_t n = cells.cell_count();
  if (n == 0 || n > kMaxTets || cells.offsets.size() != n + 1 || cells.offsets[0] != 0 ||
      cells.connectivity.size() != 4 * n)
    return false;
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, n, kGrain), true,
      [&](const tbb::blocked_range<size_t>& r, bool ok) {
        for (size_t c = r.begin(); ok && c != r.end(); ++c) {
          const uint32_t* v = &cells.connectivity[4 * c];
          ok = cells.types[c] == kTetra && cells.offsets[c + 1] == 4 * (c + 1) && v[0] != v[1] && v[0] != v[2] &&
               v[0] != v[3] && v[1] != v[2] && v[1] != v[3] && v[2] != v[3];
        }
        return ok;
      },
      [](bool a, bool b) { return a && b; });
}

TetSplit take_tets(CellMesh& cells) {
  TetSplit out;
  out.cell_types = {{kTetra, cells.cell_count()}};
  out.tets = std::move(cells.connectivity);
  cells.connectivity.clear();
  memory::resize_huge(out.tet_cell, out.tets.size() / 4);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.tet_cell.size(), size_t(1) << 16), [&](auto r) {
    for (size_t t = r.begin(); t != r.end(); ++t) out.tet_cell[t] = uint32_t(t);
  });
  return out;
}

TetSplit tetrahedralize(const CellMesh& cells, progress::Meter* meter) {
  if (cells.structured()) {
    // The whole block at once: the structured split is already a tight loop.
    const auto [ni, nj, nk] = cells.structured_dims;
    if (ni < 2 || nj < 2 || nk < 2)
      throw Error(cells.source + ": no 3D cells to render (a structured grid of " + std::to_string(ni) +
                  " x " + std::to_string(nj) + " x " + std::to_string(nk) + " points is flat)");
    TetSplit out;
    out.tets = split_structured_grid(ni, nj, nk);
    const size_t tets = out.tets.size() / 4;
    // (The grid's split above is one call: the meter jumps over it.)
    if (meter) meter->phase(0.7, 0.9, tets);
    memory::resize_huge(out.tet_cell, tets);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tets, size_t(1) << 16), [&](auto r) {
      for (size_t t = r.begin(); t != r.end(); ++t) out.tet_cell[t] = uint32_t(t / 5);
      if (meter) meter->add(r.size());
    });
    out.cell_types = {{kHexahedron, cells.cell_count()}};
    return out;
  }
  return Splitter(cells, meter).run();
}

}  // namespace tetcast::split
